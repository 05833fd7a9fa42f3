"""Fractional lines and oil whirl of a plane, from each new spectrum window (`rotor_rig.diagnostics.window`).

``subharmonic`` is raised while the window's strongest fractional line (n/m X below 1X, not a whirl
candidate) persists over ``n_on`` windows; ``oil_whirl`` as soon as a whirl candidate has kept its order
over the `WhirlTracker`'s windows. Both are dated at the start of the window's last revolution.
"""

from __future__ import annotations

from ..events import Event, Latch
from ..subharmonic import WhirlTracker
from .base import PlaneRevolution, latch_events

__all__ = ["SubharmonicDetector"]


class SubharmonicDetector:
    """Conditions ``subharmonic`` and ``oil_whirl`` of one plane.

    Parameters
    ----------
    plane : str
    n_on, n_off : int
        Windows to raise / clear a fractional-line alarm (oil whirl: raised at once, cleared after n_off).
    every : int
        The fractional lines are judged on every this many windows (oil whirl on each).
    whirl_windows : int
        Windows a whirl candidate must persist in.
    whirl_order_tol : float
        Largest spread of its order over them.
    """

    conditions = ("subharmonic", "oil_whirl")

    def __init__(self, plane: str, *, n_on: int, n_off: int, whirl_windows: int, whirl_order_tol: float,
                 every: int = 1) -> None:
        self.whirl = WhirlTracker(whirl_windows, whirl_order_tol)
        self.every = max(1, int(every))
        self._windows = 0
        self.latches = {"subharmonic": Latch("subharmonic", plane, n_on, n_off),
                        "oil_whirl": Latch("oil_whirl", plane, 1, n_off)}
        self.values: dict[str, dict[str, float]] = {c: {} for c in self.conditions}

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        if not revolution.new_window:
            return []
        w, t0, rev = revolution.window, revolution.t_open_s, revolution.revolution
        whirl_order = self.whirl.update(w.whirl)
        out: list[Event] = []
        self._windows += 1
        if (self._windows - 1) % self.every == 0:  # the first window, then every `every`-th
            top = w.fractional[0] if w.fractional else None
            out += latch_events(self.latches["subharmonic"].update(
                top is not None, top is None, t0, rev, order=None if top is None else top.line.order,
                value=None if top is None else top.line.amplitude,
                detail="" if top is None else f"{top.fraction}X line, {top.line.direction}"))
            self.values["subharmonic"] = ({} if top is None else
                                          {"order": top.line.order, "amplitude_m": top.line.amplitude})
        out += latch_events(self.latches["oil_whirl"].update(
            whirl_order is not None, whirl_order is None, t0, rev, order=whirl_order,
            value=None if w.whirl is None else w.whirl.amplitude, detail="forward line at constant order"))
        self.values["oil_whirl"] = {} if whirl_order is None else {"order": whirl_order}
        return out

    def reset(self) -> None:
        """The windows restart with the plane's run of good revolutions, and so does their count."""
        self._windows = 0

    def active(self, condition: str) -> bool:
        return self.latches[condition].active
