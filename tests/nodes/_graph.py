"""Starting rig nodes as processes and waiting on the graph, for the cross-process tests."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import rclpy

REPO = Path(__file__).resolve().parents[2]
N_CHANNELS, N_SAMPLES, FS_HZ = 8, 256, 25_600.0


def start(module: str, env: dict[str, str], *params: str, log: Path) -> subprocess.Popen:
    """``python -m module --ros-args -p p1 -p p2 ...``, output to ``log``."""
    args = [sys.executable, "-m", module, "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, cwd=REPO, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)


def stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT, then SIGKILL after ``timeout_s``; the exit code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def wait_for_line(path: Path, text: str, proc: subprocess.Popen, timeout_s: float) -> str:
    """Poll the output file ``path`` of ``proc`` until it holds ``text``; its content then."""
    deadline = time.monotonic() + timeout_s
    while True:
        content = path.read_text() if path.exists() else ""
        if text in content:
            return content
        assert proc.poll() is None, f"{proc.args} exited with {proc.returncode}: {content[-2000:]}"
        assert time.monotonic() < deadline, f"timed out waiting for {text!r}: {content[-2000:]}"
        time.sleep(0.1)  # poll rate


def spin_until(node, cond: Callable[[], bool], timeout_s: float, what: str,
               procs: Sequence[subprocess.Popen] = ()) -> None:
    """Spin ``node`` until ``cond()``; fail naming ``what`` on timeout or when a process exits."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        for p in procs:
            assert p.poll() is None, f"{p.args[2]} exited with {p.returncode} while waiting for {what}"
        assert time.monotonic() < deadline, f"timed out after {timeout_s} s waiting for {what}"
        rclpy.spin_once(node, timeout_sec=0.05)


def call(node, client, request, timeout_s: float = 10.0, what: str = "a service"):
    """Call a service and spin until the answer."""
    assert client.wait_for_service(timeout_sec=timeout_s), f"{what} not available"
    future = client.call_async(request)
    spin_until(node, future.done, timeout_s, what)
    return future.result()


def gaps(indices: Sequence[int]) -> list[tuple[int, int, int]]:
    """(position, index before, index after) wherever first_sample_index does not advance by one block."""
    d = np.diff(np.asarray(indices))
    return [(int(i), indices[i], indices[i + 1]) for i in np.flatnonzero(d != N_SAMPLES)]


def contiguous(indices: Sequence[int]) -> bool:
    assert len(indices) > 1 and not gaps(indices), (len(indices), gaps(indices)[:5])
    return True


def has_subscriber(node, topic: str, node_name: str) -> bool:
    """Whether the graph shows ``node_name`` subscribed to ``topic``."""
    return any(i.node_name == node_name for i in node.get_subscriptions_info_by_topic(topic))
