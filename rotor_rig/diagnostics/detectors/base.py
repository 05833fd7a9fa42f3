"""What a detector sees of one revolution of a plane, and the interface every detector has.

The monitor (`rotor_rig.diagnostics.monitor`) slices the revolutions, fits them and handles the sensor
faults; for each good revolution of each X/Y plane it hands a `PlaneRevolution` to that plane's detectors
(`subharmonic`, `rub`, `levels`, `resonance`, `chaos`), in that order; then, when every plane was analysed,
one `MachineRevolution` of them all to the machine detectors (`unbalance`, `preload`, `crack`). A detector
keeps its own alarm latches and history, and returns the events its conditions raised or cleared on that
revolution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..events import Event
from ..machine import MachineRevolution
from ..order_tracking import RevolutionFit
from ..window import SpectrumWindow

__all__ = ["Detector", "MachineDetector", "PlaneRevolution", "latch_events"]


@dataclass(frozen=True)
class PlaneRevolution:
    """One analysed revolution of one X/Y plane.

    Attributes
    ----------
    plane : str
        The plane's name (``"disk2"``).
    revolution : int
        Index of the revolution (0 opens at the first keyphasor pulse seen).
    t_open_s : float
        The keyphasor instant that opens it (s): the time its events are dated at.
    speed_rpm : float
        60 / (its duration).
    fit : RevolutionFit
        Synchronous fit of the plane's two probes: row 0 the X probe, row 1 the Y probe (m).
    max_radius : float
        Largest orbit radius from the casing-fixed origin of the probes (m).
    orbit_extent : float
        Twice the largest radius about the centerline (m).
    shape_ratio : float
        Largest radius about the centerline / semi-major axis of the 1X ellipse (1 when there is no 1X).
    section_point : numpy.ndarray
        Shape (2,): the shaft position (x, y) at the opening keyphasor instant (m), a Poincaré section point.
    good_revolutions : int
        Consecutive revolutions of this plane analysed so far, this one included.
    window : SpectrumWindow or None
        The plane's latest spectrum window; None until there has been one.
    new_window : bool
        Whether ``window`` was taken on this revolution.
    """

    plane: str
    revolution: int
    t_open_s: float
    speed_rpm: float
    fit: RevolutionFit
    max_radius: float
    orbit_extent: float
    shape_ratio: float
    section_point: np.ndarray
    good_revolutions: int
    window: SpectrumWindow | None
    new_window: bool


class Detector(Protocol):
    """The interface of a detector of one plane.

    Attributes
    ----------
    conditions : tuple of str
        The conditions it reports (`rotor_rig.diagnostics.events.CONDITIONS`).
    values : dict
        Per condition, its latest figures (the ``values`` of `Monitor.status`).
    """

    conditions: tuple[str, ...]
    values: dict[str, dict[str, float]]

    def update(self, revolution: PlaneRevolution) -> list[Event]:
        """Analyse one revolution; return the events raised (``clear_s`` None) or cleared on it."""
        ...

    def reset(self) -> None:
        """The plane's run of good revolutions broke (a sensor fault): forget what needs continuity."""
        ...

    def active(self, condition: str) -> bool:
        """Whether ``condition`` is raised now."""
        ...


def latch_events(pair: tuple[Event | None, Event | None]) -> list[Event]:
    """The events of a `Latch.update` result: the one raised, the one cleared, or none."""
    raised, cleared = pair
    return [raised] if raised is not None else [cleared] if cleared is not None else []


class MachineDetector(Protocol):
    """The interface of a detector of the whole machine: it sees every plane of a revolution at once
    (`rotor_rig.diagnostics.machine.MachineRevolution`).

    Attributes
    ----------
    conditions : tuple of str
    values : dict
        Per condition, its latest figures.
    """

    conditions: tuple[str, ...]
    values: dict[str, dict[str, float]]

    def update(self, revolution: MachineRevolution) -> list[Event]:
        """Analyse one revolution of every plane; return the events raised or cleared on it."""
        ...

    def reset(self) -> None:
        """The run of revolutions with every plane analysed broke: forget what needs continuity."""
        ...

    def rebaseline(self) -> None:
        """Another machine condition changed the machine's state: take the reference again."""
        ...

    def active(self, condition: str) -> bool:
        ...
