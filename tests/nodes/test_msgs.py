"""rotor_rig_msgs as built by msgs_schema/build.sh into this venv.

Every message and service round-trips through CDR; the installed .msg/.srv texts (which a recorder writes
into MCAP schemas) match msgs_schema/ and come with their type hashes; the package loads in a plain child
python; and a ProbeBlock crosses from one process to another over Fast DDS on a domain of its own.
"""

from __future__ import annotations

import array
import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import rotor_rig_msgs.msg as rig_msg
import rotor_rig_msgs.srv as rig_srv
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message, serialize_message
from rotor_rig_msgs.msg import (
    BearingState,
    ConditionEvent,
    FaultCommand,
    FaultEntry,
    FaultSchedule,
    FaultStatus,
    GroundTruth,
    ProbeBlock,
    RevolutionFeatures,
    RubContact,
    SimStats,
    SpeedCommand,
    SpeedState,
    SpeedStatus,
    SpeedTrajectory,
)
from rotor_rig_msgs.srv import Reset, StepChunks
from std_msgs.msg import Header

pytestmark = [
    pytest.mark.ros,
    # Loading a type support imports rosidl_generator_py, hence lark-parser 0.12, which imports sre_parse.
    pytest.mark.filterwarnings("ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning"),
]

SOURCE = Path(__file__).resolve().parents[2] / "msgs_schema" / "rotor_rig_msgs"
SHARE = Path(sys.prefix) / "share" / "rotor_rig_msgs"
CHILD = Path(__file__).with_name("_probe_publisher.py")
MATCH_TIMEOUT_S = 30.0


def _load_child_module():
    spec = importlib.util.spec_from_file_location("_probe_publisher", CHILD)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _header() -> Header:
    h = Header(frame_id="rig")
    h.stamp.sec, h.stamp.nanosec = 12, 345_000_000
    return h


def _probe_block() -> ProbeBlock:
    data = np.arange(2 * 256, dtype=np.float64) * 1e-6
    return ProbeBlock(
        header=_header(),
        sample_rate_hz=25_600.0,
        channel_names=["disk2_x", "disk2_y"],
        mounting_angles_deg=[45.0, 135.0],
        nodes=[9, 9],
        units="m",
        samples_per_channel=256,
        data=array.array("d", data.tobytes()),
        first_sample_index=2**40 + 7,
    )


