"""The recorder's log times are the simulation times the messages stand for, whatever the load: two
``rotor-rig run``s of one profile, one paced at real time on a quiet host, one as fast as possible beside a
CPU-burning process (the recorder then lags the simulator by a lot), log the rig's data at the same times.
The bags are read back with ``rosbags``, an independent reader. The run also stores its machine (the
``--set`` overrides) in the bag, which ``rotor-rig info`` reports."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

pytest.importorskip("rclpy")
pytest.importorskip("rotor_rig_msgs")

PROFILE = "hold:2000:0.5,ramp:2600:2000,hold:2600:0.3"  # 1.1 s
SET = "rub.clearance=0.44e-3"  # near the preset's 0.45 mm: no rub, but a value only the bag can tell
SIM_TOPICS = ("/clock", "/rig/probes", "/rig/keyphasor", "/rig/speed", "/rig/ground_truth")


def _run(env: dict[str, str], domain: int, out: Path, rtf: str) -> None:
    res = subprocess.run([sys.executable, "-m", "rotor_rig", "run", "--profile", PROFILE, "--rtf", rtf,
                          "--out", str(out), "--json", "--domain-id", str(domain), "--set", SET],
                         env=env, capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr[-3000:]


def _log_times(bag: Path) -> dict[str, list[tuple[int, int]]]:
    """Per topic, (log time, the message's own stamp) in ns, sorted, read by rosbags."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict[str, list[tuple[int, int]]] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, log_ns, raw in reader.messages():
            if conn.topic not in SIM_TOPICS:
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.clock if conn.topic == "/clock" else msg.header.stamp
            out.setdefault(conn.topic, []).append((log_ns, stamp.sec * 1_000_000_000 + stamp.nanosec))
    return {t: sorted(v) for t, v in out.items()}


def test_a_loaded_and_an_unloaded_run_log_the_same_times(ros_env, ros_domain_id, tmp_path) -> None:
    _run(ros_env, ros_domain_id, tmp_path / "quiet", "1")
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        _run(ros_env, ros_domain_id, tmp_path / "loaded", "0")
    finally:
        burner.kill()
        burner.wait()
    quiet, loaded = _log_times(tmp_path / "quiet" / "bag"), _log_times(tmp_path / "loaded" / "bag")
    for bag in (quiet, loaded):
        # The /clock 0 the simulator sends as it starts goes out before its writers wait for the recorder's
        # readers (await_subscribers holds back the chunks), so a bag has it or not, by discovery timing.
        bag["/clock"] = [(log, stamp) for log, stamp in bag["/clock"] if stamp > 0]
    assert set(quiet) == set(SIM_TOPICS)
    for topic in SIM_TOPICS:
        assert quiet[topic] == loaded[topic], topic
        assert all(log == stamp for log, stamp in quiet[topic]), topic  # the simulation time it stands for
    assert quiet["/rig/probes"][0][0] == 0 and len(quiet["/rig/probes"]) == 110
    assert quiet["/clock"][-1][0] == pytest.approx(1.1e9, abs=1)

    info = subprocess.run([sys.executable, "-m", "rotor_rig", "info", str(tmp_path / "loaded"), "--json"],
                          env=ros_env, capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    machine = json.loads(info.stdout)["configuration"]
    assert machine["overrides"] == [SET] and "clearance = 0.00044" in machine["config_toml"]
