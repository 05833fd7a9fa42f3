"""`nodes.spin.run_node`: how a node process stops on SIGINT and SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_lets_the_running_callback_finish(ros_env, tmp_path, sig) -> None:
    # A callback cut short half way through leaves the node's output inconsistent: the viewer had sent some
    # planes of a batch of revolutions and not the others when Ctrl-C raised KeyboardInterrupt in it.
    proc = subprocess.Popen([sys.executable, str(HERE / "_busy_node.py"), str(tmp_path)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "entered").exists():
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, "the callback never ran"
            time.sleep(0.01)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert (tmp_path / "finished").exists(), "the callback was cut short"
    assert (tmp_path / "closed").exists()
