"""Speed profiles: parsing, Ω(t) and the exact phase φ(t) = ∫Ω dt, checked against numerical quadrature."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from rotor_rig.errors import ConfigError
from rotor_rig.speed import RPM, Hold, Ramp, SpeedProfile, parse_segments


def test_parse_segments_and_knots():
    p = SpeedProfile.parse("hold:2500:20,ramp:6000:1000,hold:6000:5")
    assert parse_segments("hold:2500:20, ramp:6000:1000") == [Hold(2500, 20), Ramp(6000, 1000)]
    np.testing.assert_allclose(p.knots_t, [0.0, 20.0, 23.5, 28.5])
    np.testing.assert_allclose(p.knots_omega / RPM, [2500, 2500, 6000, 6000])
    assert p.duration_s == pytest.approx(28.5)
    assert p.max_rpm() == pytest.approx(6000)


def test_coast_down_ramp():
    p = SpeedProfile.parse("hold:8000:1,ramp:1000:500")
    assert p.knots_t[-1] == pytest.approx(1 + 7000 / 500)
    assert p.omega(1 + 7) / RPM == pytest.approx(4500)


@pytest.mark.parametrize("text", ["hold:2500", "spin:100:2", "hold:abc:2", "hold:-5:2", "ramp:5000:0",
                                  "hold:2000:0", "ramp:3000:100", "hold:1000:1,hold:2000:1", "hold:nan:1"])
def test_bad_profiles_name_the_segment(text):
    with pytest.raises(ConfigError) as err:
        SpeedProfile.parse(text)
    assert err.value.key == "--profile"
    assert "\n" not in str(err.value)


def test_phase_is_the_integral_of_speed():
    p = SpeedProfile.parse("hold:1000:0.3,ramp:6000:2000,hold:6000:0.2,ramp:3000:1500")
    for t in [0.0, 0.1, 0.3, 0.9, 1.1, 2.0, 2.8, 3.5, 4.9]:
        ref, _ = quad(lambda s: float(p.omega(s)), 0.0, t, points=list(p.knots_t), limit=200)
        assert p.phase(t) == pytest.approx(ref, rel=1e-12, abs=1e-12)
    ts = np.concatenate([np.linspace(-0.1, 5.5, 5001), p.knots_t])
    # One time at a time (Python floats) gives the array's values, bit for bit.
    np.testing.assert_array_equal(p.phase(ts), [p.phase(float(t)) for t in ts])
    # Before the start and after the last knot the speed is held.
    assert p.phase(-0.1) == pytest.approx(-0.1 * 1000 * RPM)
    assert p.phase(5.5) - p.phase(5.4) == pytest.approx(0.1 * 3000 * RPM)


def test_constant_and_negative_speed():
    p = SpeedProfile.constant(5200)
    assert p.omega(12.0) == pytest.approx(5200 * RPM)
    assert p.phase(1.0) == pytest.approx(5200 * RPM)
    with pytest.raises(ConfigError):
        SpeedProfile.from_knots([0.0, 1.0], [100.0, -1.0])
    with pytest.raises(ValueError):
        SpeedProfile.from_knots([0.0, 0.0], [1.0, 1.0])


def test_spliced_on_time_is_the_new_trajectory_and_keeps_the_past() -> None:
    old = SpeedProfile.from_knots([0.0, 2.0], np.array([1000.0, 2000.0]) * RPM)
    new = old.spliced(1.0, [1.0, 1.5, 4.0], np.array([1500.0, 1500.0, 3000.0]) * RPM)
    t = np.linspace(0.0, 6.0, 601)
    want = np.interp(t, [0.0, 1.0, 1.5, 4.0], [1000.0, 1500.0, 1500.0, 3000.0]) * RPM
    assert np.allclose(new.omega(t), want, rtol=1e-14)
    past = t <= 1.0
    assert np.allclose(new.phase(t[past]), old.phase(t[past]), rtol=1e-15, atol=1e-13)
    assert new.knots_phase[0] == old.knots_phase[0]
    # The phase is the integral of the speed: trapezoid of the piecewise-linear knots.
    assert new.phase(4.0) == pytest.approx(RPM * (1250.0 * 1.0 + 1500.0 * 0.5 + 2250.0 * 2.5), rel=1e-14)


def test_spliced_late_is_delayed_and_has_no_speed_step() -> None:
    old = SpeedProfile.from_knots([0.0, 2.0], np.array([1000.0, 2000.0]) * RPM)
    # Planned for 1.0 s, applied at 1.2 s.
    new = old.spliced(1.2, [1.0, 2.0], np.array([1500.0, 2500.0]) * RPM)
    assert new.omega(1.2) == pytest.approx(old.omega(1.2), rel=1e-15)
    assert list(new.knots_t) == [0.0, 1.2, 2.2]
    assert new.omega(2.2) == pytest.approx(2500.0 * RPM)
    with pytest.raises(ValueError, match="t_apply_s"):
        old.spliced(0.5, [1.0, 2.0], np.array([1500.0, 2500.0]) * RPM)
