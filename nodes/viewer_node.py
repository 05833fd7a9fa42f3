"""ViewerNode (``rig_viewer``): the running rig streamed live to Rerun through `rotor_rig.view.RigViewLogger`.

It subscribes to /rig/probes, /rig/keyphasor, /rig/speed, /rig/stats and /rig/diagnostics/events and hands
each message, as a library object (`nodes.convert`), to the logger (`rotor_rig.view.feed.feed`), the same one
``rotor-rig view`` converts a bag with.
The logger sends columns every second of data; a steady-clock timer flushes them every ``flush_period_s``
of wall time too, so a paused rig still shows its last data. Where the stream goes (at least one):

- ``rrd``: a file path (``rr.save``);
- ``connect``: the gRPC URL of a running viewer (``rr.connect_grpc``, e.g. ``rerun+http://127.0.0.1:9876/proxy``);
- ``serve_web``: start Rerun's web viewer on 127.0.0.1 (``web_port``, ``grpc_port``; 0 picks free ones) and
  stream to it; the node logs the URL to open.

``config_file`` / ``overrides`` give the clearance circles (bearing clearance, rub gap); ``use_sim_time``
is on, as on every rig node but the simulator.
"""

from __future__ import annotations

import sys

import rerun as rr
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from nodes import convert, topics
from nodes.spin import run_node
from rotor_rig.config import load_config
from rotor_rig.probes import default_probes
from rotor_rig.recording import EventMessage, SpeedReading
from rotor_rig.view import RigViewLogger, ViewSettings, make_blueprint
from rotor_rig.view.feed import feed
from rotor_rig.view.web import free_port, grpc_url, start_web_viewer, stop, view_url

SUBSCRIBER_DEPTH = 1000

FED_TOPICS = (topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.STATS, topics.EVENTS)
# Each fed topic's message as the library object the logger takes (`rotor_rig.view.feed.feed`).
_TO_LIBRARY = {
    topics.PROBES.name: convert.probe_block_from_msg,
    topics.KEYPHASOR.name: convert.keyphasor_from_msg,
    topics.SPEED.name: lambda msg: SpeedReading(convert.stamp_s(msg.header.stamp), float(msg.speed_rpm)),
    topics.STATS.name: convert.sim_stats_from_msg,
    topics.EVENTS.name: lambda msg: EventMessage(convert.condition_event_from_msg(msg), bool(msg.active)),
}


def _planes(names) -> list[str]:
    return [n[:-2] for n in names if n.endswith("_x") and f"{n[:-2]}_y" in names]


class ViewerNode(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("rig_viewer",
                         parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        rrd = self.declare_parameter("rrd", "").value
        connect = self.declare_parameter("connect", "").value
        serve = bool(self.declare_parameter("serve_web", False).value)
        web_port = int(self.declare_parameter("web_port", 0).value)
        grpc_port = int(self.declare_parameter("grpc_port", 0).value)
        flush_s = float(self.declare_parameter("flush_period_s", 0.5).value)
        config_file = self.declare_parameter("config_file", "").value
        overrides = self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY).value or []
        if not (rrd or connect or serve):
            raise ValueError("set one of the parameters rrd (a file), connect (a gRPC URL) or serve_web "
                             "(true)")
        if not flush_s > 0:
            raise ValueError(f"flush_period_s {flush_s}: a period > 0 s")
        cfg = load_config(config_file or None, list(overrides))
        names = [p.name for p in default_probes(cfg)]
        self.planes = _planes(names)
        blueprint = make_blueprint(self.planes)
        self.rec = rr.RecordingStream("rotor_rig", recording_id=f"rotor_rig_live_{self.get_name()}")
        self.server = None
        sinks = []
        if serve:
            web_port, grpc_port = web_port or free_port(), grpc_port or free_port()
            self.server = start_web_viewer(web_port, grpc_port)
            connect = connect or grpc_url(grpc_port)
            self.get_logger().info(f"Rerun web viewer: {view_url(web_port, grpc_port)}")
        if rrd:
            sinks.append(rr.FileSink(rrd))
        if connect:
            sinks.append(rr.GrpcSink(connect))
        self.rec.set_sinks(*sinks, default_blueprint=blueprint)
        self.logger = RigViewLogger(self.rec, cfg, ViewSettings.from_config(cfg))
        self.n = 0
        for t in FED_TOPICS:
            qos = QoSProfile(depth=max(t.qos.depth, SUBSCRIBER_DEPTH), durability=t.qos.durability)
            self.create_subscription(t.msgtype, t.name, self._handler(t.name, _TO_LIBRARY[t.name]), qos)
        self.create_timer(flush_s, self._flush, clock=Clock(clock_type=ClockType.STEADY_TIME))
        where = ", ".join(x for x in (rrd and f"file {rrd}", connect and f"viewer {connect}") if x)
        self.get_logger().info(f"streaming {', '.join(t.name for t in FED_TOPICS)} to Rerun: {where}")

    def _handler(self, topic: str, to_library):
        def on_msg(msg) -> None:
            feed(self.logger, topic, to_library(msg))
            self.n += 1
            if topic == topics.PROBES.name and self.logger.layout is not None and self.planes is not None:
                planes = [p.name for p in self.logger.layout.planes]
                if planes != self.planes:  # other probes than the default set: a blueprint for them
                    self.rec.send_blueprint(make_blueprint(planes), make_active=True)
                self.planes = None
        return on_msg

    def _flush(self) -> None:
        self.logger.flush(cascades=False)

    def close(self) -> None:
        self.logger.flush()
        self.rec.flush()
        self.rec.disconnect()
        if self.server is not None:
            stop(self.server)
        self.get_logger().info(f"streamed {self.n} messages, {self.logger.n_revolutions} revolutions")


def main(args: list[str] | None = None) -> int:
    return run_node(ViewerNode, "rig_viewer", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
