"""Alert and danger levels of a plane: the overall peak-to-peak against `rotor_rig.diagnostics.levels`."""

from __future__ import annotations

from ..events import Event, Latch
from ..levels import Levels
from .base import PlaneRevolution, latch_events

__all__ = ["LevelsDetector"]


class LevelsDetector:
    """Conditions ``alert`` and ``danger`` of one plane.

    Parameters
    ----------
    plane : str
    levels : Levels
    n_on, n_off : int
        Revolutions to raise / clear.
    """

    conditions = ("alert", "danger")

    def __init__(self, plane: str, levels: Levels, *, n_on: int, n_off: int) -> None:
        self.levels = levels
        self.latches = {c: Latch(c, plane, n_on, n_off) for c in self.conditions}
        self.values: dict[str, dict[str, float]] = {c: {} for c in self.conditions}

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        fit = revolution.fit
        pp = float(max(fit.pp[0], fit.pp[1]))
        alert, danger = self.levels.at(revolution.speed_rpm)
        hyst = 1 - self.levels.hysteresis
        out: list[Event] = []
        for cond, lvl in (("alert", alert), ("danger", danger)):
            detail = f"peak-to-peak {pp * 1e6:.0f} um, level {lvl * 1e6:.0f} um"
            out += latch_events(self.latches[cond].update(pp > lvl, pp < hyst * lvl, revolution.t_open_s,
                                                          revolution.revolution, value=pp, detail=detail))
            self.values[cond] = {"pp_m": pp, "level_m": lvl}
        return out

    def reset(self) -> None:
        """Nothing to forget: each revolution is judged on its own."""

    def active(self, condition: str) -> bool:
        return self.latches[condition].active
