"""The diagnostics node's monitor keeps bounded state over a long feed (issue 10, item 4).

The node grew ~110 MiB in its first minutes: `Monitor.features` kept up to 100 000 revolutions' features
(~4 kB each with the rig's 8 channels) that the node publishes and never reads back. The node now keeps
`LIVE_HISTORY`; here the node's own monitor settings are fed a steady synthetic run in process (no ROS
graph) and the memory Python holds is measured with tracemalloc after the detectors' windows have filled."""

from __future__ import annotations

import dataclasses
import tracemalloc

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rotor_rig_msgs")

from nodes.diagnostics_node import LIVE_HISTORY  # noqa: E402
from rotor_rig.arrays import readonly  # noqa: E402
from rotor_rig.config import load_config  # noqa: E402
from rotor_rig.diagnostics import Monitor  # noqa: E402
from rotor_rig.probes import ProbeBlock  # noqa: E402
from rotor_rig.recording import monitor_config  # noqa: E402

FS, N = 25_600.0, 256  # the rig's rate and block
RPM = 6000.0
NAMES = ("disk1_x", "disk1_y", "disk2_x", "disk2_y")
ANGLES = (135.0, 45.0, 135.0, 45.0)


def _feed(m: Monitor, revs: int, state: dict) -> None:
    """Feed blocks, keyphasor pulses and speeds of a steady 6000-rpm run until ``revs`` revolutions."""
    f = RPM / 60.0
    while state.setdefault("done", 0) < revs:  # a count: holding the features would be the leak measured
        k0 = state.get("k", 0)
        t = (k0 + np.arange(N)) / FS
        rows = [1e-4 * np.cos(2 * np.pi * f * t - np.radians(a))
                for a in ANGLES]
        block = ProbeBlock(t0_ns=round(k0 / FS * 1e9), fs_hz=FS, names=NAMES, angles_deg=ANGLES,
                           nodes=(5, 5, 9, 9), units="m", data=readonly(np.array(rows)),
                           first_sample_index=k0)
        state["done"] += len(m.feed_block(block))
        t_end = (k0 + N) / FS
        while state.get("kp", 0.0) < t_end:
            state["done"] += len(m.feed_keyphasor(state.get("kp", 0.0)))
            state["kp"] = state.get("kp", 0.0) + 1.0 / f
        state["done"] += len(m.feed_speed(t_end, RPM))
        state["k"] = k0 + N


def test_the_live_monitor_keeps_bounded_state() -> None:
    cfg = monitor_config(load_config())
    m = Monitor(dataclasses.replace(cfg, history=LIVE_HISTORY))
    state: dict = {}
    warm = max(cfg.chaos_revs, cfg.spectrum_revs, LIVE_HISTORY) + 50  # every window and the history full
    tracemalloc.start()
    try:
        _feed(m, warm, state)
        before, _ = tracemalloc.get_traced_memory()
        _feed(m, warm + 300, state)
        after, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert state["done"] >= warm + 300
    per_rev = (after - before) / 300
    # Unbounded retention costs ~2 500 B a revolution here (4 channels; the features alone); allow noise.
    assert per_rev < 500, f"{per_rev:.0f} B retained per revolution"
    assert len(m.features) == LIVE_HISTORY
    assert not m.events  # a clean steady run: the feed itself is sound
