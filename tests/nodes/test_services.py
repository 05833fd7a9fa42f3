"""The simulator's services and parameters, on a running rig (simulator + speed-command node)."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip("rclpy")
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from rotor_rig_msgs.msg import ProbeBlock, SimStats  # noqa: E402
from rotor_rig_msgs.srv import Reset, StepChunks  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from nodes import topics  # noqa: E402
from tests.nodes._graph import N_SAMPLES, REPO, call, contiguous, spin_until, start, stop  # noqa: E402


def _set(node, client, name: str, value: ParameterValue):
    req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])
    return call(node, client, req, 10.0, f"set {name}").results[0]


def test_pause_step_resume_reset_and_parameters(ros_env, tmp_path) -> None:
    procs = [
        start("nodes.simulator_node", ros_env, "start_paused:=true", "stats_period_s:=0.2",
              "probes:=['near:8:90.0', 'far:8:0.0']", "gap_voltage:=true", log=tmp_path / "simulator.log"),
        start("nodes.speed_command_node", ros_env, "start_rpm:=2000.0", log=tmp_path / "speed.log"),
    ]
    rclpy.init()
    node = rclpy.create_node("services_test")
    try:
        blocks: list[ProbeBlock] = []
        stats: list[SimStats] = []
        clocks: list[float] = []
        deep = rclpy.qos.QoSProfile(depth=2000)
        node.create_subscription(ProbeBlock, topics.PROBES.name, blocks.append, deep)
        node.create_subscription(SimStats, topics.STATS.name, stats.append, deep)
        node.create_subscription(Clock, topics.CLOCK.name,
                                 lambda m: clocks.append(m.clock.sec + 1e-9 * m.clock.nanosec), deep)
        clients = {name: node.create_client(t, f"/rig/{name}") for name, t in
                   (("pause", Trigger), ("resume", Trigger), ("step_chunks", StepChunks), ("reset", Reset))}
        params = node.create_client(SetParameters, "/rig_simulator/set_parameters")

        # Paused from the start: stats say so and no block comes.
        spin_until(node, lambda: stats and stats[-1].paused, 120.0, "a paused SimStats", procs)
        spin_until(node, lambda: node.count_publishers(topics.SPEED_TRAJECTORY.name) > 0, 10.0,
                   "the speed node", procs)
        # Stepping needs the initial trajectory, which the simulator has once the speed node is up.
        def stepped(n: int) -> bool:
            r = call(node, clients["step_chunks"], StepChunks.Request(count=n), 30.0, "/rig/step_chunks")
            return r.success

        spin_until(node, lambda: stepped(3), 20.0, "a first successful step", procs)
        spin_until(node, lambda: len(blocks) >= 3, 10.0, "the three stepped blocks", procs)
        assert [b.first_sample_index for b in blocks] == [0, N_SAMPLES, 2 * N_SAMPLES]
        b = blocks[0]
        assert list(b.channel_names) == ["near", "far"] and list(b.nodes) == [8, 8]
        assert list(b.mounting_angles_deg) == [90.0, 0.0] and b.units == "V"
        assert all(-17.87 < v < -2.13 for v in b.data)  # -10 V gap, 7.87 V/mm: within 1 mm of the centre

        bad = call(node, clients["step_chunks"], StepChunks.Request(count=0), what="step 0")
        assert not bad.success and "count" in bad.message

        # Resume: blocks stream and stay contiguous; stepping is refused while running.
        assert call(node, clients["resume"], Trigger.Request(), what="/rig/resume").success
        spin_until(node, lambda: len(blocks) >= 30, 20.0, "30 blocks after resume", procs)
        refused = call(node, clients["step_chunks"], StepChunks.Request(count=1), what="step while running")
        assert not refused.success and "pause" in refused.message
        assert call(node, clients["pause"], Trigger.Request(), what="/rig/pause").success
        assert contiguous([m.first_sample_index for m in blocks])

        # Parameters: the pace can change live; model parameters cannot, and say how to change them.
        r = _set(node, params, "real_time_factor", ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                                    double_value=2.0))
        assert r.successful, r.reason
        r = _set(node, params, "real_time_factor", ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                                    double_value=-1.0))
        assert not r.successful and "real_time_factor" in r.reason and "[0, 1000]" in r.reason
        r = _set(node, params, "rub.clearance", ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                                 double_value=3e-4))
        assert not r.successful and "/rig/reset" in r.reason

        # Reset: a bad override is refused with its key and range, the run untouched.
        r = call(node, clients["reset"], Reset.Request(overrides=["rub.clearance=-1"]), 30.0, "bad reset")
        assert not r.success and "rub.clearance" in r.message
        # A good one rebuilds and restarts at t = 0 (clock 0), on a new initial trajectory.
        n_before = len(blocks)
        r = call(node, clients["reset"], Reset.Request(overrides=["rub.clearance=3e-4"]), 30.0, "reset")
        assert r.success, r.message
        spin_until(node, lambda: 0.0 in clocks, 10.0, "/clock 0 after the reset", procs)
        spin_until(node, lambda: stepped(2), 20.0, "a step after the reset", procs)
        spin_until(node, lambda: len(blocks) >= n_before + 2, 10.0, "the blocks after the reset", procs)
        assert [m.first_sample_index for m in blocks[n_before:]] == [0, N_SAMPLES]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [stop(p) for p in procs]
    assert codes == [0, 0], [(tmp_path / f).read_text()[-1500:] for f in ("simulator.log", "speed.log")]


@pytest.mark.parametrize("param, named", [
    ("rub.clearance:=-1.0", "rub.clearance"),
    ("real_time_factor:=-2.0", "real_time_factor"),
    ("chunk_s:=fast", "chunk_s"),
    ("probes:=['x:99:0.0']", "probes"),
    ("probe_noise_m:=-1.0", "probe_noise_m"),
])
def test_bad_start_parameter_exits_2_with_one_line(ros_env, param: str, named: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "nodes.simulator_node", "--ros-args", "-p", param], cwd=REPO,
                          env=ros_env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 2, proc.stderr[-2000:]
    last = proc.stderr.strip().splitlines()[-1]
    assert named in last and "Traceback" not in proc.stderr, proc.stderr[-2000:]


def test_bad_profile_of_the_speed_node_exits_2(ros_env) -> None:
    proc = subprocess.run([sys.executable, "-m", "nodes.speed_command_node", "--ros-args", "-p",
                           "profile:=hold:1000:1,ramp:50000:100"], cwd=REPO, env=ros_env,
                          capture_output=True, text=True, timeout=180)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "profile" in proc.stderr and "12000" in proc.stderr and "Traceback" not in proc.stderr
