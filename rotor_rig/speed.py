"""Speed profiles: the rotor's commanded speed Ω(t) and phase φ(t) as a piecewise-linear schedule.

A profile is a list of segments, ``hold:RPM:SECONDS`` (constant speed) and ``ramp:TARGET_RPM:RPM_PER_S``
(constant acceleration), e.g. ``"hold:2500:20,ramp:6000:1000,hold:6000:5"``. The run starts at the first
segment's speed (a leading ramp starts from its ``start_rpm``). The phase is the exact integral of the
piecewise-linear speed, so the keyphasor instants φ = 2πk are exact too.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

RPM = 2.0 * np.pi / 60.0  # rad/s per rpm


@dataclass(frozen=True, slots=True)
class Hold:
    """Constant speed ``speed_rpm`` for ``duration_s``."""

    speed_rpm: float
    duration_s: float


@dataclass(frozen=True, slots=True)
class Ramp:
    """Constant acceleration to ``target_rpm`` at ``rate_rpm_per_s`` (> 0, sign chosen by direction)."""

    target_rpm: float
    rate_rpm_per_s: float


Segment = Hold | Ramp


@dataclass(frozen=True)
class SpeedProfile:
    """Piecewise-linear speed schedule starting at time ``t0_s``.

    Attributes
    ----------
    knots_t : numpy.ndarray
        Knot times (s), strictly increasing.
    knots_omega : numpy.ndarray
        Speed at the knots (rad/s); linear in between, constant after the last knot.
    knots_phase : numpy.ndarray
        Exact phase φ at the knots (rad), φ(t0) = 0.
    """

    knots_t: np.ndarray
    knots_omega: np.ndarray
    knots_phase: np.ndarray

    @staticmethod
    def from_knots(t: Sequence[float], omega: Sequence[float], phase0: float = 0.0) -> SpeedProfile:
        """Build from knot times (s) and speeds (rad/s)."""
        t = np.asarray(t, dtype=float)
        w = np.asarray(omega, dtype=float)
        if t.ndim != 1 or t.shape != w.shape or len(t) < 1:
            raise ValueError("knot times and speeds must be 1-D arrays of equal length >= 1")
        if np.any(np.diff(t) <= 0):
            raise ValueError("knot times must be strictly increasing")
        if np.any(~np.isfinite(w)) or np.any(w < 0):
            raise ConfigError("speed", float(w.min()), "speeds must be finite and >= 0 rpm")
        phase = np.empty_like(t)
        phase[0] = phase0
        phase[1:] = phase0 + np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))
        for a in (t, w, phase):
            a.flags.writeable = False
        return SpeedProfile(t, w, phase)

    @staticmethod
    def constant(speed_rpm: float) -> SpeedProfile:
        """Constant speed forever."""
        return SpeedProfile.from_knots([0.0], [speed_rpm * RPM])

    @staticmethod
    def from_segments(segments: Sequence[Segment], start_rpm: float | None = None) -> SpeedProfile:
        """Build from hold/ramp segments; a leading ramp needs ``start_rpm``."""
        if not segments:
            raise ConfigError("--profile", "", "at least one segment, e.g. hold:2500:20")
        first = segments[0]
        if isinstance(first, Hold):
            speed = first.speed_rpm
        elif start_rpm is not None:
            speed = start_rpm
        else:
            raise ConfigError("--profile", first,
                              "a profile must start with a hold segment (or give a start speed)")
        t = 0.0
        ts, ws = [0.0], [speed]
        for seg in segments:
            if isinstance(seg, Hold):
                if seg.speed_rpm != speed:
                    # A hold at a new speed would be a step change in speed: infinite acceleration.
                    raise ConfigError("--profile", f"hold:{seg.speed_rpm:g}",
                                      f"a hold must be at the current speed ({speed:g} rpm); ramp first")
                t += seg.duration_s
            else:
                dt = abs(seg.target_rpm - speed) / seg.rate_rpm_per_s
                t += dt
                speed = seg.target_rpm
            if t > ts[-1]:
                ts.append(t)
                ws.append(speed)
        return SpeedProfile.from_knots(ts, np.asarray(ws) * RPM)

    @staticmethod
    def parse(text: str) -> SpeedProfile:
        """Parse ``"hold:RPM:SECONDS,ramp:TARGET_RPM:RPM_PER_S,..."``."""
        return SpeedProfile.from_segments(parse_segments(text))

    @property
    def duration_s(self) -> float:
        """Time of the last knot (s); the speed stays constant afterwards."""
        return float(self.knots_t[-1])

    def omega(self, t: np.ndarray | float) -> np.ndarray:
        """Ω(t) in rad/s."""
        return np.interp(t, self.knots_t, self.knots_omega)

    def phase(self, t: np.ndarray | float) -> np.ndarray | float:
        """φ(t) in rad (exact integral of Ω)."""
        if np.ndim(t) == 0:
            return self._phase_at(float(t))
        ta = np.atleast_1d(np.asarray(t, dtype=float))
        kt, kw, kp = self.knots_t, self.knots_omega, self.knots_phase
        i = np.clip(np.searchsorted(kt, ta, side="right") - 1, 0, len(kt) - 1)
        inner = (i < len(kt) - 1) & (ta >= kt[0])
        acc = np.zeros_like(ta)
        j = i[inner]
        acc[inner] = (kw[j + 1] - kw[j]) / (kt[j + 1] - kt[j])
        s = ta - kt[i]
        return kp[i] + kw[i] * s + 0.5 * acc * s * s

    def _phase_at(self, t: float) -> float:
        """`phase` of one time: the same arithmetic in Python floats (the same bits), without the ten array
        operations that cost 40 µs for one value."""
        kt, kw, kp = self.knots_t, self.knots_omega, self.knots_phase
        n = len(kt)
        i = min(max(bisect.bisect_right(kt, t) - 1, 0), n - 1)
        acc = 0.0
        if i < n - 1 and t >= kt[0]:
            acc = float((kw[i + 1] - kw[i]) / (kt[i + 1] - kt[i]))
        s = t - float(kt[i])
        return float(kp[i] + kw[i] * s + 0.5 * acc * s * s)

    def spliced(self, t_apply_s: float, knots_t: Sequence[float],
                knots_omega: Sequence[float]) -> SpeedProfile:
        """This profile up to ``t_apply_s``, then a new trajectory (a live speed command).

        The new trajectory (knot times in s, speeds in rad/s as in `from_knots`) was planned to start at
        ``knots_t[0]``. Applied on time (``t_apply_s == knots_t[0]``) the result is exactly it from there on.
        Applied late (the simulator had already passed ``knots_t[0]``), it runs delayed by
        ``t_apply_s - knots_t[0]``. Either way the speed at ``t_apply_s`` stays this profile's, so there is
        no speed step, and the knots before it keep their exact phases.

        Raises
        ------
        ValueError
            If ``t_apply_s`` is before the new trajectory's start or the knots are not increasing.
        """
        kt = np.asarray(knots_t, dtype=float)
        kw = np.asarray(knots_omega, dtype=float)
        if kt.ndim != 1 or kt.shape != kw.shape or len(kt) < 1:
            raise ValueError("trajectory knot times and speeds must be 1-D arrays of equal length >= 1")
        if not t_apply_s >= kt[0]:
            raise ValueError(f"t_apply_s = {t_apply_s!r} must be >= the trajectory's start {kt[0]!r} s")
        if np.any(np.diff(kt) <= 0):
            raise ValueError("trajectory knot times must be strictly increasing")
        delay = t_apply_s - kt[0]
        keep = self.knots_t < t_apply_s
        t = np.concatenate([self.knots_t[keep], [t_apply_s], kt[1:] + delay])
        w = np.concatenate([self.knots_omega[keep], [float(self.omega(t_apply_s))], kw[1:]])
        return SpeedProfile.from_knots(t, w, float(self.knots_phase[0]))

    def max_rpm(self) -> float:
        return float(self.knots_omega.max() / RPM)

    def min_rpm(self) -> float:
        return float(self.knots_omega.min() / RPM)


def parse_segments(text: str) -> list[Segment]:
    """Parse a comma-separated segment list; raise ConfigError naming the bad segment."""
    segments: list[Segment] = []
    for raw in text.split(","):
        part = raw.strip()
        fields = part.split(":")
        if len(fields) != 3 or fields[0] not in ("hold", "ramp"):
            raise ConfigError("--profile", part, "segments are hold:RPM:SECONDS or ramp:TARGET_RPM:RPM_PER_S")
        try:
            a, b = float(fields[1]), float(fields[2])
        except ValueError:
            raise ConfigError("--profile", part, "segment numbers must be numeric") from None
        if not (np.isfinite(a) and np.isfinite(b)) or a < 0:
            raise ConfigError("--profile", part, "speed must be a finite number >= 0 rpm")
        if fields[0] == "hold":
            if b <= 0:
                raise ConfigError("--profile", part, "hold duration must be > 0 s")
            segments.append(Hold(a, b))
        else:
            if b <= 0:
                raise ConfigError("--profile", part, "ramp rate must be > 0 rpm/s")
            segments.append(Ramp(a, b))
    return segments
