"""Radial preload (misalignment through the bearings): a journal pushed to a higher film eccentricity, so its
centerline moves, the film stiffens and turns anisotropic, 2X rises and the orbit flattens, at constant
speed, with no resonance (MODEL.md §16.5; Bently & Hatch 2002, ch. 11).

Against a `rotor_rig.diagnostics.machine.Reference` of steady revolutions at the same speed: raised when the
mean centerline of the latest `average_revs` revolutions of a journal plane (probes at a bearing node) has
moved from the reference by `preload_on` of the bearing clearance and, at that journal, the 2X has risen by
`preload_2x_rise` or the 1X orbit has flattened by `preload_flattening`, while the other planes moved with
the journals along a straight line (`preload_bending`: a load at a journal moves the shaft as a whole, a
rub's contact force on a disk bends it), for `n_on` revolutions, with no rub evidence; cleared when every
journal is back within `preload_off` of the clearance for `n_off` revolutions. A change of speed moves the
film's equilibrium on its own, so the reference holds only at its speed; a shift that lasts at a steady
speed is not a resonance.
Without journal probes there is nothing to judge.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..events import Event, Latch
from ..machine import MachineRevolution, MachineSettings, Reference, bending, is_steady, mean
from .base import latch_events

__all__ = ["PreloadDetector"]


class PreloadDetector:
    """Condition ``preload`` of the machine (probe ``"machine"``).

    Parameters
    ----------
    settings : MachineSettings
    bearing_clearance_m : float
        Radial clearance of the journal bearings (m).
    """

    conditions = ("preload",)

    def __init__(self, settings: MachineSettings, bearing_clearance_m: float) -> None:
        self.s, self.clearance = settings, float(bearing_clearance_m)
        n = max(settings.reference_revs, settings.average_revs)
        self.recent: deque[MachineRevolution] = deque(maxlen=n)
        self.reference: Reference | None = None
        self.latch = Latch("preload", "machine", settings.n_on, settings.n_off)
        self.values: dict[str, dict[str, float]] = {"preload": {}}

    def update(self, revolution: MachineRevolution) -> list[Event]:
        s = self.s
        bearing = revolution.bearing
        if not np.any(bearing):
            return []
        self.recent.append(revolution)
        ref = self.reference
        if ref is not None and not ref.applies(revolution.speed_rpm, s.reference_speed_tol):
            self.reference = ref = None
        if ref is None:
            if not self.latch.active:
                self._take_reference()
            return []
        cur = list(self.recent)[-s.average_revs:]
        moved = mean(cur, "centerline") - ref.centerline
        shift = np.abs(moved)
        shift[~bearing] = 0.0
        k = int(np.argmax(shift))
        bend = bending(moved, revolution.axial_m, bearing)
        straight = bend is None or bend <= s.preload_bending * shift[k]
        rise = float(mean(cur, "amp_2x")[k] / max(ref.amp_2x[k], 1e-12))
        flatter = float(mean(cur, "flattening")[k] - ref.flattening[k])
        rub_free = revolution.rub_evidence < s.rub_evidence and not revolution.rub_active
        evidence = rise >= s.preload_2x_rise or flatter >= s.preload_flattening
        on = bool(shift[k] >= s.preload_on * self.clearance and evidence and rub_free and straight)
        off = bool(np.max(shift) < s.preload_off * self.clearance)
        detail = (f"{revolution.planes[k]} centerline moved {shift[k] * 1e6:.0f} um "
                  f"({100 * shift[k] / self.clearance:.0f} % of the clearance), 2X x{rise:.2f}, "
                  f"1X orbit flattening {flatter:+.2f}")
        self.values["preload"] = {"shift_m": float(shift[k]), "rise_2x": rise, "flattening_change": flatter,
                                  "bending_m": float("nan") if bend is None else bend}
        return latch_events(self.latch.update(on, off, revolution.t_open_s, revolution.revolution,
                                              value=float(shift[k]), detail=detail))

    def _take_reference(self) -> None:
        s = self.s
        revs = list(self.recent)[-s.reference_revs:]
        if len(revs) < s.reference_revs or not is_steady(revs, s.speed_tol):
            return
        if any(r.rub_evidence >= s.rub_evidence or r.rub_active for r in revs):
            return
        cl = np.array([r.centerline for r in revs])
        if np.max(np.abs(cl - cl.mean(axis=0))) > 0.5 * s.preload_off * self.clearance:
            return  # still moving (a start-up or a change settling)
        self.reference = Reference.of(revs)

    def reset(self) -> None:
        """The latest revolutions must be consecutive; the reference stays (it is the machine's)."""
        self.recent.clear()

    def rebaseline(self) -> None:
        """An unbalance change or a crack moved the state: take the reference again, unless raised."""
        if not self.latch.active:
            self.reference = None
            self.recent.clear()

    def active(self, condition: str) -> bool:
        return self.latch.active
