"""`nodes.spin.run_node`: how a node process stops on SIGINT and SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def _signal_when(tmp_path: Path, ros_env: dict, mark: str, sig: signal.Signals) -> tuple[int, str]:
    """Start the busy node, send ``sig`` once it has written ``mark``; its exit code and stderr."""
    proc = subprocess.Popen([sys.executable, str(HERE / "_busy_node.py"), str(tmp_path)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / mark).exists():
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, f"the node never wrote {mark}"
            time.sleep(0.01)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_lets_the_running_callback_finish(ros_env, tmp_path, sig) -> None:
    # A callback cut short half way through leaves the node's output inconsistent: the viewer had sent some
    # planes of a batch of revolutions and not the others when Ctrl-C raised KeyboardInterrupt in it.
    code, err = _signal_when(tmp_path, ros_env, "entered", sig)
    assert code == 0, err
    assert (tmp_path / "finished").exists(), "the callback was cut short"
    assert (tmp_path / "closed").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_ends_a_node_with_nothing_left_to_wake_it(ros_env, tmp_path, sig) -> None:
    # After its one callback the node has no timer and no subscription: only the signal can wake its
    # executor (a speed node waiting on a paused simulator's clock was killed after 10 s instead).
    code, err = _signal_when(tmp_path, ros_env, "finished", sig)
    assert code == 0, err
    assert (tmp_path / "closed").exists()
