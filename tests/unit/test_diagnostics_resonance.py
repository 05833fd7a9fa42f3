"""Resonance on a synthetic SDOF (Jeffcott) run-up: the unbalance response from the FRF at each revolution.

x = e r² / (1 − r² + 2iζr), r = Ω / ω_n: amplitude e r² / √((1 − r²)² + (2ζr)²), phase lag
atan2(2ζr, 1 − r²). References: the critical speed ω_n (the response peaks at ω_n / √(1 − 2ζ²), within
0.3 % for ζ ≤ 0.05) and Q = 1 / (2ζ).
"""

from __future__ import annotations

import numpy as np
import pytest
from diagnostics_synth import feed, keyphasor_instants, orbit_block

from rotor_rig.diagnostics import Monitor, MonitorConfig, find_resonance
from rotor_rig.speed import RPM, SpeedProfile

NC = 3000.0  # rpm
E = 20e-6  # m


def _frf(rpm: np.ndarray, zeta: float) -> np.ndarray:
    r = np.asarray(rpm) / NC
    return E * r * r / (1 - r * r + 2j * zeta * r)


@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.1])
@pytest.mark.parametrize("direction", [1, -1])
def test_find_resonance_sdof(zeta: float, direction: int) -> None:
    rpm = np.linspace(1500.0, 4500.0, 1500)[::direction]  # per-revolution speeds of a slow sweep
    h = _frf(rpm, zeta)
    res = find_resonance(rpm, np.abs(h), np.degrees(-np.angle(h)) % 360)
    assert res is not None
    # API 684's critical (the peak) sits at ω_n / √(1 − 2ζ²); the 90° phase point at ω_n.
    assert res.critical_rpm == pytest.approx(NC / np.sqrt(1 - 2 * zeta**2), rel=0.002)
    if zeta <= 0.05:
        assert res.critical_rpm == pytest.approx(NC, rel=0.01)
    assert res.phase_90_rpm == pytest.approx(NC, rel=0.01)
    assert res.q == pytest.approx(1 / (2 * zeta), rel=0.10)
    assert abs(res.phase_change_deg) == pytest.approx(90.0, abs=15.0)
    assert abs(res.phase_change_total_deg) > 150.0


def test_flat_response_is_no_resonance() -> None:
    rpm = np.linspace(1500.0, 4500.0, 500)
    assert find_resonance(rpm, 1e-5 * np.ones_like(rpm) + 1e-8 * rpm, np.zeros_like(rpm)) is None


def test_monitor_run_up() -> None:
    """Through the monitor: samples of the SDOF response on a 2000 → 4000 rpm ramp, keyphasor only."""
    zeta = 0.05
    t_end = 2.0
    profile = SpeedProfile.from_knots([0.0, t_end], [2000.0 * RPM, 4000.0 * RPM])

    def orbit(t: np.ndarray, phi: np.ndarray):
        h = _frf(profile.omega(t) / RPM, zeta)
        lag = -np.angle(h)
        # forward circular orbit: x = |H| cos(φ − θ), y = |H| sin(φ − θ)
        return np.abs(h) * np.cos(phi - lag), np.abs(h) * np.sin(phi - lag)

    blk = orbit_block(t_end, {"p": orbit}, profile)
    m = feed(Monitor(MonitorConfig()), blk.split(700), keyphasor_instants(profile, t_end))
    res = [e for e in m.events if e.condition == "resonance"]
    assert len(res) == 1, m.events
    ev = res[0]
    assert ev.value == pytest.approx(NC, rel=0.01)
    assert ev.order == 1.0 and ev.probe == "p"
    q = m.status()["p"]["resonance"]["values"]["q"]
    assert q == pytest.approx(1 / (2 * zeta), rel=0.10)
    # the event spans the half-power band, inside the run
    assert 0.0 < ev.onset_s < ev.clear_s < t_end
