"""The rig's processes: no node outlives its supervisor, an idle simulator does not spin, a simulation that
stops is reported, /rig/stats runs on simulation time (issue 10, items 1, 2, 3, 6).

Each test runs real node processes on its own ROS domain; waits are on conditions, with polling only.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

psutil = pytest.importorskip("psutil")
pytest.importorskip("rclpy")
pytest.importorskip("rotor_rig_msgs")

import rclpy  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from rotor_rig_msgs.msg import SimStats  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from nodes import convert, topics  # noqa: E402
from rotor_rig.bag.reader import committed_counts  # noqa: E402
from tests.nodes._graph import call, spin_until, start, stop, wait_for_line  # noqa: E402

START_TIMEOUT_S = 120.0  # a cold numba cache under parallel load (see test_rig_graph)
EXIT_TIMEOUT_S = 15.0  # the nodes' clean stop (the recorder commits and closes its bag) on a loaded host
DIVERGING = ["--set", "bearing.viscosity=1e-9", "--set", "bearing.bushing=false"]  # diverges at t = 0.001 s


def _rotor_rig(*args: str) -> list[str]:
    return [sys.executable, "-m", "rotor_rig", *args]


def _wait_gone(procs: list, timeout_s: float) -> list:
    """The processes still alive after ``timeout_s`` (zombies count as gone)."""
    deadline = time.monotonic() + timeout_s
    while True:
        alive = [p for p in procs if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.1)  # poll rate


def _node_processes(pid: int) -> list:
    return [p for p in psutil.Process(pid).children(recursive=True) if "nodes." in " ".join(p.cmdline())]


def _cpu_fraction(proc, seconds: float) -> float:
    """Share of one core the process used over ``seconds`` of wall time (user + system)."""
    def cpu() -> float:
        t = proc.cpu_times()
        return t.user + t.system

    c0, w0 = cpu(), time.monotonic()
    time.sleep(seconds)  # the measurement window itself
    return (cpu() - c0) / (time.monotonic() - w0)


def _read_bag(bag_dir: Path) -> dict[str, int]:
    """Messages per topic, read by rosbags (an independent reader) from the bag directory."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    counts: dict[str, int] = {}
    with AnyReader([bag_dir], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


@pytest.mark.parametrize("command", ["up", "run"])
def test_kill_9_of_the_supervisor_ends_every_node_and_the_bag_is_closed(ros_env, ros_domain_id, tmp_path,
                                                                        command) -> None:
    """Item 1: ``kill -9`` of ``rotor-rig up`` / ``run`` (which cannot clean up) still ends every node
    within seconds, the recorder closing its bag (readable, metadata.yaml counting every message)."""
    run_dir = tmp_path / "rig"
    log = tmp_path / f"{command}.log"
    d = ["--domain-id", str(ros_domain_id)]
    if command == "up":
        argv, n_nodes = ["up", "--record", str(run_dir), *d], 4  # recorder, diagnostics, speed, simulator
    else:
        argv, n_nodes = ["run", "--profile", "hold:2000:60", "--rtf", "1", "--out", str(run_dir), *d], 3
    with log.open("w") as f:
        sup = subprocess.Popen(_rotor_rig(*argv), env=ros_env, stdout=f, stderr=subprocess.STDOUT)
    children: list = []
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while committed_counts(run_dir / "bag").get("/rig/probes", 0) == 0:
            assert sup.poll() is None, log.read_text()[-3000:]
            assert time.monotonic() < deadline, "no probe blocks recorded"
            time.sleep(0.2)  # poll rate: the bag commits once a second
        children = _node_processes(sup.pid)
        assert len(children) == n_nodes, [p.cmdline() for p in children]
        os.kill(sup.pid, signal.SIGKILL)
        sup.wait(10.0)
        alive = _wait_gone(children, EXIT_TIMEOUT_S)
        assert not alive, [p.cmdline()[2] for p in alive]
    finally:
        stop(sup)
        for p in _wait_gone(children, 0.0):  # only after a failure: leave nothing behind
            p.kill()
    recorder_log = (run_dir / "logs" / "rig_recorder.log").read_text()
    assert "bag closed after" in recorder_log, recorder_log[-2000:]
    counts = _read_bag(run_dir / "bag")
    assert counts.get("/rig/probes", 0) > 0
    committed = {t: n for t, n in committed_counts(run_dir / "bag").items() if n}
    assert committed == counts  # metadata.yaml was completed at the close


def test_run_takes_a_profile_of_10000_segments(ros_env, ros_domain_id, tmp_path) -> None:
    """Item 1: a profile too long for one command-line argument (210 kB > the kernel's 128 KiB) reaches the
    speed node by file; it used to fail on ``[Errno 7] Argument list too long`` and leave the recorder."""
    profile = tmp_path / "long.txt"
    profile.write_text("".join("hold:2000.0000:0.0001\n" for _ in range(10_000)))  # 1 s in all
    out = tmp_path / "run"
    res = subprocess.run(_rotor_rig("run", "--profile", str(profile), "--rtf", "0", "--out", str(out),
                                    "--json", "--domain-id", str(ros_domain_id)),
                         env=ros_env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    summary = json.loads(res.stdout)
    assert summary["ok"] and summary["profile_duration_s"] == pytest.approx(1.0)
    assert summary["sim_duration_s"] >= 1.0 - 1e-9


def _stats_node(name: str):
    node = rclpy.create_node(name)
    stats: list[SimStats] = []
    node.create_subscription(SimStats, topics.STATS.name, stats.append, QoSProfile(depth=1000))
    return node, stats


def test_an_idle_simulator_does_not_spin_and_stats_run_on_sim_time(ros_env, tmp_path) -> None:
    """Items 2 and 6: paused, and stopped at stop_at_s, the simulator uses < 2 % of a core, at rtf 0 too
    (its pacing timer used to fire with period 0, a busy loop); every SimStats is stamped with the
    simulation time it reports and carries the wall time in ``wall_stamp``."""
    sim = start("nodes.simulator_node", ros_env, "real_time_factor:=0.0", "start_paused:=true",
                "stop_at_s:=0.5", "stats_period_s:=0.2", log=tmp_path / "sim.log")
    speed = start("nodes.speed_command_node", ros_env, "start_rpm:=2000.0", log=tmp_path / "speed.log")
    procs = [sim, speed]
    rclpy.init()
    node, stats = _stats_node("test_idle_simulator")
    try:
        # Paused, with the lookahead computed (it has the initial trajectory).
        spin_until(node, lambda: bool(stats) and stats[-1].paused and stats[-1].solver_steps > 0,
                   START_TIMEOUT_S, "the paused simulator's stats", procs)
        paused_cpu = _cpu_fraction(psutil.Process(sim.pid), 5.0)
        resume = node.create_client(Trigger, "/rig/resume")
        assert call(node, resume, Trigger.Request(), 30.0, "/rig/resume").success
        spin_until(node, lambda: stats[-1].paused and stats[-1].sim_time_s >= 0.5 - 1e-9, 60.0,
                   "the simulator to stop at stop_at_s", procs)
        stopped_cpu = _cpu_fraction(psutil.Process(sim.pid), 5.0)
        n = len(stats)
        spin_until(node, lambda: len(stats) > n, 10.0, "one more report", procs)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        codes = [stop(p) for p in procs]
    assert paused_cpu < 0.02, f"paused simulator used {100 * paused_cpu:.1f} % of a core"
    assert stopped_cpu < 0.02, f"stopped simulator used {100 * stopped_cpu:.1f} % of a core"
    assert codes == [0, 0], (tmp_path / "sim.log").read_text()[-2000:]
    for s in stats:
        assert convert.stamp_ns(s.header.stamp) == convert.s_to_ns(s.sim_time_s)
        assert abs(convert.stamp_s(s.wall_stamp) - time.time()) < 600.0  # a wall-clock time, not sim time


def test_a_diverging_reset_is_reported_by_cmd_and_up(ros_env, ros_domain_id, tmp_path) -> None:
    """Item 3: ``cmd reset-sim`` with a model that diverges at once exits 3 with the error and its time;
    ``up`` prints the same on stderr; /rig/stats carries it; a good reset then runs again (exit 0)."""
    d = ["--domain-id", str(ros_domain_id)]
    err = tmp_path / "up.err"
    with (tmp_path / "up.out").open("w") as fo, err.open("w") as fe:
        up = subprocess.Popen(_rotor_rig("up", "--no-record", "--start-rpm", "2000", *d), env=ros_env,
                              stdout=fo, stderr=fe)
    try:
        wait_for_line(tmp_path / "up.out", "rig up on ROS_DOMAIN_ID", up, START_TIMEOUT_S)
        res = subprocess.run(_rotor_rig("cmd", "reset-sim", *DIVERGING, "--timeout", "30", *d), env=ros_env,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 3, res
        line = res.stderr.strip()
        assert len(line.splitlines()) == 1, res
        assert "simulation stopped at t = " in line and "diverged" in line, res
        text = wait_for_line(err, "simulation stopped at t = ", up, 30.0)
        assert "rotor-rig: rig_simulator: simulation stopped at t = " in text
        res = subprocess.run(_rotor_rig("cmd", "reset-sim", "--timeout", "30", *d), env=ros_env,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 0 and "running" in res.stdout, res
    finally:
        code = stop(up, 30.0)
    assert code == 130, err.read_text()[-3000:]
    assert err.read_text().count("simulation stopped at t = ") == 1  # printed once