SAMPLES = {
    "ProbeBlock": _probe_block,
    "SpeedState": lambda: SpeedState(header=_header(), speed_rpm=5200.0, setpoint_rpm=5300.0,
                                     acceleration_rpm_per_s=100.0, phase_rad=1.25, mode="ramp"),
    "SpeedCommand": lambda: SpeedCommand(command="profile", target_rpm=6000.0, from_rpm=1000.0, to_rpm=6000.0,
                                         rate_rpm_per_s=500.0, duration_s=2.5,
                                         profile="hold:2500:20,ramp:6000:1000", id=42),
    "SpeedStatus": lambda: SpeedStatus(header=_header(), command_id=43, active_id=41, active_command="goto",
                                       accepted=False,
                                       reason="target_rpm=-5: must be in [0, 12000]", setpoint_rpm=2500.0),
    "RubContact": lambda: RubContact(node=9, in_contact=True, normal_force_n=120.5, penetration_m=3e-6,
                                     friction_torque_nm=0.42),
    "BearingState": lambda: BearingState(node=1, eccentricity_ratio=0.93, x_m=1.5e-5, y_m=-4.2e-5),
    "GroundTruth": lambda: GroundTruth(
        header=_header(),
        rub=[RubContact(node=9, in_contact=True, normal_force_n=1.0, penetration_m=1e-7,
                        friction_torque_nm=0.1)],
        bearings=[BearingState(node=1, eccentricity_ratio=0.5, x_m=1e-6, y_m=2e-6),
                  BearingState(node=15, eccentricity_ratio=0.6, x_m=-1e-6, y_m=-2e-6)],
        stator_x_m=4e-4, stator_y_m=-1e-5, stator_offset_x_m=4e-4, stator_offset_y_m=0.0,
        rub_clearance_m=3e-4, rub_stiffness=2e9, rub_friction=0.1, unbalance_nodes=[5, 9],
        unbalance_moment_kg_m=[1e-4, 2e-4], unbalance_phase_rad=[0.0, 1.5], preload_x_n=[100.0, 0.0],
        preload_y_n=[0.0, -50.0], crack_element=5, crack_stiffness_loss=0.3,
    ),
    "FaultEntry": lambda: FaultEntry(t_s=6.0, key="disk2.eccentricity", value=1e-3, ramp_s=0.5),
    "FaultCommand": lambda: FaultCommand(key="rub.clearance", value=3e-4, ramp_s=5.0, at_s=10.0, id=7),
    "FaultStatus": lambda: FaultStatus(header=_header(), command_id=7, accepted=False,
                                       reason="crack.element = 3.0: not schedulable: a build-time key",
                                       entry=FaultEntry(t_s=10.25, key="crack.element", value=3.0),
                                       requested_s=10.0, late_s=0.25),
    "FaultSchedule": lambda: FaultSchedule(header=_header(), sequence=2, resets=1, entries=[
        FaultEntry(t_s=6.0, key="disk2.eccentricity", value=1e-3),
        FaultEntry(t_s=10.0, key="rub.clearance", value=3e-4, ramp_s=5.0)]),
    "SimStats": lambda: SimStats(header=_header(), real_time_factor=1.02, target_real_time_factor=1.0,
                                 chunks=2**33, late_chunks=3, sim_time_s=1234.5, solver_steps=2**45,
                                 late_trajectories=2, paused=True),
    "SpeedTrajectory": lambda: SpeedTrajectory(header=_header(), sequence=3, command_id=42, command="runup",
                                               mode="ramp", mode_end_s=12.5, start_s=2.0,
                                               t_s=[2.0, 5.0, 12.5], speed_rpm=[1000.0, 1000.0, 4750.0]),
    "RevolutionFeatures": lambda: RevolutionFeatures(
        header=_header(), revolution=2**33, t_start_s=1.25, t_end_s=1.2692, speed_rpm=3100.0,
        probe_names=["disk2_x", "disk2_y"], amp_1x_m=[4e-4, 3.9e-4], phase_1x_deg=[10.0, 100.0],
        amp_2x_m=[1e-6, 2e-6], phase_2x_deg=[0.5, 359.5], pp_m=[8.1e-4, 7.9e-4], dc_m=[-1e-5, 2e-5],
        plane_names=["disk2"], centerline_x_m=[1e-6], centerline_y_m=[-2.5e-5], max_radius_m=[4.6e-4],
        rub_score=[1.7], line_plane=["disk2", "disk2"], line_order=[0.47, 1.0],
        line_amplitude_m=[3e-6, 1e-6], line_direction=["forward", "reverse"]),
    "ConditionEvent": lambda: ConditionEvent(header=_header(), condition="rub", probe="disk2", onset_s=0.705,
                                             clear_s=float("inf"), order=0.5, revolution=35, value=1.4,
                                             detail="rub signatures: radius 1.20", active=True),
}

SERVICES = {
    "StepChunks": (lambda: StepChunks.Request(count=10),
                   lambda: StepChunks.Response(success=True, message="10 chunks, t = 0.1 s")),
    "Reset": (lambda: Reset.Request(overrides=["rub.clearance=0.3e-3", "bearing.model=linear"]),
              lambda: Reset.Response(success=False, message="rub.clearance=-1: must be > 0")),
}


def _interface_names(kind: str) -> set[str]:
    return {p.stem for p in (SOURCE / kind).glob(f"*.{kind}")}


def test_every_source_interface_is_built_and_sampled():
    """The built package holds exactly the .msg/.srv files of msgs_schema/ (a stale build would not)."""
    # Type names are CamelCase; a service also exports <Name>_Request, _Response and _Event.
    assert {name for name in dir(rig_msg) if "_" not in name} == _interface_names("msg"), (
        "the built rotor_rig_msgs differs from msgs_schema/: the build is stale (make install rebuilds it)")
    assert {name for name in dir(rig_srv) if "_" not in name} == _interface_names("srv")
    assert set(SAMPLES) == _interface_names("msg")
    assert set(SERVICES) == _interface_names("srv")


@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_message_round_trip(name):
    msg = SAMPLES[name]()
    assert msg != type(msg)(), "the sample should differ from the defaults"
    back = deserialize_message(serialize_message(msg), type(msg))
    assert back == msg


@pytest.mark.parametrize("name", sorted(SERVICES))
def test_service_round_trip(name):
    for make in SERVICES[name]:
        part = make()
        assert deserialize_message(serialize_message(part), type(part)) == part


