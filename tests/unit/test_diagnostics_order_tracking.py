"""Order tracking against analytic signals: x = A cos(φ − θ) + B cos(2φ − θ2) + DC, constant speed and ramp.

The references are the parameters the signals were built from; the phase φ(t) comes from SpeedProfile (the
exact integral of the speed), the monitor sees only the samples and the keyphasor instants.
"""

from __future__ import annotations

import numpy as np
import pytest
from diagnostics_synth import feed, keyphasor_instants, orbit_block

from rotor_rig.diagnostics import Monitor, MonitorConfig, centerline, fit_revolution, revolution_phase
from rotor_rig.probes import ProbeBlock
from rotor_rig.speed import RPM, SpeedProfile

A, TH = 40e-6, 57.0  # 1X amplitude (m), phase lag (deg)
B, TH2 = 12e-6, 200.0  # 2X
DX, DY = 30e-6, -55e-6  # centerline (m)


def _signal(phi: np.ndarray) -> np.ndarray:
    return A * np.cos(phi - np.radians(TH)) + B * np.cos(2 * phi - np.radians(TH2))


def _probe_block(profile: SpeedProfile, t_end: float) -> ProbeBlock:
    """One probe carrying the analytic signal on the X and Y channels of a plane, plus a DC offset each."""
    blk = orbit_block(t_end, {"p": lambda t, phi: (np.zeros_like(t), np.zeros_like(t))}, profile)
    phi = profile.phase(blk.t_s)
    ax, ay = np.radians(blk.angles_deg)
    dc_x, dc_y = DX * np.cos(ax) + DY * np.sin(ax), DX * np.cos(ay) + DY * np.sin(ay)
    data = np.vstack([_signal(phi) + dc_x, _signal(phi) + dc_y])
    data.flags.writeable = False
    return ProbeBlock(0, blk.fs_hz, blk.names, blk.angles_deg, blk.nodes, "m", data, 0)


@pytest.mark.parametrize("profile", [SpeedProfile.constant(3000.0),
                                     SpeedProfile.from_knots([0.0, 1.0], [1500.0 * RPM, 4500.0 * RPM])],
                         ids=["constant", "ramp"])
def test_1x_2x_dc_centerline(profile: SpeedProfile) -> None:
    t_end = 1.0
    blk = _probe_block(profile, t_end)
    kp = keyphasor_instants(profile, t_end)
    m = feed(Monitor(MonitorConfig()), blk.split(1000), kp)
    feats = m.features
    assert len(feats) >= len(kp) - 3
    speeds = [f.speed_rpm for f in feats]
    if profile.max_rpm() > profile.min_rpm():
        assert max(speeds) - min(speeds) > 2000.0  # the ramp really is in the data
    for f in feats[1:]:  # the first has no earlier pulse for the quadratic phase
        for name in ("p_x", "p_y"):
            pf = f.probes[name]
            assert pf.amp_1x == pytest.approx(A, rel=1e-6)
            assert pf.amp_2x == pytest.approx(B, rel=1e-6)
            assert abs((pf.phase_1x_deg - TH + 180) % 360 - 180) < 0.1
            assert abs((pf.phase_2x_deg - TH2 + 180) % 360 - 180) < 0.1
        pl = f.planes["p"]
        assert pl.centerline_x == pytest.approx(DX, abs=1e-11)
        assert pl.centerline_y == pytest.approx(DY, abs=1e-11)


def test_phase_lag_is_bently() -> None:
    """A lag θ puts the positive peak θ degrees of rotation after the keyphasor; pp and DC exact."""
    phi = np.linspace(0.0, 2 * np.pi, 1000, endpoint=False)
    for theta in (0.0, 10.0, 90.0, 181.0, 359.0):
        x = 2e-5 * np.cos(phi - np.radians(theta)) + 3e-6
        fit = fit_revolution(x[None, :], phi)
        assert abs((fit.phase_deg[0, 0] - theta + 180) % 360 - 180) < 1e-9
        assert np.degrees(phi[np.argmax(x)]) == pytest.approx(theta, abs=0.4)
        assert fit.dc[0] == pytest.approx(3e-6, rel=1e-12)
        assert fit.pp[0] == pytest.approx(4e-5, rel=1e-4)


def test_revolution_phase_exact_on_ramp() -> None:
    p = SpeedProfile.parse("hold:1000:0.1,ramp:5000:5000")
    kp = keyphasor_instants(p, 0.6)
    i = len(kp) - 3
    t = np.linspace(kp[i], kp[i + 1], 50)
    np.testing.assert_allclose(revolution_phase(t, kp[i], kp[i + 1], kp[i - 1]), p.phase(t) - p.phase(kp[i]),
                               atol=1e-9)


def test_centerline_solves_the_pair() -> None:
    for ax, ay in ((135.0, 45.0), (0.0, 90.0), (10.0, 70.0)):
        x, y = 1.3e-5, -4.1e-5
        dx = x * np.cos(np.radians(ax)) + y * np.sin(np.radians(ax))
        dy = x * np.cos(np.radians(ay)) + y * np.sin(np.radians(ay))
        assert centerline(dx, dy, ax, ay) == pytest.approx((x, y), abs=1e-18)
    with pytest.raises(ValueError):
        centerline(0.0, 0.0, 45.0, 225.0)
