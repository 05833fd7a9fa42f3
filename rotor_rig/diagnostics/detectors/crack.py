"""Breathing transverse crack: the 2X of a stiffness that opens and closes once per revolution under the
static sag (MODEL.md §16.6; Gasch 1993; Bently & Hatch 2002, ch. 22). Two tests:

**On a run-up** through half the first critical (`rotor_rig.diagnostics.design.DesignData.critical_2x_rpm`,
the speed where 2X meets the lowest lightly damped lateral mode, from the design data). A breathing
crack's 2X forcing is the sag itself, constant in speed, so below the resonance its 2X response is nearly
flat; the 2X of a nonlinear oil film, or of gravity on an anisotropic one, is driven by the 1X orbit and
grows as its square. Over a rising sweep that started below the `runup_low` band: at some probe the mean
2X in the low band is at least `runup_floor_m` (and `noise_k` noise deviations), it grows to the
`runup_mid` band by at most `runup_growth` × (the 1X growth)², and it peaks in the `runup_peak` band at
`runup_peak_ratio` times the low band. Decided once the speed has left the peak band, so before the run-up
ends; the event is raised at that revolution and stays raised (the crack does not heal).

**At constant speed** (a crack that grows): against a steady `rotor_rig.diagnostics.machine.Reference`, the
mean 2X vector of the latest `average_revs` revolutions of some probe has moved by at least `crack_2x_rel`
of the reference 2X amplitude (and `crack_2x_floor_m`, and `noise_k` noise deviations), by a relative
amount at least `crack_dominance` times the largest relative 1X change over the probes, with no journal
centerline shift (`preload_off` of the clearance: that is a preload) and no rub evidence, for `n_on`
revolutions; cleared after `n_off` revolutions without.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..design import DesignData
from ..events import Event, Latch
from ..machine import MachineRevolution, MachineSettings, Reference, change_threshold, is_steady, mean, rms
from .base import latch_events

__all__ = ["CrackDetector"]

SWEEP_MIN_REVS = 10
"""Revolutions of a rising sweep before the design's 2X critical is looked up."""


