"""The running rig against the topic contract of msgs_schema/README.md, parsed from its tables.

The graph shows each endpoint's type, node and the QoS policies that DDS discovery carries (reliability,
durability); history depth is not announced in discovery, so it is checked against `nodes.topics`, the table
the nodes are built from.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402

from nodes import topics  # noqa: E402
from tests.nodes._graph import REPO, spin_until, start, stop  # noqa: E402

CONTRACT = REPO / "msgs_schema" / "README.md"
RIG_NODES = ("rig_simulator", "rig_speed_command", "rig_recorder", "rig_diagnostics")
ROS_INTERNAL = {"/rosout", "/parameter_events"}


@dataclass(frozen=True)
class Row:
    topic: str
    type_name: str
    reliability: str
    depth: int
    durability: str
    publisher: str | None  # the node named in `...` before the arrow, None for "operator, scripts"
    subscriber: str | None  # a node named in `...` after the arrow


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def contract_rows() -> list[Row]:
    rows = []
    for line in CONTRACT.read_text().splitlines():
        if not line.startswith("| `/"):
            continue
        cells = _cells(line)
        if len(cells) != 7:
            continue  # the services table
        topic, type_name, _units, _rate, qos, _frame, flow = cells
        m = re.fullmatch(r"(reliable|best effort), keep last (\d+)[^,]*, (volatile|transient local)", qos)
        assert m, f"unparsed QoS {qos!r} of {topic}"
        pub, _, sub = flow.partition("→")
        pub_node = re.search(r"`(\w+)`", pub)
        sub_node = re.search(r"`(\w+)`", sub)
        rows.append(Row(topic.strip("`"), type_name.strip("`"), m[1], int(m[2]), m[3],
                        pub_node[1] if pub_node else None, sub_node[1] if sub_node else None))
    return rows


def contract_services() -> dict[str, str]:
    out = {}
    for line in CONTRACT.read_text().splitlines():
        cells = _cells(line) if line.startswith("| `/") else []
        if len(cells) == 3:
            out[cells[0].strip("`")] = cells[1].strip("`")
    return out


def test_the_contract_table_parses_and_agrees_with_the_nodes_topic_table() -> None:
    rows = {r.topic: r for r in contract_rows()}
    assert len(rows) >= 10
    ours = {t.name: t for t in topics.RECORDED}
    assert {t.name for t in (topics.DIAGNOSTICS, topics.FEATURES, topics.EVENTS)} <= set(ours)
    assert set(rows) == set(ours)
    for name, t in ours.items():
        r = rows[name]
        assert (r.type_name, r.depth) == (t.type_name, t.qos.depth), name
        assert r.reliability == "reliable" and t.qos.reliability == ReliabilityPolicy.RELIABLE, name
        transient = t.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert r.durability == ("transient local" if transient else "volatile"), name
    assert set(contract_services()) == {"/rig/pause", "/rig/resume", "/rig/step_chunks", "/rig/reset"}


def _reliability(p) -> str:
    names = {ReliabilityPolicy.RELIABLE: "reliable", ReliabilityPolicy.BEST_EFFORT: "best effort"}
    return names[p.reliability]


def _durability(p) -> str:
    return {DurabilityPolicy.VOLATILE: "volatile", DurabilityPolicy.TRANSIENT_LOCAL: "transient local"}[
        p.durability]


def test_running_graph_matches_the_contract(ros_env, tmp_path) -> None:
    procs = [
        start("nodes.simulator_node", ros_env, "real_time_factor:=1.0", log=tmp_path / "simulator.log"),
        start("nodes.speed_command_node", ros_env, log=tmp_path / "speed.log"),
        start("nodes.recorder_node", ros_env, f"bag_dir:={tmp_path / 'bag'}", log=tmp_path / "recorder.log"),
        start("nodes.diagnostics_node", ros_env, log=tmp_path / "diagnostics.log"),
    ]
    rows = contract_rows()
    running = [r for r in rows if r.publisher in RIG_NODES or r.subscriber in RIG_NODES]
    rclpy.init()
    node = rclpy.create_node("contract_test")
    try:
        def graph_complete() -> bool:
            names = set(node.get_node_names())
            if not set(RIG_NODES) <= names:
                return False
            for r in running:
                infos = node.get_publishers_info_by_topic(r.topic) if r.publisher in RIG_NODES \
                    else node.get_subscriptions_info_by_topic(r.topic)
                if not any(i.node_name in (r.publisher, r.subscriber) for i in infos):
                    return False
            services = dict(node.get_service_names_and_types_by_node("rig_simulator", "/"))
            return set(contract_services()) <= set(services)

        spin_until(node, graph_complete, 120.0, "every contract topic and service in the graph", procs)

        for r in running:
            if r.publisher in RIG_NODES:
                infos = [i for i in node.get_publishers_info_by_topic(r.topic) if i.node_name == r.publisher]
                assert len(infos) == 1, (r.topic, infos)
                info = infos[0]
                assert (_reliability(info.qos_profile), _durability(info.qos_profile)) == \
                    (r.reliability, r.durability), r.topic
            else:
                infos = [i for i in node.get_subscriptions_info_by_topic(r.topic)
                         if i.node_name == r.subscriber]
                assert infos, r.topic
                info = infos[0]
            assert info.topic_type == r.type_name, (r.topic, info.topic_type)

        # Nothing published by the rig's nodes outside the contract.
        documented = {r.topic for r in rows} | ROS_INTERNAL
        for rig_node in RIG_NODES:
            published = {name for name, _ in node.get_publisher_names_and_types_by_node(rig_node, "/")}
            assert published <= documented, (rig_node, sorted(published - documented))

        services = dict(node.get_service_names_and_types_by_node("rig_simulator", "/"))
        for name, type_name in contract_services().items():
            assert services[name] == [type_name], (name, services[name])
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [stop(p) for p in procs]
    assert codes == [0, 0, 0, 0], [(tmp_path / f).read_text()[-1500:]
                                   for f in ("simulator.log", "speed.log", "diagnostics.log")]
