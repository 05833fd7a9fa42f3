"""RecorderNode: stores the rig topics, as raw CDR, in a rosbag2 bag directory through `BagWriter`.

Log time: a message whose type opens with a stamp (``std_msgs/Header`` or ``Clock.clock``: every rig topic
but /rig/speed_command) is logged at that stamp, the simulation time it stands for, read from the first 12
bytes of the CDR (`rotor_rig.bag.rig.head_stamp_ns`); the others at their receive time on the sim clock.
So the bag does not depend on how far behind a loaded recorder runs.

The machine: the parameters ``config_file``, ``overrides`` (as the simulator's) and the probe setup
(``probes``, ``probe_noise_m``, ``probe_runout_m``, ``probe_runout_phase_deg``, ``gap_voltage``,
``noise_seed``, as the simulator's) are loaded and validated here and written into the bag
(`rotor_rig.bag.rig.machine_record`), so ``diagnose``, ``score`` and ``view`` know the rig it recorded; so is
the start fault schedule (``faults`` or ``faults_file``, as the simulator's, recorded as given).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from nodes import topics
from nodes.spin import run_node
from rotor_rig.bag import BagWriter, message_definition
from rotor_rig.bag.rig import CONFIG_RECORD, has_head_stamp, head_stamp_ns, machine_record
from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError

SUBSCRIBER_DEPTH = 1000
# MCAP chunk size (bytes, uncompressed): the MCAP libraries' default order (768 KiB). The open chunk and its
# compressed copy are the recorder's largest buffers; 4 MiB chunks swung its RSS by about 8 MiB a second.
CHUNK_SIZE = 1 << 20


class RecorderNode(Node):
    """Subscribes with ``raw=True`` to each topic of `topics.RECORDED` (or the ``topics`` parameter), and to
    ConditionEvents on each topic of ``event_topics`` (a detector node's own events)."""

    def __init__(self) -> None:
        super().__init__("rig_recorder")
        bag_dir = self.declare_parameter("bag_dir", "").value
        names = self.declare_parameter("topics", Parameter.Type.STRING_ARRAY).value
        if not bag_dir:
            raise ValueError("parameter bag_dir is required (a new or empty directory)")
        known = {t.name: t for t in topics.RECORDED}
        unknown = sorted(set(names or ()) - set(known))
        if unknown:
            raise ValueError(f"topics {unknown}: not rig topics; known are {sorted(known)}")
        selected = [known[n] for n in names] if names else list(topics.RECORDED)
        extra = list(self.declare_parameter("event_topics", Parameter.Type.STRING_ARRAY).value or [])
        for name in extra:
            if not name.startswith("/") or name in {t.name for t in selected}:
                raise ValueError(f"event_topics {name!r}: an absolute topic name not recorded already")
            selected.append(replace(topics.EVENTS, name=name))
        machine = self._machine()
        self.writer = BagWriter(bag_dir, chunk_size=CHUNK_SIZE, metadata={CONFIG_RECORD: machine},
                                custom_data={f"{CONFIG_RECORD}.{k}": v for k, v in machine.items()})
        self.count = 0
        for t in selected:
            channel = self.writer.add_topic(t.name, t.type_name, t.bag_qos())
            stamped = has_head_stamp(message_definition(t.type_name).text)
            # A deeper queue than offered (e.g. /clock keeps 1) so a busy recorder drops nothing.
            qos = QoSProfile(depth=max(t.qos.depth, SUBSCRIBER_DEPTH), durability=t.qos.durability)
            self.create_subscription(t.msgtype, t.name, self._writer_for(channel, stamped), qos, raw=True)
        self.get_logger().info(f"recording {len(selected)} topics into {bag_dir}")

    def _machine(self) -> dict[str, str]:
        """The effective configuration and probe setup, as the simulator builds them from the same
        parameters (a bad value stops the node with the parameter named)."""
        config_file = self.declare_parameter("config_file", "").value or None
        overrides = list(self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY).value or [])
        cfg = load_config(config_file, overrides)
        # The probe specs as given (the simulator checks them); empty: the configuration's default probes.
        # Not parsed here: rotor_rig.probes imports the solver (numba, scipy), a second of start-up and
        # 100 MB a recorder has no use for.
        specs = list(self.declare_parameter("probes", Parameter.Type.STRING_ARRAY).value or [])
        doubles = Parameter.Type.DOUBLE_ARRAY
        setup = {
            "probes": specs,
            "noise_m": float(self.declare_parameter("probe_noise_m", 0.0).value),
            "runout_m": list(self.declare_parameter("probe_runout_m", doubles).value or []),
            "runout_phase_deg": list(self.declare_parameter("probe_runout_phase_deg", doubles).value or []),
            "gap_voltage": bool(self.declare_parameter("gap_voltage", False).value),
            "seed": int(self.declare_parameter("noise_seed", 0).value),
        }
        return machine_record(cfg, config_file=config_file, overrides=overrides, probe_setup=setup,
                              faults=self._faults_text())

    def _faults_text(self) -> str:
        """The start fault schedule as the simulator is given it (text, or the content of its file). Not
        parsed here (that imports the force laws, numba and all): the simulator checks it."""
        text = str(self.declare_parameter("faults", "").value)
        file = str(self.declare_parameter("faults_file", "").value)
        if text and file:
            raise ConfigError("faults_file", file, "either faults or faults_file, not both")
        if not file:
            return text
        try:
            return Path(file).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise ConfigError("faults_file", file, f"a readable fault file ({e})") from None

    def _writer_for(self, channel: int, stamped: bool):
        def write(data: bytes) -> None:
            t_ns = head_stamp_ns(data) if stamped else None
            if t_ns is None:  # no stamp in the type (a command), or none valid: the receive time
                t_ns = self.get_clock().now().nanoseconds
            self.writer.write(channel, t_ns, data)
            self.count += 1
        return write

    def close(self) -> None:
        """Commit and close the bag (idempotent)."""
        if not self.writer.closed:
            self.writer.close()
            self.get_logger().info(f"bag closed after {self.count} messages")


M_MMAP_THRESHOLD = -3  # <malloc.h>
MMAP_THRESHOLD_BYTES = 128 * 1024


def return_large_buffers_at_once() -> None:
    """Have glibc map every buffer of 128 KiB or more on its own, so that freeing it returns it to the OS.

    A chunk closed or a commit builds several transient buffers of ~1 MiB (the chunk, its compressed copy,
    the pending records, the summary). glibc serves the first from mmap, then raises its mmap threshold to
    that size, so the later ones come from the heap, whose freed top is only trimmed now and then: the
    recorder's RSS then swung between 83 and 98 MiB over an hour (a 60-minute soak, 2026-12-17) with no
    leak behind it. A fixed threshold turns that off. Elsewhere than glibc nothing is done.
    """
    import ctypes

    try:
        ctypes.CDLL(None).mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
    except (OSError, AttributeError):
        pass


def main(args: list[str] | None = None) -> int:
    return_large_buffers_at_once()
    return run_node(RecorderNode, "rig_recorder", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
