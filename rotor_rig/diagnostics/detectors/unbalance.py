"""Unbalance change (blade loss, a deposit shed, a balancing weight): a step of the 1X vector at every probe
at once, at steady speed (MODEL.md §16.4).

An unbalance change is a change of the 1X forcing alone, so in a linear machine every probe's 1X vector
jumps by the receptance times the change, within the revolution of the step (plus a transient of a few
revolutions). The test at each revolution compares the mean 1X vector of the `step_after` latest
revolutions with the mean of the `step_before` revolutions that end `step_gap` revolutions before them:

* the speed is steady over the whole window;
* at EVERY probe the difference exceeds its threshold (`rotor_rig.diagnostics.machine.change_threshold`:
  `step_rel` of the vector before, `noise_k` noise deviations, `step_floor_m`);
* within each of the two windows the vector moves by at most `step_drift` of the step (a step, not the slow
  change of a growing crack or a wearing seal);
* no journal centerline moves by `preload_on` of the bearing clearance (that is a radial load, the
  ``preload`` condition; a larger orbit in the nonlinear film moves the journals a little, too) and no
  plane shows rub evidence (a rub changes 1X as well);
* the step happens within one revolution: at every probe, the change over two consecutive revolutions
  across the gap (the revolution the step falls in and the next) carries at least `step_jump` of it.

The event is reported whole, dated at that revolution and cleared at the revolution that decided it;
``value`` is the size of the step, the largest 1X vector change over the probes (m). The window then starts
again after the step.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..events import Event
from ..machine import MachineRevolution, MachineSettings, change_threshold, is_steady, mean, rms

__all__ = ["UnbalanceChangeDetector"]


class UnbalanceChangeDetector:
    """Condition ``unbalance_change`` of the machine (probe ``"machine"``).

    Parameters
    ----------
    settings : MachineSettings
    bearing_clearance_m : float
        Radial clearance of the journal bearings (m): the scale of a journal's centerline shift.
    """

    conditions = ("unbalance_change",)

    def __init__(self, settings: MachineSettings, bearing_clearance_m: float) -> None:
        self.s, self.clearance = settings, float(bearing_clearance_m)
        n = settings.step_before + settings.step_gap + settings.step_after
        self.window: deque[MachineRevolution] = deque(maxlen=n)
        self.values: dict[str, dict[str, float]] = {"unbalance_change": {}}
        self.steps = 0

    def update(self, revolution: MachineRevolution) -> list[Event]:
        s, w = self.s, self.window
        w.append(revolution)
        if len(w) < w.maxlen:
            return []
        # A step at every probe shows between the last revolution before the gap and the latest one: half
        # of the smallest step that counts, at every probe, or nothing to test (most revolutions).
        v0, v1 = w[s.step_before - 1].v1, revolution.v1
        if np.any(np.abs(v1 - v0) < 0.5 * np.maximum(s.step_rel * np.abs(v0), s.step_floor_m)):
            return []
        if not is_steady(w, s.speed_tol):
            return []
        revs = list(w)
        before, after = revs[:s.step_before], revs[-s.step_after:]
        if max(r.rub_evidence for r in revs) >= s.rub_evidence or any(r.rub_active for r in revs):
            return []
        v_b, v_a = mean(before, "v1"), mean(after, "v1")
        step = np.abs(v_a - v_b)
        thr = change_threshold(v_b, rms(before, "noise"), len(before), rms(after, "noise"), len(after),
                               rel=s.step_rel, k=s.noise_k, floor=s.step_floor_m)
        self.values["unbalance_change"] = {"smallest_step_over_threshold": float(np.min(step / thr))}
        if not np.all(step >= thr):
            return []
        h_b, h_a = len(before) // 2, len(after) // 2
        drift_b = np.abs(mean(before[h_b:], "v1") - mean(before[:h_b], "v1"))
        drift_a = np.abs(mean(after[h_a:], "v1") - mean(after[:h_a], "v1"))
        if np.any(drift_b > s.step_drift * step) or np.any(drift_a > s.step_drift * step):
            return []
        bearing = revolution.bearing
        if np.any(bearing):
            shift = np.abs(mean(after, "centerline") - mean(before, "centerline"))[bearing]
            if np.max(shift) >= s.preload_on * self.clearance:
                return []
        # The step happens within a revolution, which the fits of that revolution and the next share (it
        # falls inside one): those two must carry `step_jump` of the whole step (a drift spreads it).
        v = np.array([r.v1 for r in revs[s.step_before - 1:s.step_before + s.step_gap + 1]])
        jumps = np.abs(v[2:] - v[:-2])
        j = int(np.argmax(np.sum(jumps, axis=1)))
        if np.any(jumps[j] < s.step_jump * step):
            return []
        # Dated at the first of the two that moves by a quarter of the step: the one the step falls in.
        single = np.sum(np.abs(np.diff(v[j:j + 3], axis=0)), axis=1)
        m = j + 1 if single[0] >= 0.25 * float(np.sum(step)) else j + 2
        first = revs[s.step_before - 1 + m]
        k = int(np.argmax(step))
        rel = step / np.maximum(np.abs(v_b), 1e-12)
        event = Event(condition="unbalance_change", probe="machine", onset_s=first.t_open_s,
                      clear_s=revolution.t_open_s, revolution=first.revolution, value=float(step[k]),
                      detail=f"1X step at every probe: largest {step[k] * 1e6:.1f} um at "
                             f"{revolution.probes[k]}, smallest {100 * float(np.min(rel)):.0f} % of the 1X "
                             "before")
        self.values["unbalance_change"] = {"step_m": float(step[k]), "smallest_rel": float(np.min(rel))}
        self.steps += 1
        w.clear()
        return [event]

    def reset(self) -> None:
        """The window must hold consecutive revolutions: start it over."""
        self.window.clear()

    def rebaseline(self) -> None:
        """A preload or a crack changed the 1X too: the window before it no longer describes the machine."""
        self.window.clear()

    def active(self, condition: str) -> bool:
        return False
