"""Speed commands for the rig: the logic behind the speed-command node, which only wraps it.

A `SpeedCommander` holds the setpoint trajectory, a piecewise-linear speed in absolute time. Each accepted
command replaces the trajectory from the time it is applied, keeping the past: the setpoint at that instant is
kept (no speed step) and the phase, the integral of the speed, is continuous. A command outside the rig's
limits is rejected with a reason naming the field and its range, and changes nothing.

Commands (`SpeedCommand.command`):

``goto``
    Ramp from the current setpoint to ``target_rpm`` at ``rate_rpm_per_s``, then hold.
``runup``, ``coastdown``
    Ramp ``from_rpm`` → ``to_rpm`` at ``rate_rpm_per_s`` (up, respectively down). If the setpoint is not
    within `FROM_TOLERANCE_RPM` of ``from_rpm``, the commander first ramps to ``from_rpm`` at the same rate
    (mode ``ramp`` throughout), so that the run-up data really start at ``from_rpm``.
``dwell``
    Hold the current setpoint for ``duration_s`` (cancelling any ramp in progress), then stay there.
``profile``
    Segment text ``hold:RPM:S,ramp:RPM:RATE`` (`rotor_rig.speed`), started now. It must start at the current
    setpoint: a leading hold must be at it (a leading ramp starts from it).
``estop``
    Ramp down to ``limits.min_rpm`` — not to 0, since the simulated oil film needs ``solver.min_speed_rpm``
    — at ``limits.estop_rate_rpm_per_s``, the rig's maximum deceleration, then hold there. The e-stop is
    latched: every command but ``estop`` and ``reset`` is rejected until a ``reset``.
``reset``
    Clear a latched e-stop; the setpoint stays where it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import RigConfig
from .errors import ConfigError
from .speed import RPM, Hold, Ramp, Segment, SpeedProfile, parse_segments

FROM_TOLERANCE_RPM = 1.0  # a run-up "from" this close to the setpoint starts from the setpoint itself
EXCERPT_CHARS = 60  # the most of a user's text an error message quotes
COMMANDS = ("goto", "runup", "coastdown", "dwell", "profile", "estop", "reset")
MODES = ("idle", "hold", "ramp", "profile", "estop")


def excerpt(text: str, n: int = EXCERPT_CHARS) -> str:
    """``text`` when it has at most ``n`` characters, else its first ``n``, ``...`` and its length.

    Error messages quote user input through this, so a 100 000-character profile is not echoed whole
    into a terminal or a /rig/speed_status reason.

    >>> excerpt("hold:1000:2")
    'hold:1000:2'
    >>> excerpt("x" * 100, 5)
    'xxxxx... (100 characters)'
    """
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} characters)"


def parse_profile(text: str, key: str = "profile") -> list[Segment]:
    """Parse segment text (`rotor_rig.speed.parse_segments`), naming the bad segment by its number.

    Raises
    ------
    ConfigError
        ``key`` = an excerpt of the text, with what is wrong: empty, no segment, or segment N and why.
    """
    if not text.strip():
        raise ConfigError(key, text, "an empty profile: give segments such as hold:2500:20,ramp:6000:1000")
    parts = text.split(",")
    if not any(p.strip() for p in parts):
        raise ConfigError(key, excerpt(text), "no segment: give segments such as hold:2500:20,ramp:6000:1000")
    segments: list[Segment] = []
    for i, part in enumerate(parts, 1):
        where = f"segment {i} of {len(parts)}"
        if not part.strip():
            raise ConfigError(key, excerpt(text), f"{where} is empty (two commas in a row, or a last one)")
        try:
            segments += parse_segments(part)
        except ConfigError as e:
            raise ConfigError(key, excerpt(text), f"{where} ({excerpt(part.strip(), 30)!r}): {e.valid}"
                              ) from None
    return segments


@dataclass(frozen=True, slots=True)
class SpeedLimits:
    """What the rig allows.

    Attributes
    ----------
    min_rpm, max_rpm : float
        Setpoint range (rpm).
    max_rate_rpm_per_s : float
        Largest commanded ramp rate (rpm/s).
    estop_rate_rpm_per_s : float
        Deceleration of an e-stop (rpm/s), >= max_rate_rpm_per_s.
    """

    min_rpm: float
    max_rpm: float
    max_rate_rpm_per_s: float
    estop_rate_rpm_per_s: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_rpm) and self.min_rpm >= 0):
            raise ConfigError("limits.min_rpm", self.min_rpm, "a finite speed >= 0 (rpm)")
        if not (math.isfinite(self.max_rpm) and self.max_rpm > self.min_rpm):
            raise ConfigError("limits.max_rpm", self.max_rpm,
                              f"a finite speed > min_rpm = {self.min_rpm:g} (rpm)")
        if not (math.isfinite(self.max_rate_rpm_per_s) and self.max_rate_rpm_per_s > 0):
            raise ConfigError("limits.max_rate_rpm_per_s", self.max_rate_rpm_per_s,
                              "a finite rate > 0 (rpm/s)")
        estop = self.estop_rate_rpm_per_s
        if not (math.isfinite(estop) and estop >= self.max_rate_rpm_per_s):
            raise ConfigError("limits.estop_rate_rpm_per_s", self.estop_rate_rpm_per_s,
                              f"a finite rate >= max_rate_rpm_per_s = {self.max_rate_rpm_per_s:g} (rpm/s)")

    @staticmethod
    def from_config(cfg: RigConfig, max_rate_rpm_per_s: float = 2000.0,
                    estop_rate_rpm_per_s: float = 5000.0) -> SpeedLimits:
        """Speeds in ``solver.min_speed_rpm``..``solver.max_speed_rpm``; rates are not in the config."""
        return SpeedLimits(cfg.solver.min_speed_rpm, cfg.solver.max_speed_rpm, max_rate_rpm_per_s,
                           estop_rate_rpm_per_s)


@dataclass(frozen=True, slots=True)
class SpeedCommand:
    """One command, as the ``rotor_rig_msgs`` message carries it; unused fields stay NaN / empty.

    Attributes
    ----------
    command : str
        One of `COMMANDS`.
    target_rpm, from_rpm, to_rpm : float
        Speeds (rpm).
    rate_rpm_per_s : float
        Ramp rate (rpm/s, > 0; the sign follows the direction).
    duration_s : float
        Dwell time (s).
    profile : str
        Segment text for ``profile``.
    id : int
        Caller's identifier, echoed in the status.
    """

    command: str
    target_rpm: float = math.nan
    from_rpm: float = math.nan
    to_rpm: float = math.nan
    rate_rpm_per_s: float = math.nan
    duration_s: float = math.nan
    profile: str = ""
    id: int = 0


@dataclass(frozen=True, slots=True)
class CommanderStatus:
    """What the commander is doing at ``t_s``.

    Attributes
    ----------
    t_s : float
    setpoint_rpm : float
        Commanded speed at t_s (rpm).
    mode : str
        One of `MODES`: ``idle`` (no command active, holding), ``hold`` (a dwell), ``ramp``, ``profile``,
        ``estop`` (ramping down or latched).
    command, command_id : str, int
        The active command's name and id (``""`` and 0 when idle).
    """

    t_s: float
    setpoint_rpm: float
    mode: str
    command: str
    command_id: int


@dataclass(frozen=True, slots=True)
class CommandResult:
    """Outcome of `SpeedCommander.apply`: ``reason`` is empty when accepted, ``active`` the status after."""

    accepted: bool
    reason: str
    active: CommanderStatus


@dataclass(frozen=True, slots=True)
class _Activity:
    """A command's effect: ``mode`` from t_start until t_end (inf: open-ended), then idle."""

    t_start: float
    t_end: float
    mode: str
    command: str
    command_id: int


