"""`EventTracker`: what of `Monitor.events` is new since the last look, as the diagnostics node publishes it
(an event at its onset, and again when it clears) and as ``rotor-rig view`` shows a recording diagnosed."""

from __future__ import annotations

from .events import Event

__all__ = ["EventTracker"]


def _key(e: Event) -> tuple:
    return (e.condition, e.probe, e.onset_s, e.revolution)


class EventTracker:
    """What of `Monitor.events` is new since the last look: events that opened, and events that closed.

    Returns (event, active) pairs in the monitor's event order; an event that opened and closed between two
    looks (an instantaneous sensor fault, say) comes twice, first as active.
    """

    def __init__(self) -> None:
        self._state: dict[tuple, bool] = {}  # key -> still active as last published

    def update(self, events: tuple[Event, ...]) -> list[tuple[Event, bool]]:
        """The (event, active) pairs to publish for the monitor's present ``events``."""
        out: list[tuple[Event, bool]] = []
        for e in events:
            k = _key(e)
            was = self._state.get(k)
            if was is None:
                out.append((e, True))
                if not e.active:
                    out.append((e, False))
            elif was and not e.active:
                out.append((e, False))
            self._state[k] = e.active
        return out
