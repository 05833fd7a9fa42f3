"""Rub indicator and levels on synthetic orbits whose contact and amplitude are set by construction: onset
and recovery with hysteresis and delay (no chattering), the levels' figures, and the chaos indicator on a
section driven by the logistic map (chaotic at r = 4, Gottwald & Melbourne 2009) against a period-2 one."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostics_synth import feed, keyphasor_instants, orbit_block

from rotor_rig.config import load_config
from rotor_rig.diagnostics import Levels, Monitor, MonitorConfig, default_levels
from rotor_rig.diagnostics.levels import iso_20816_2_pp
from rotor_rig.speed import SpeedProfile

RPM0 = 3000.0
PROFILE = SpeedProfile.constant(RPM0)
GAP = 100e-6


def _run(radius, t_end: float = 2.0, **kw) -> Monitor:
    """A forward circular orbit of radius radius(t) (m) at a plane whose gap is GAP."""
    def orbit(t, phi):
        r = radius(t)
        return r * np.cos(phi), r * np.sin(phi)

    blk = orbit_block(t_end, {"disk2": orbit}, PROFILE, noise=0.3e-6)
    cfg = MonitorConfig(rub_gaps={"disk2": GAP}, levels={"disk2": Levels(alert_m=1.0, danger_m=1.0)}, **kw)
    return feed(Monitor(cfg), blk.split(256), keyphasor_instants(PROFILE, t_end))


def test_rub_onset_and_recovery() -> None:
    """Orbit at 60 % of the gap, 100 % from 0.6 s to 1.2 s, then back: one event, raised and cleared."""
    m = _run(lambda t: np.where((t >= 0.6) & (t < 1.2), GAP, 0.6 * GAP))
    rub = [e for e in m.events if e.condition == "rub"]
    assert len(rub) == 1
    T = 60.0 / RPM0
    assert 0.6 - T <= rub[0].onset_s <= 0.6 + T  # the first revolution that shows it
    assert rub[0].clear_s == pytest.approx(1.2, abs=T + 1e-9)
    assert rub[0].probe == "disk2" and rub[0].value >= 1.0


def test_rub_does_not_chatter() -> None:
    """Revolutions flickering across the raise threshold (score 0.95 / 1.05), never three in a row, raise
    nothing; a score hovering inside the hysteresis band after a raise holds the alarm; a clear drop clears it
    once."""
    T = 60.0 / RPM0
    rng = np.random.default_rng(7)
    high = rng.random(200) < 0.5
    for k in range(2, len(high)):  # at most two high revolutions in a row
        if high[k] and high[k - 1] and high[k - 2]:
            high[k] = False

    def hi(t):
        """high[] of the revolution at t, low for the 3 samples either side of each pulse at t = kT (which
        revolution a sample on a pulse belongs to is a matter of rounding)."""
        out = np.ones(np.shape(t), dtype=bool)
        for dt in (-3 / 25_600, 0.0, 3 / 25_600):
            out &= high[np.clip(np.floor((t + dt) / T).astype(int), 0, len(high) - 1)]
        return out

    m = _run(lambda t: np.where(hi(t), 1.0, 0.9) * GAP, t_end=3.0)
    assert not [e for e in m.events if e.condition == "rub"]
    # raised at 0.5 s, hovering between 0.8 and 1.0 of the gap (score 0.84 .. 1.05) until 1.5 s, then clear
    m = _run(lambda t: np.where(t < 0.5, 0.5, np.where(t < 1.5, np.where(hi(t), 1.0, 0.8), 0.5)) * GAP
             , t_end=2.5)
    rub = [e for e in m.events if e.condition == "rub"]
    assert len(rub) == 1
    assert rub[0].clear_s == pytest.approx(1.5, abs=T + 1e-9)


def test_levels_alert_danger_with_hysteresis() -> None:
    def amp(t):
        return np.where((t > 0.5) & (t < 1.0), 60e-6, np.where((t >= 1.0) & (t < 1.5), 90e-6, 20e-6))

    blk = orbit_block(2.0, {"brg1": lambda t, phi: (amp(t) * np.cos(phi), amp(t) * np.sin(phi))}, PROFILE)
    cfg = MonitorConfig(levels={"brg1": Levels(alert_m=100e-6, danger_m=150e-6)})
    m = feed(Monitor(cfg), blk.split(1000), keyphasor_instants(PROFILE, 2.0))
    ev = {e.condition: e for e in m.events}
    assert set(ev) == {"alert", "danger"}
    T = 60.0 / RPM0
    assert ev["alert"].onset_s == pytest.approx(0.5, abs=T + 1e-9)
    assert ev["alert"].clear_s == pytest.approx(1.5, abs=T + 1e-9)
    assert ev["danger"].onset_s == pytest.approx(1.0, abs=T + 1e-9)
    assert ev["danger"].clear_s == pytest.approx(1.5, abs=T + 1e-9)
    assert ev["danger"].value == pytest.approx(180e-6, rel=1e-3)  # pp of a 90 µm circle through a 45° probe


def test_default_levels_for_this_rig() -> None:
    cfg = load_config()
    lv = default_levels(cfg)
    assert lv["brg1"].at(3000.0) == pytest.approx((0.9 * 2 * 0.11e-3, 0.95 * 2 * 0.11e-3))
    assert lv["disk2"].at(3000.0) == pytest.approx((0.75 * 2 * 0.45e-3, 0.95 * 2 * 0.45e-3))
    assert lv["disk1"].at(3000.0) == (np.inf, np.inf)
    # ISO 20816-2 zone boundaries: 9000 / sqrt(n) and 13200 / sqrt(n) µm
    assert Levels().at(3600.0) == pytest.approx((150e-6, 220e-6))
    assert iso_20816_2_pp(500.0, 9000.0) == iso_20816_2_pp(1000.0, 9000.0)
    assert Levels(clearance_m=0.11e-3, iso=True).at(10000.0)[0] == pytest.approx(90e-6)


def _section_run(amplitudes: np.ndarray) -> Monitor:
    """Orbit radius set per revolution from ``amplitudes``, switching half-way round (φ = π) so that the
    section point at each pulse sees one value."""
    T = 60.0 / RPM0
    t_end = (len(amplitudes) - 1) * T

    def orbit(t, phi):
        r = amplitudes[np.minimum((t / T + 0.5).astype(int), len(amplitudes) - 1)]
        return r * np.cos(phi), r * np.sin(phi)

    blk = orbit_block(t_end, {"p": orbit}, PROFILE, noise=0.2e-6)
    return feed(Monitor(MonitorConfig()), blk.split(2560), keyphasor_instants(PROFILE, t_end))


def test_chaos_from_logistic_map() -> None:
    z = np.empty(400)
    z[0] = 0.3
    for k in range(1, len(z)):
        z[k] = 4.0 * z[k - 1] * (1 - z[k - 1])
    m = _section_run(30e-6 + 20e-6 * z)
    chaos = [e for e in m.events if e.condition == "chaos"]
    assert chaos and chaos[0].probe == "p"


def test_period_two_is_not_chaos() -> None:
    m = _section_run(30e-6 + 10e-6 * (np.arange(400) % 2))
    assert not [e for e in m.events if e.condition == "chaos"]
    assert m.status()["p"]["chaos"]["values"]["period"] == 2.0
