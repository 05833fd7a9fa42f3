"""What ``rotor-rig run`` reports about the bag it recorded (`run_summary`), from the `RigRecording` it
also diagnoses, so the bag is read once."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from . import topics
from .reader import RigRecording

__all__ = ["run_summary"]

# Published once per chunk, like the probe blocks: fewer means a keep-last writer overwrote what the recorder
# had not yet taken (a loaded host).
_PER_CHUNK = ("/clock", topics.SPEED, topics.GROUND_TRUTH)


def run_summary(rec: RigRecording, recorded_topics: Sequence[str]) -> dict[str, Any]:
    """The bag's part of ``summary.json``: messages per topic (``recorded_topics`` first, 0 where none came,
    then any other topic the bag holds), the probe blocks' contiguity, first sample index and span, the speed
    range, the rub-contact fraction of the chunks, the last SimStats' late counters and the events the live
    diagnostics node published, each in its last state."""
    counts: dict[str, int] = {name: 0 for name in recorded_topics}
    counts.update(rec.topic_counts)
    idx = [b.first_sample_index for b in rec.blocks]  # in first_sample_index order
    n = [b.n_samples for b in rec.blocks]
    fs = rec.blocks[-1].fs_hz if rec.blocks else 0.0
    gaps = sum(1 for i in range(len(idx) - 1) if idx[i] + n[i] != idx[i + 1])
    span = (idx[-1] + n[-1] - idx[0]) / fs if idx and fs > 0 else 0.0
    speeds = [float(v) for v in rec.speed_rpm]
    n_truth = len(rec.truth_in_contact)
    contact = int(rec.truth_in_contact.sum())
    events: dict[tuple[str, str, float], dict[str, Any]] = {}
    for e, _active in rec.event_messages:
        events[(e.condition, e.probe, e.onset_s)] = {"condition": e.condition, "probe": e.probe,
                                                     "onset_s": e.onset_s, "clear_s": e.clear_s,
                                                     "order": e.order}
    stats = rec.last_stats
    return {
        "messages": counts,
        "messages_missing": {t: max(0, len(idx) - counts.get(t, 0)) for t in _PER_CHUNK},
        "probe_blocks": len(idx),
        "probes_contiguous": bool(idx) and gaps == 0,
        "probe_gaps": gaps,
        "probe_first_sample_index": idx[0] if idx else None,
        "sim_duration_s": span,
        "speed_min_rpm": min(speeds) if speeds else None,
        "speed_max_rpm": max(speeds) if speeds else None,
        "rub_contact_fraction": contact / n_truth if n_truth else None,
        "late_chunks": stats.late_chunks if stats is not None else None,
        "late_trajectories": stats.late_trajectories if stats is not None else None,
        "events": sorted(events.values(), key=lambda e: (e["onset_s"], e["condition"], e["probe"])),
    }
