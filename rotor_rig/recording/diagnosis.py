"""A recording diagnosed offline as the live diagnostics node diagnoses it: `diagnose_recording` feeds a
`rotor_rig.diagnostics.Monitor` the probe blocks, keyphasor instants and speed readings in the order the
simulator published them (`feed_order`: by time, a chunk's block at its first sample, then its keyphasor
pulses, then its speed at its last sample), so offline and live give the same events."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rotor_rig.diagnostics import Features, Monitor, MonitorConfig

from .reader import RigRecording

__all__ = ["LIVE_KEYPHASOR_LATENCY_S", "diagnose_recording", "feed_order", "monitor_config"]

#: How late (s of data) a keyphasor pulse may come after the samples before the monitor declares it lost.
#: The live node's executor takes one message per subscription in turn, so when it falls behind at a speed
#: where pulses outnumber blocks (above 6000 rpm at 10-ms blocks), the pulses lag the blocks by a growing
#: amount; the library's 0.1 s would then raise lost-keyphasor faults that the data do not have. The onset
#: of a real loss does not depend on this (it is 1.5 expected revolutions after the last pulse), only when
#: it is declared. Live and offline use the same value, so they agree.
LIVE_KEYPHASOR_LATENCY_S = 1.0


def monitor_config(cfg: Any = None) -> MonitorConfig:
    """The monitor's settings of the live node and of `diagnose_recording`: ``MonitorConfig.from_rig(cfg)``
    with `LIVE_KEYPHASOR_LATENCY_S`."""
    return MonitorConfig.from_rig(cfg, keyphasor_latency_s=LIVE_KEYPHASOR_LATENCY_S)


def _ns(t_s: float) -> int:
    """Seconds to the nearest integer nanosecond, as the rig stamps its messages."""
    return int(round(t_s * 1e9))


def feed_order(rec: RigRecording) -> list[tuple[str, Any]]:
    """The monitor's inputs in publication order: ("block", ProbeBlock), ("keyphasor", t_s) and
    ("speed", (t_s, rpm)), sorted by time in integer ns (a block at its first sample), ties in that order."""
    items: list[tuple[int, int, int, str, Any]] = []
    for i, b in enumerate(rec.blocks):
        items.append((b.t0_ns, 0, i, "block", b))
    for i, t in enumerate(rec.keyphasor_s):
        items.append((_ns(float(t)), 1, i, "keyphasor", float(t)))
    for i, (t, v) in enumerate(zip(rec.speed_t_s, rec.speed_rpm, strict=True)):
        items.append((_ns(float(t)), 2, i, "speed", (float(t), float(v))))
    items.sort(key=lambda x: x[:3])
    return [(kind, payload) for *_, kind, payload in items]


def diagnose_recording(rec: RigRecording, cfg: Any = None,
                       on_features: Callable[[list[Features]], None] | None = None) -> Monitor:
    """Run a `Monitor` (`monitor_config` of ``cfg``; default: the shipped preset) over a recording, in the
    live node's order (`feed_order`); ``on_features`` gets each batch of features as produced."""
    m = Monitor(monitor_config(cfg))
    for kind, payload in feed_order(rec):
        if kind == "block":
            out = m.feed_block(payload)
        elif kind == "keyphasor":
            out = m.feed_keyphasor(payload)
        else:
            out = m.feed_speed(*payload)
        if on_features is not None and out:
            on_features(out)
    return m