def test_probe_block_data_is_channel_major_float64():
    msg = deserialize_message(serialize_message(_probe_block()), ProbeBlock)
    data = np.frombuffer(msg.data, dtype=np.float64).reshape(len(msg.channel_names), msg.samples_per_channel)
    np.testing.assert_array_equal(data[1, :3], np.array([256, 257, 258]) * 1e-6)
    assert msg.first_sample_index == 2**40 + 7


@pytest.mark.parametrize(("kind", "name"), sorted(("msg", n) for n in _interface_names("msg"))
                         + sorted(("srv", n) for n in _interface_names("srv")))
def test_installed_text_and_type_hash(kind, name):
    """<venv>/share/rotor_rig_msgs/{msg,srv}/ holds the source text and a type description with its hash."""
    installed = SHARE / kind / f"{name}.{kind}"
    assert installed.read_text() == (SOURCE / kind / f"{name}.{kind}").read_text(), (
        f"{installed} differs from msgs_schema/: the build is stale (make install rebuilds it)")
    description = json.loads((SHARE / kind / f"{name}.json").read_text())
    hashes = {h["type_name"]: h["hash_string"] for h in description["type_hashes"]}
    own = hashes[f"rotor_rig_msgs/{kind}/{name}"]
    assert own.startswith("RIHS01_") and len(own) == len("RIHS01_") + 64
    if name == "GroundTruth":
        assert {"rotor_rig_msgs/msg/RubContact", "rotor_rig_msgs/msg/BearingState",
                "std_msgs/msg/Header"} <= set(hashes)


def test_loads_in_a_plain_child_python():
    """A child `<venv>/bin/python` with none of the bootstrapper's variables finds the C type support."""
    bootstrap_vars = ("LD_LIBRARY_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE")
    env = {k: v for k, v in os.environ.items() if k not in bootstrap_vars}
    code = ("from rotor_rig_msgs.msg import ProbeBlock\n"
            "ProbeBlock.__class__.__import_type_support__()\n"
            "assert ProbeBlock.__class__._TYPE_SUPPORT is not None\n"
            "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


@pytest.fixture
def ros_domain(tmp_path, monkeypatch, ros_domain_id):
    """A ROS_DOMAIN_ID of its own (conftest), discovery on this host only, and logs in a temporary folder."""
    domain_id = ros_domain_id
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_LOG_DIR", str(tmp_path / "ros_logs"))
    return domain_id


def test_probe_blocks_cross_processes_over_fast_dds(ros_domain):
    child = _load_child_module()
    count = 5
    topic = "/test_msgs/probes"
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    proc = None
    try:
        node = rclpy.create_node("probe_subscriber_test", context=context)
        received: list[ProbeBlock] = []
        node.create_subscription(ProbeBlock, topic, received.append, child.QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        proc = subprocess.Popen([sys.executable, str(CHILD), topic, str(count)], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        while len(received) < count and time.monotonic() < deadline and proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        # The child keeps its publisher until its stdin closes: read the graph first.
        publishers = node.get_publishers_info_by_topic(topic)
        out, err = proc.communicate(timeout=MATCH_TIMEOUT_S)
        assert proc.returncode == 0, f"publisher exited {proc.returncode}: {err}"
        assert out.strip() == "acked"
        assert len(received) == count, f"received {len(received)} of {count} blocks in {MATCH_TIMEOUT_S} s"

        for i, msg in enumerate(received):
            expected = child.make_block(i)
            assert msg == expected
            assert len(msg.data) == len(msg.channel_names) * msg.samples_per_channel
        for a, b in zip(received, received[1:], strict=False):
            assert b.first_sample_index == a.first_sample_index + a.samples_per_channel

        # The type hash on the wire is the one in the installed type description (a recorder's
        # topic_type_hash).
        description = json.loads((SHARE / "msg" / "ProbeBlock.json").read_text())
        expected_hash = next(h["hash_string"] for h in description["type_hashes"]
                             if h["type_name"] == "rotor_rig_msgs/msg/ProbeBlock")
        assert [(p.topic_type, str(p.topic_type_hash)) for p in publishers] == [
            ("rotor_rig_msgs/msg/ProbeBlock", expected_hash)]
        executor.shutdown()
        node.destroy_node()
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        rclpy.try_shutdown(context=context)