class _RejectedError(Exception):
    def __init__(self, field: str, value: object, valid: str) -> None:
        super().__init__(f"{field} = {excerpt(value) if isinstance(value, str) else value!r}: {valid}")


class SpeedCommander:
    """Setpoint trajectory of the rig, changed by `SpeedCommand`s.

    Parameters
    ----------
    limits : SpeedLimits
    initial_rpm : float
        Setpoint at ``t0_s`` (rpm), within the limits.
    t0_s : float
        Start time (s); the trajectory's phase is 0 there, like a `Simulator` started on `profile_at`.
    """

    def __init__(self, limits: SpeedLimits, initial_rpm: float, t0_s: float = 0.0) -> None:
        if not (math.isfinite(initial_rpm) and limits.min_rpm <= initial_rpm <= limits.max_rpm):
            raise ConfigError("initial_rpm", initial_rpm,
                              f"a speed in [{limits.min_rpm:g}, {limits.max_rpm:g}] rpm")
        if not math.isfinite(t0_s):
            raise ConfigError("t0_s", t0_s, "a finite time (s)")
        self.limits = limits
        self._t = [float(t0_s)]
        self._rpm = [float(initial_rpm)]
        self._profile = SpeedProfile.from_knots(self._t, np.asarray(self._rpm) * RPM)
        self._activities = [_Activity(float(t0_s), float(t0_s), "idle", "", 0)]
        self._t_last = float(t0_s)
        self._latched = False

    # -- queries ---------------------------------------------------------------------------------------------
    @property
    def profile(self) -> SpeedProfile:
        """The whole trajectory since ``t0_s``."""
        return self._profile

    def setpoint_rpm(self, t_s: float) -> float:
        """Commanded speed at ``t_s`` (rpm)."""
        return float(np.interp(t_s, self._t, self._rpm))

    def profile_at(self, t_s: float) -> SpeedProfile:
        """The trajectory from t_s on, for `Simulator.update_profile`.

        It starts at the last knot strictly before ``t_s`` (or the first knot), so it is exact over the
        segment that contains t_s and everything after, with the same phase values: the simulator's recent
        past, at most one integrator step before t_s, lies in that segment when t_s is the integrator's time
        (steps never cross a knot).
        """
        kt = self._profile.knots_t
        i = max(int(np.searchsorted(kt, t_s, side="left")) - 1, 0)
        p = self._profile
        return SpeedProfile(p.knots_t[i:], p.knots_omega[i:], p.knots_phase[i:])

    def status(self, t_s: float) -> CommanderStatus:
        """Active command and mode at ``t_s``."""
        act = next(a for a in reversed(self._activities) if a.t_start <= t_s or a is self._activities[0])
        if t_s >= act.t_end and act.mode != "estop":
            return CommanderStatus(float(t_s), self.setpoint_rpm(t_s), "idle", "", 0)
        return CommanderStatus(float(t_s), self.setpoint_rpm(t_s), act.mode, act.command, act.command_id)

    @property
    def last_command_s(self) -> float:
        """Time the latest command was applied (s); a new one may not be applied before it."""
        return self._t_last

    def knots_from(self, t_s: float) -> tuple[list[float], list[float]]:
        """The trajectory from ``t_s`` on as knots (s, rpm), the first at ``t_s`` itself."""
        i = int(np.searchsorted(self._t, t_s, side="right"))
        return [float(t_s)] + self._t[i:], [self.setpoint_rpm(t_s)] + self._rpm[i:]

    def mode_until(self, t_s: float) -> tuple[str, float]:
        """The mode at ``t_s`` and when it ends (s; inf when open-ended, e.g. a latched e-stop)."""
        act = next(a for a in reversed(self._activities) if a.t_start <= t_s or a is self._activities[0])
        if t_s >= act.t_end and act.mode != "estop":
            return "idle", math.inf
        return act.mode, math.inf if act.mode == "estop" else act.t_end

    # -- commands --------------------------------------------------------------------------------------------
    def apply(self, cmd: SpeedCommand, t_s: float) -> CommandResult:
        """Apply ``cmd`` from time ``t_s`` (s, not before the last command's time), or reject it unchanged."""
        try:
            if not (math.isfinite(t_s) and t_s >= self._t_last):
                raise _RejectedError("t_s", t_s,
                                     f"a finite time >= the last command's time {self._t_last:g} s")
            knots, mode, t_end = self._plan(cmd, float(t_s))
        except _RejectedError as e:
            return CommandResult(False, str(e), self.status(t_s if math.isfinite(t_s) else self._t_last))
        self._commit(float(t_s), knots, _Activity(float(t_s), t_end, mode, cmd.command, int(cmd.id)))
        if cmd.command == "estop":
            self._latched = True
        elif cmd.command == "reset":
            self._latched = False
        return CommandResult(True, "", self.status(t_s))

    def _plan(self, cmd: SpeedCommand, t: float) -> tuple[list[tuple[float, float]], str, float]:
        """New knots (t, rpm) after t (the setpoint at t is kept), the mode and when it ends."""
        lim = self.limits
        name = cmd.command
        if name not in COMMANDS:
            raise _RejectedError("command", name, f"one of {', '.join(COMMANDS)}")
        if self._latched and name not in ("estop", "reset"):
            raise _RejectedError("command", name, "e-stop latched: send reset first")
        s0 = self.setpoint_rpm(t)
        if name == "estop":
            knots = _ramp(t, s0, min(s0, lim.min_rpm), lim.estop_rate_rpm_per_s)
            return knots, "estop", math.inf
        if name == "reset":
            return [], "idle", t
        if name == "dwell":
            d = cmd.duration_s
            if not (math.isfinite(d) and d > 0):
                raise _RejectedError("duration_s", d, "a finite duration > 0 (s)")
            return [], "hold", t + d
        if name == "goto":
            target = self._speed("target_rpm", cmd.target_rpm)
            knots = _ramp(t, s0, target, self._rate("rate_rpm_per_s", cmd.rate_rpm_per_s))
            return knots, "ramp", knots[-1][0] if knots else t
        if name in ("runup", "coastdown"):
            a, b = self._speed("from_rpm", cmd.from_rpm), self._speed("to_rpm", cmd.to_rpm)
            if (name == "runup" and not b > a) or (name == "coastdown" and not b < a):
                rel = ">" if name == "runup" else "<"
                raise _RejectedError("to_rpm", b, f"{rel} from_rpm = {a:g} rpm for a {name}")
            rate = self._rate("rate_rpm_per_s", cmd.rate_rpm_per_s)
            start = s0 if abs(a - s0) <= FROM_TOLERANCE_RPM else a
            approach = _ramp(t, s0, start, rate)
            t1 = approach[-1][0] if approach else t
            knots = approach + _ramp(t1, start, b, rate)
            return knots, "ramp", knots[-1][0]
        # profile
        try:
            segments = parse_profile(cmd.profile)
        except ConfigError as e:
            raise _RejectedError("profile", cmd.profile, e.valid) from None
        knots, speed, tk = [], s0, t
        for seg in segments:
            if isinstance(seg, Hold):
                if abs(seg.speed_rpm - speed) > FROM_TOLERANCE_RPM:
                    raise _RejectedError("profile", f"hold:{seg.speed_rpm:g}",
                                    f"a hold must be at the current setpoint {speed:g} rpm; ramp first")
                tk += seg.duration_s
                knots.append((tk, speed))
            elif isinstance(seg, Ramp):
                target = self._speed("profile", seg.target_rpm)
                rate = self._rate("profile", seg.rate_rpm_per_s)
                r = _ramp(tk, speed, target, rate)
                knots += r
                tk, speed = (r[-1][0], target) if r else (tk, speed)
        return knots, "profile", tk

    def _speed(self, field: str, v: float) -> float:
        lim = self.limits
        if not (math.isfinite(v) and lim.min_rpm <= v <= lim.max_rpm):
            raise _RejectedError(field, v, f"a speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] rpm")
        return float(v)

    def _rate(self, field: str, v: float) -> float:
        lim = self.limits
        if not (math.isfinite(v) and 0 < v <= lim.max_rate_rpm_per_s):
            raise _RejectedError(field, v, f"a ramp rate in (0, {lim.max_rate_rpm_per_s:g}] rpm/s")
        return float(v)

    def _commit(self, t: float, knots: list[tuple[float, float]], activity: _Activity) -> None:
        s0 = self.setpoint_rpm(t)
        i = int(np.searchsorted(self._t, t, side="left"))
        # Keep the past up to t, a knot at t with the speed there (continuity), then the new plan.
        ts, rpm = self._t[:i] + [t], self._rpm[:i] + [s0]
        for tk, sk in knots:
            if tk > ts[-1]:
                ts.append(tk)
                rpm.append(sk)
        self._t, self._rpm = ts, rpm
        # Phases are re-accumulated from t0 in the same order, so the knots before t keep their exact values.
        self._profile = SpeedProfile.from_knots(ts, np.asarray(rpm) * RPM)
        last = self._activities[-1]
        if last.t_end > t:
            self._activities[-1] = _Activity(last.t_start, t, last.mode, last.command, last.command_id)
        self._activities.append(activity)
        self._t_last = t


def _ramp(t: float, s0: float, s1: float, rate: float) -> list[tuple[float, float]]:
    """Knots of a constant-rate ramp s0 → s1 starting at t ([] when already there)."""
    if s1 == s0:
        return []
    return [(t + abs(s1 - s0) / rate, s1)]
