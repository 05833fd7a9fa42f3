"""SpeedCommander: each command's trajectory, limits, continuity across command changes, e-stop.

Independent references: the closed-form ramp times |Δrpm| / rate, and the speed/phase values of the
trajectory just before each command (continuity must hold to rounding).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.speed import RPM
from rotor_rig.speed_command import SpeedCommand, SpeedCommander, SpeedLimits

LIM = SpeedLimits(min_rpm=500.0, max_rpm=8000.0, max_rate_rpm_per_s=2000.0, estop_rate_rpm_per_s=5000.0)


def commander(rpm: float = 3000.0) -> SpeedCommander:
    return SpeedCommander(LIM, rpm)


def test_goto() -> None:
    c = commander()
    r = c.apply(SpeedCommand("goto", target_rpm=5000.0, rate_rpm_per_s=1000.0, id=7), 1.0)
    assert r.accepted and r.reason == ""
    assert r.active.mode == "ramp" and r.active.command == "goto" and r.active.command_id == 7
    assert c.setpoint_rpm(1.0) == 3000.0
    assert c.setpoint_rpm(2.0) == pytest.approx(4000.0)
    assert c.setpoint_rpm(3.0) == pytest.approx(5000.0)
    assert c.setpoint_rpm(100.0) == pytest.approx(5000.0)
    assert c.status(2.5).mode == "ramp" and c.status(3.5).mode == "idle"
    assert c.status(0.5).mode == "idle"
    # Phase: 3000 rpm for 1 s, then the mean of the ramp for 2 s.
    assert float(c.profile.phase(3.0)) == pytest.approx((3000 * 1 + 4000 * 2) * RPM, rel=1e-12)


def test_runup_coastdown() -> None:
    c = commander(1000.0)
    assert c.apply(SpeedCommand("runup", from_rpm=1000.5, to_rpm=3000.0, rate_rpm_per_s=500.0), 0.0).accepted
    assert c.setpoint_rpm(4.0) == pytest.approx(3000.0)  # within tolerance: starts from the setpoint itself
    # Coast-down from a speed away from the setpoint: first ramps there at the same rate.
    down = SpeedCommand("coastdown", from_rpm=4000.0, to_rpm=2000.0, rate_rpm_per_s=1000.0)
    assert c.apply(down, 10.0).accepted
    assert c.setpoint_rpm(11.0) == pytest.approx(4000.0)
    assert c.setpoint_rpm(13.0) == pytest.approx(2000.0)
    assert c.status(12.0).mode == "ramp" and c.status(13.5).mode == "idle"
    r = c.apply(SpeedCommand("runup", from_rpm=3000.0, to_rpm=2000.0, rate_rpm_per_s=100.0), 20.0)
    assert not r.accepted and r.reason.startswith("to_rpm")


def test_dwell_stops_a_ramp() -> None:
    c = commander()
    c.apply(SpeedCommand("goto", target_rpm=6000.0, rate_rpm_per_s=1000.0), 0.0)
    r = c.apply(SpeedCommand("dwell", duration_s=2.0, id=3), 1.5)
    assert r.accepted and r.active.mode == "hold"
    assert c.setpoint_rpm(1.5) == pytest.approx(4500.0)
    assert c.setpoint_rpm(10.0) == pytest.approx(4500.0)
    assert c.status(3.0).mode == "hold" and c.status(3.6).mode == "idle"


def test_profile() -> None:
    c = commander()
    r = c.apply(SpeedCommand("profile", profile="hold:3000:1,ramp:5000:1000,hold:5000:2,ramp:4000:500"), 5.0)
    assert r.accepted and r.active.mode == "profile"
    assert c.setpoint_rpm(6.0) == 3000.0
    assert c.setpoint_rpm(7.0) == pytest.approx(4000.0)
    assert c.setpoint_rpm(9.5) == pytest.approx(5000.0)
    assert c.setpoint_rpm(11.0) == pytest.approx(4500.0)
    assert c.status(11.9).mode == "profile" and c.status(12.1).mode == "idle"
    bad = c.apply(SpeedCommand("profile", profile="hold:2000:1"), 20.0)  # not at the setpoint
    assert not bad.accepted and bad.reason.startswith("profile")
    for text in ("ramp:9000:100", "ramp:5000:5000", "nonsense", "ramp:100:100"):
        r = c.apply(SpeedCommand("profile", profile=text), 20.0)
        assert not r.accepted and r.reason.startswith("profile"), text


def test_limits_rejected_unchanged() -> None:
    c = commander()
    before = c.profile
    cases = [
        (SpeedCommand("goto", target_rpm=9000.0, rate_rpm_per_s=100.0), "target_rpm", "[500, 8000]"),
        (SpeedCommand("goto", target_rpm=100.0, rate_rpm_per_s=100.0), "target_rpm", "[500, 8000]"),
        (SpeedCommand("goto", target_rpm=4000.0, rate_rpm_per_s=2500.0), "rate_rpm_per_s", "(0, 2000]"),
        (SpeedCommand("goto", target_rpm=4000.0, rate_rpm_per_s=0.0), "rate_rpm_per_s", "(0, 2000]"),
        (SpeedCommand("goto", target_rpm=math.nan, rate_rpm_per_s=100.0), "target_rpm", "[500, 8000]"),
        (SpeedCommand("runup", from_rpm=1000.0, to_rpm=8500.0, rate_rpm_per_s=100.0), "to_rpm", "8000"),
        (SpeedCommand("dwell", duration_s=-1.0), "duration_s", "> 0"),
        (SpeedCommand("warp", target_rpm=4000.0), "command", "goto"),
    ]
    for cmd, field, valid in cases:
        r = c.apply(cmd, 1.0)
        assert not r.accepted and r.reason.startswith(field) and valid in r.reason, (cmd, r.reason)
        assert r.active.mode == "idle"
    assert c.profile is before
    c.apply(SpeedCommand("dwell", duration_s=1.0), 2.0)
    r = c.apply(SpeedCommand("dwell", duration_s=1.0), 1.0)  # time runs forwards only
    assert not r.accepted and r.reason.startswith("t_s")


def test_continuity_across_changes() -> None:
    c = commander()
    cmds = [(SpeedCommand("goto", target_rpm=7000.0, rate_rpm_per_s=2000.0), 0.3),
            (SpeedCommand("goto", target_rpm=1000.0, rate_rpm_per_s=1500.0), 1.1),  # reverses mid-ramp
            (SpeedCommand("profile", profile="ramp:6000:800,hold:6000:1"), 2.05),
            (SpeedCommand("estop"), 4.4)]
    for cmd, t in cmds:
        old = c.profile
        w_old, phi_old = float(old.omega(t)), float(old.phase(t))
        assert c.apply(cmd, t).accepted
        new = c.profile
        assert float(new.omega(t)) == pytest.approx(w_old, rel=1e-14)
        assert float(new.phase(t)) == pytest.approx(phi_old, rel=1e-13)
        # The past is unchanged.
        tp = np.linspace(0, t, 50)
        np.testing.assert_allclose(new.omega(tp), old.omega(tp), rtol=1e-14)
        np.testing.assert_allclose(new.phase(tp), old.phase(tp), rtol=1e-13, atol=1e-12)
        # profile_at: the same trajectory from the segment containing t on.
        tail = c.profile_at(t)
        assert tail.knots_t[0] < t or tail.knots_t[0] == new.knots_t[0]
        tf = np.linspace(tail.knots_t[0], t + 5, 200)
        np.testing.assert_array_equal(tail.omega(tf), new.omega(tf))
        np.testing.assert_array_equal(tail.phase(tf), new.phase(tf))
    # Speed never steps: rate bounded everywhere (e-stop included).
    t = np.linspace(0, 10, 200001)
    rate = np.abs(np.diff(c.profile.omega(t) / RPM)) / np.diff(t)
    assert rate.max() <= LIM.estop_rate_rpm_per_s * (1 + 1e-9)


def test_estop_latched() -> None:
    c = commander()
    c.apply(SpeedCommand("goto", target_rpm=6000.0, rate_rpm_per_s=1000.0), 0.0)
    r = c.apply(SpeedCommand("estop", id=99), 2.0)  # at 5000 rpm
    assert r.accepted and r.active.mode == "estop" and r.active.command_id == 99
    assert c.setpoint_rpm(2.5) == pytest.approx(2500.0)  # 5000 rpm/s
    assert c.setpoint_rpm(2.9) == pytest.approx(500.0)  # down to min_rpm, then held
    assert c.setpoint_rpm(100.0) == pytest.approx(500.0)
    assert c.status(50.0).mode == "estop"
    r = c.apply(SpeedCommand("goto", target_rpm=3000.0, rate_rpm_per_s=100.0), 5.0)
    assert not r.accepted and "reset" in r.reason
    assert c.apply(SpeedCommand("reset"), 6.0).accepted
    assert c.status(6.0).mode == "idle"
    assert c.apply(SpeedCommand("goto", target_rpm=3000.0, rate_rpm_per_s=100.0), 7.0).accepted


def test_limits_and_initial_validated() -> None:
    with pytest.raises(ConfigError) as e:
        SpeedLimits(1000.0, 500.0, 100.0, 200.0)
    assert e.value.key == "limits.max_rpm"
    with pytest.raises(ConfigError) as e:
        SpeedLimits(0.0, 500.0, 100.0, 50.0)
    assert e.value.key == "limits.estop_rate_rpm_per_s"
    with pytest.raises(ConfigError) as e:
        SpeedCommander(LIM, 9000.0)
    assert e.value.key == "initial_rpm"
    cfg = load_config()
    lim = SpeedLimits.from_config(cfg)
    assert (lim.min_rpm, lim.max_rpm) == (cfg.solver.min_speed_rpm, cfg.solver.max_speed_rpm)


def test_knots_from_and_mode_until_describe_the_published_trajectory() -> None:
    c = commander()
    c.apply(SpeedCommand("runup", from_rpm=3000.0, to_rpm=4000.0, rate_rpm_per_s=500.0, id=4), 1.0)
    assert c.knots_from(1.0) == ([1.0, 3.0], [3000.0, 4000.0])
    t, rpm = c.knots_from(2.0)  # mid-ramp: the first knot is the setpoint there
    assert t == [2.0, 3.0] and rpm == pytest.approx([3500.0, 4000.0])
    assert c.mode_until(1.5) == ("ramp", 3.0)
    assert c.mode_until(3.5) == ("idle", math.inf)
    assert c.last_command_s == 1.0
    c.apply(SpeedCommand("estop", id=5), 4.0)
    assert c.mode_until(100.0) == ("estop", math.inf)
