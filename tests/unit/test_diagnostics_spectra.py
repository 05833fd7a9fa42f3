"""Full spectrum direction, fractional lines and oil whirl on analytic orbits with known lines."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostics_synth import feed, keyphasor_instants, orbit_block

from rotor_rig.diagnostics import Monitor, MonitorConfig, find_lines, fractional_lines, pair_full_spectrum
from rotor_rig.speed import RPM, SpeedProfile

A1 = 50e-6


def _spectrum_lines(whirl: int, order: float = 0.45):
    profile = SpeedProfile.constant(3000.0)
    def orbit(t, phi):
        return (A1 * np.cos(phi) + 10e-6 * np.cos(order * phi),
                A1 * np.sin(phi) + whirl * 10e-6 * np.sin(order * phi))

    blk = orbit_block(64 * 0.02, {"p": orbit}, profile)
    phi = profile.phase(blk.t_s)
    o, a = pair_full_spectrum(blk.data[0], blk.data[1], 135.0, 45.0, phi)
    return find_lines(o, a, min_amplitude=1e-6)


@pytest.mark.parametrize("whirl, direction", [(1, "forward"), (-1, "reverse")])
def test_full_spectrum_direction(whirl: int, direction: str) -> None:
    lines = _spectrum_lines(whirl)
    assert len(lines) == 1
    assert lines[0].direction == direction
    assert lines[0].order == pytest.approx(0.45, abs=0.01)
    assert lines[0].amplitude == pytest.approx(10e-6, rel=0.05)


def _monitor(orbit, profile: SpeedProfile, t_end: float, noise: float = 0.0) -> Monitor:
    blk = orbit_block(t_end, {"p": orbit}, profile, noise=noise, seed=3)
    return feed(Monitor(MonitorConfig()), blk.split(512), keyphasor_instants(profile, t_end))


@pytest.mark.parametrize("frac", [0.5, 1 / 3])
def test_subharmonic_detected_with_noise(frac: float) -> None:
    m = _monitor(lambda t, phi: (A1 * np.cos(phi) + 8e-6 * np.cos(frac * phi + 0.4),
                                 A1 * np.sin(phi) + 5e-6 * np.sin(frac * phi + 1.0)),
                 SpeedProfile.constant(3000.0), 2.0, noise=2e-6)
    ev = [e for e in m.events if e.condition == "subharmonic"]
    assert len(ev) == 1 and ev[0].probe == "p" and ev[0].clear_s is None
    assert ev[0].order == pytest.approx(frac, abs=0.01)
    assert fractional_lines(m.features[-1].lines["p"])[0].line.order == pytest.approx(frac, abs=0.01)
    assert {e.condition for e in m.events} <= {"subharmonic", "rub"}  # ½X is also a rub signature


def test_harmonics_only_raise_nothing() -> None:
    def orbit(t, phi):
        return (A1 * np.cos(phi) + 20e-6 * np.cos(2 * phi + 1) + 10e-6 * np.cos(3 * phi),
                0.7 * A1 * np.sin(phi) + 15e-6 * np.sin(2 * phi) + 8e-6 * np.sin(3 * phi + 2))

    m = _monitor(orbit, SpeedProfile.constant(3000.0), 2.0, noise=2e-6)
    assert m.events == ()
    assert len(m.features) > 90
    assert all(f.lines.get("p", ()) == () for f in m.features)


def test_oil_whirl_constant_order_on_a_ramp() -> None:
    """A forward 0.44X line that keeps its order while the speed changes is oil whirl, not a subharmonic."""
    profile = SpeedProfile.from_knots([0.0, 3.0], [3000.0 * RPM, 4500.0 * RPM])
    m = _monitor(lambda t, phi: (A1 * np.cos(phi) + 10e-6 * np.cos(0.44 * phi),
                                 A1 * np.sin(phi) + 10e-6 * np.sin(0.44 * phi)), profile, 2.5, noise=1e-6)
    conds = {e.condition for e in m.events}
    whirl = [e for e in m.events if e.condition == "oil_whirl"]
    assert conds == {"oil_whirl"}
    assert whirl[0].order == pytest.approx(0.44, abs=0.01)


def test_half_order_lock_is_not_oil_whirl() -> None:
    m = _monitor(lambda t, phi: (A1 * np.cos(phi) + 10e-6 * np.cos(0.5 * phi),
                                 A1 * np.sin(phi) + 10e-6 * np.sin(0.5 * phi)),
                 SpeedProfile.constant(3000.0), 2.0, noise=1e-6)
    conds = {e.condition for e in m.events}
    assert "subharmonic" in conds and "oil_whirl" not in conds  # (a strong ½X may also read as rub)


def test_reverse_whirl_line_is_not_oil_whirl() -> None:
    m = _monitor(lambda t, phi: (A1 * np.cos(phi) + 10e-6 * np.cos(0.44 * phi),
                                 A1 * np.sin(phi) - 10e-6 * np.sin(0.44 * phi)),
                 SpeedProfile.constant(3000.0), 2.0, noise=1e-6)
    assert "oil_whirl" not in {e.condition for e in m.events}