class CrackDetector:
    """Condition ``crack`` of the machine (probe ``"machine"``).

    Parameters
    ----------
    settings : MachineSettings
    design : DesignData or None
        The machine's design data (None: no run-up test).
    """

    conditions = ("crack",)

    def __init__(self, settings: MachineSettings, design: DesignData | None) -> None:
        self.s, self.design = settings, design
        self.clearance = design.bearing_clearance_m if design is not None else float("inf")
        n = max(settings.reference_revs, settings.average_revs)
        self.recent: deque[MachineRevolution] = deque(maxlen=n)
        self.reference: Reference | None = None
        self.latch = Latch("crack", "machine", settings.n_on, settings.n_off)
        self.sweep: list[MachineRevolution] = []
        self.decided = False  # on this sweep
        self.runup_found = False  # the crack event came from a run-up: it stays raised
        self._critical: float | None | bool = False  # False: not looked up yet
        self.values: dict[str, dict[str, float]] = {"crack": {}}

    # -- the run-up test ---------------------------------------------------------------------------------

    def _critical_2x(self) -> float | None:
        if self._critical is False:
            self._critical = self.design.critical_2x_rpm() if self.design is not None else None
        return self._critical  # type: ignore[return-value]

    def _runup(self, revolution: MachineRevolution) -> list[Event]:
        s, sw = self.s, self.sweep
        if sw and revolution.speed_rpm <= sw[-1].speed_rpm * (1 + 1e-9):
            sw.clear()
            self.decided = False
        sw.append(revolution)
        if self.decided or len(sw) < SWEEP_MIN_REVS or self.runup_found or self.design is None:
            return []
        crit = self._critical_2x()
        if crit is None or revolution.speed_rpm <= s.runup_peak[1] * crit:
            return []
        self.decided = True
        rpm = np.array([r.speed_rpm for r in sw]) / crit
        if rpm[0] > s.runup_low[0]:
            return []  # the sweep began above the low band: no 2X below the resonance to judge
        low = [r for r, x in zip(sw, rpm, strict=True) if s.runup_low[0] <= x <= s.runup_low[1]]
        mid = [r for r, x in zip(sw, rpm, strict=True) if s.runup_mid[0] <= x <= s.runup_mid[1]]
        peak = [r for r, x in zip(sw, rpm, strict=True) if s.runup_peak[0] <= x <= s.runup_peak[1]]
        if len(low) < 3 or len(mid) < 3 or len(peak) < 3:
            return []
        a2_low, a2_mid = _mean_abs(low, "v2"), _mean_abs(mid, "v2")
        a1_low, a1_mid = _mean_abs(low, "v1"), _mean_abs(mid, "v1")
        a2_peak = np.max([np.abs(r.v2) for r in peak], axis=0)
        sigma = rms(low, "noise") / np.sqrt(len(low))
        floor = np.maximum(s.runup_floor_m, s.noise_k * sigma)
        growth = a2_mid / np.maximum(a2_low, 1e-12)
        limit = s.runup_growth * (a1_mid / np.maximum(a1_low, 1e-12)) ** 2
        ok = (a2_low >= floor) & (growth <= limit) & (a2_peak >= s.runup_peak_ratio * a2_low)
        self.values["crack"] = {"critical_2x_rpm": float(crit), "probes_with_static_2x": float(np.sum(ok))}
        if not np.any(ok):
            return []
        k = int(np.argmax(np.where(ok, a2_peak, -1.0)))
        self.runup_found = True
        self.latch.event = Event(
            condition="crack", probe="machine", onset_s=revolution.t_open_s, revolution=revolution.revolution,
            value=float(a2_peak[k]),
            detail=f"2X peak {a2_peak[k] * 1e6:.1f} um at {revolution.probes[k]} near "
                   f"{crit:.0f} rpm (half the first critical) over a 2X of {a2_low[k] * 1e6:.2f} um below it "
                   f"that grew x{growth[k]:.2f} while 1X grew x{a1_mid[k] / a1_low[k]:.2f}")
        return [self.latch.event]

    # -- the constant-speed test -------------------------------------------------------------------------

    def _drift(self, revolution: MachineRevolution) -> list[Event]:
        s = self.s
        self.recent.append(revolution)
        ref = self.reference
        if ref is not None and not ref.applies(revolution.speed_rpm, s.reference_speed_tol):
            self.reference = ref = None
        if ref is None:
            if not self.latch.active:
                self._take_reference()
            return []
        base2 = np.maximum(np.abs(ref.v2), s.crack_2x_floor_m)
        if not self.latch.active and not self.latch.pending:
            # The latest revolution alone within half of what one revolution would need, everywhere: a
            # growing 2X shows in the latest revolution first, so there is nothing to test yet.
            quick = change_threshold(base2, ref.noise, ref.n, revolution.noise, 1, rel=s.crack_2x_rel,
                                     k=s.noise_k, floor=s.crack_2x_floor_m)
            if np.all(np.abs(revolution.v2 - ref.v2) < 0.5 * quick):
                return []
        cur = list(self.recent)[-s.average_revs:]
        v1, v2 = mean(cur, "v1"), mean(cur, "v2")
        d2 = np.abs(v2 - ref.v2)
        thr = change_threshold(base2, ref.noise, ref.n, rms(cur, "noise"), len(cur), rel=s.crack_2x_rel,
                               k=s.noise_k, floor=s.crack_2x_floor_m)
        rel1 = np.abs(v1 - ref.v1) / np.maximum(np.abs(ref.v1), 1e-12)
        rel2 = d2 / base2
        shift = np.abs(mean(cur, "centerline") - ref.centerline)[revolution.bearing]
        journals_still = not len(shift) or float(np.max(shift)) < s.preload_off * self.clearance
        rub_free = revolution.rub_evidence < s.rub_evidence and not revolution.rub_active
        hit = (d2 >= thr) & (rel2 >= s.crack_dominance * float(np.max(rel1)))
        on = bool(np.any(hit) and journals_still and rub_free)
        off = bool(np.all(d2 < 0.5 * thr))
        k = int(np.argmax(d2 / thr))
        self.values["crack"] = {"change_2x_m": float(d2[k]), "rel_2x": float(rel2[k]),
                                "largest_rel_1x": float(np.max(rel1))}
        detail = (f"2X vector at {revolution.probes[k]} moved {d2[k] * 1e6:.2f} um "
                  f"({rel2[k]:.1f}x its reference) at constant speed, 1X at most {100 * np.max(rel1):.0f} %")
        return latch_events(self.latch.update(on, off, revolution.t_open_s, revolution.revolution,
                                              value=float(d2[k]), detail=detail))

    def _take_reference(self) -> None:
        s = self.s
        revs = list(self.recent)[-s.reference_revs:]
        if len(revs) < s.reference_revs or not is_steady(revs, s.speed_tol):
            return
        if any(r.rub_evidence >= s.rub_evidence or r.rub_active for r in revs):
            return
        v2 = np.array([r.v2 for r in revs])
        half = len(revs) // 2
        settle = np.abs(v2[half:].mean(axis=0) - v2[:half].mean(axis=0))
        if np.any(settle > 0.25 * np.maximum(np.abs(v2.mean(axis=0)), s.crack_2x_floor_m)):
            return  # the 2X still moving: a start-up transient or a change settling
        self.reference = Reference.of(revs)

    # -- the detector ------------------------------------------------------------------------------------

    def update(self, revolution: MachineRevolution) -> list[Event]:
        out = self._runup(revolution)
        if self.runup_found:
            return out
        return out + self._drift(revolution)

    def reset(self) -> None:
        """The sweep and the latest revolutions must be consecutive."""
        self.sweep.clear()
        self.recent.clear()
        self.decided = False

    def rebaseline(self) -> None:
        """An unbalance change or a preload moved the state: take the reference again, unless raised."""
        if not self.latch.active:
            self.reference = None
            self.recent.clear()

    def active(self, condition: str) -> bool:
        return self.latch.active


def _mean_abs(revs: list[MachineRevolution], name: str) -> np.ndarray:
    """Mean amplitude of a per-probe vector over ``revs``."""
    return np.mean([np.abs(getattr(r, name)) for r in revs], axis=0)
