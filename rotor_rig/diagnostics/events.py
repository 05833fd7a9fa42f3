"""What the monitor reports: per-revolution `Features` and condition `Event`s, and the alarm `Latch`."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Literal

__all__ = ["CONDITIONS", "Condition", "Event", "Features", "Latch", "PlaneFeatures", "ProbeFeatures"]

Condition = Literal["rub", "subharmonic", "oil_whirl", "resonance", "alert", "danger", "chaos",
                    "unbalance_change", "preload", "crack", "sensor_fault"]
CONDITIONS: tuple[str, ...] = ("rub", "subharmonic", "oil_whirl", "resonance", "alert", "danger", "chaos",
                               "unbalance_change", "preload", "crack", "sensor_fault")
"""Every condition the monitor reports. ``subharmonic`` is a fractional line locked to the keyphasor (rub's
½X, ⅓X, ...), ``oil_whirl`` a forward line at 0.38–0.49X that keeps its order as the speed changes; the
machine conditions ``unbalance_change``, ``preload`` and ``crack`` are judged over every plane at once
(`rotor_rig.diagnostics.machine.MachineRevolution`)."""


@dataclass(frozen=True)
class Event:
    """One occurrence of a condition.

    Attributes
    ----------
    condition : str
        One of `CONDITIONS`.
    probe : str
        Where: a plane (``"disk2"``), a channel (``"disk2_x"``), ``"keyphasor"``, ``"speed"``, ``"blocks"``,
        or ``"machine"`` for a condition judged over every plane at once (unbalance change, preload, crack).
    onset_s : float
        Time the condition began (s, the data's clock): the start of the first revolution that showed it
        (for a spectrum-based condition, of the last revolution of the first window that showed it; for a
        resonance, the entry into the half-power band).
    clear_s : float or None
        Time it ended (s); None while active.
    order : float or None
        Order of the line involved (subharmonic, oil whirl, resonance: 1.0), else None.
    revolution : int
        Index of the revolution at the onset (keyphasor count, 0 = the first pulse seen), −1 if none.
    value : float or None
        The key figure: rub score, line amplitude (m), critical speed (rpm), peak-to-peak (m), the size of an
        unbalance change's 1X step (m), a preload's centerline shift (m), a crack's 2X change (m), ...
    detail : str
        A short human-readable reason.
    """

    condition: str
    probe: str
    onset_s: float
    clear_s: float | None = None
    order: float | None = None
    revolution: int = -1
    value: float | None = None
    detail: str = ""

    @property
    def active(self) -> bool:
        return self.clear_s is None


@dataclass(frozen=True)
class ProbeFeatures:
    """Per-revolution figures of one probe (m, deg).

    Attributes
    ----------
    amp_1x, amp_2x : float
        0-peak amplitudes (m).
    phase_1x_deg, phase_2x_deg : float
        Phase lags from the keyphasor, Bently convention, in [0, 360).
    pp : float
        Overall peak-to-peak of the raw samples over the revolution (m).
    dc : float
        Mean over the revolution (m).
    """

    amp_1x: float
    phase_1x_deg: float
    amp_2x: float
    phase_2x_deg: float
    pp: float
    dc: float


@dataclass(frozen=True)
class PlaneFeatures:
    """Per-revolution figures of one X/Y plane.

    Attributes
    ----------
    centerline_x, centerline_y : float
        Mean shaft position (m) from the DC of the pair.
    max_radius : float
        Largest |(x, y)| over the revolution (m), from the casing-fixed origin of the probes.
    rub_score : float
        The rub indicator's combined score (>= 1 means rub evidence), see `rotor_rig.diagnostics.rub`.
    """

    centerline_x: float
    centerline_y: float
    max_radius: float
    rub_score: float


@dataclass(frozen=True)
class Features:
    """Everything measured over one revolution.

    Attributes
    ----------
    revolution : int
        Index of the revolution (0 opens at the first keyphasor pulse seen).
    t_start_s, t_end_s : float
        The keyphasor instants that open and close it (s).
    speed_rpm : float
        Mean speed over it, 60 / (t_end − t_start).
    probes : Mapping[str, ProbeFeatures]
        Per analysed channel (channels of a plane with bad data are left out).
    planes : Mapping[str, PlaneFeatures]
        Per analysed plane.
    lines : Mapping[str, tuple]
        Per plane, the non-harmonic lines (`rotor_rig.diagnostics.spectra.Line`) of the latest spectrum
        window.
    """

    revolution: int
    t_start_s: float
    t_end_s: float
    speed_rpm: float
    probes: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    planes: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    lines: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))


class Latch:
    """An alarm with time delay and hysteresis: raise after ``n_on`` consecutive revolutions with the raise
    test true, clear after ``n_off`` consecutive revolutions with the clear test true.

    The onset is the start of the first revolution of the raising run, the clear time the start of the
    first revolution of the clearing run, so the times do not depend on the delays' bookkeeping.
    """

    def __init__(self, condition: str, probe: str, n_on: int = 3, n_off: int = 5) -> None:
        self.condition, self.probe = condition, probe
        self.n_on, self.n_off = int(n_on), int(n_off)
        self.event: Event | None = None
        self._run = 0
        self._run_t = 0.0
        self._run_rev = -1

    @property
    def active(self) -> bool:
        return self.event is not None

    @property
    def pending(self) -> bool:
        """A raising (or clearing) run has begun: the next revolutions may complete it."""
        return self._run > 0

    def update(self, raise_now: bool, clear_now: bool, t_s: float, revolution: int, *,
               order: float | None = None, value: float | None = None, detail: str = ""
               ) -> tuple[Event | None, Event | None]:
        """Feed one revolution; return (event raised now or None, event cleared now or None)."""
        hit = clear_now if self.active else raise_now
        if hit:
            if self._run == 0:
                self._run_t, self._run_rev = t_s, revolution
            self._run += 1
        else:
            self._run = 0
        if not self.active and self._run >= self.n_on:
            self._run = 0
            self.event = Event(condition=self.condition, probe=self.probe, onset_s=self._run_t, order=order,
                               revolution=self._run_rev, value=value, detail=detail)
            return self.event, None
        if self.active and self._run >= self.n_off:
            self._run = 0
            done, self.event = replace(self.event, clear_s=self._run_t), None
            return None, done
        return None, None
