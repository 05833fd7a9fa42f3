"""The motion classifier on rotor runs whose character MODEL.md §15.6 establishes independently.

§15.6 (prototype, RK4 at h <= 4 µs): with e = 0.5 mm the response is period-1 at 5200 rpm; with
e = 0.05 mm it is period-2 with a 0.5X line at 5750–6250 rpm and has no period <= 16 from 6500 rpm, with
0.45–0.47X oil-whirl lines. The sweep code path (run_value) is used, as in a bifurcation diagram.
"""

from __future__ import annotations

import pytest

from rotor_rig.config import load_config
from rotor_rig.signal.spectrum import dominant_lines
from rotor_rig.sweeps import SweepSpec, run_value

SMALL_E = {"disk1.eccentricity": 5e-5, "disk2.eccentricity": 5e-5}


def _run(speed_rpm: float, overrides: dict, **spec):
    cfg = load_config().with_overrides(overrides)
    s = SweepSpec(kind="speed", values=(speed_rpm,), initial="fixed", directions=("up",), **spec)
    point, _ = run_value(cfg, s, speed_rpm, "fixed")
    return point


def test_nominal_5200_is_period_1_without_rub():
    p = _run(5200.0, {}, lyapunov="always", lyapunov_revs=40)
    c = p.classification
    assert c["motion"] == "period-1" and c["rub"] is False
    # A stable period-1 orbit contracts: the slowest mode (47 Hz, ζ ≈ 2.6 %) gives λ1 ≈ −0.09 per rev.
    assert -0.3 < c["lyapunov"] < 0.0


def test_small_unbalance_6000_is_period_2_with_half_order():
    p = _run(6000.0, SMALL_E, transient_revs=300)
    assert p.classification["motion"] == "period-2"
    orders = [o for o, _ in dominant_lines(p.orders, p.amplitude, n=4, min_rel=0.05)]
    assert any(abs(o - 0.5) < 0.01 for o in orders)


def test_small_unbalance_6500_is_aperiodic_oil_whirl():
    p = _run(6500.0, SMALL_E, transient_revs=300)
    c = p.classification
    assert c["period"] is None and c["motion"] in ("quasi-periodic", "chaotic")
    sub = [o for o, _ in dominant_lines(p.orders, p.amplitude, n=6, min_rel=0.05) if o < 0.9]
    assert sub and 0.44 <= sub[0] <= 0.49
    assert c["rub"] is False


@pytest.mark.parametrize("speed_rpm", [3420.0, 3750.0])
def test_rub_near_the_critical_is_flagged(speed_rpm):
    c = _run(speed_rpm, {}).classification
    assert c["motion"] == "period-1" and c["rub"] is True and c["rub_kind"] == "full annular"
