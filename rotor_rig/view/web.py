"""Rerun's web viewer on 127.0.0.1: the ``rerun`` binary of the rerun-sdk wheel as a child process.

`start_web_viewer` serves a web viewer over HTTP and a gRPC server, both bound to loopback (the Python
``rr.serve_web_viewer`` binds every interface); given an ``.rrd`` it serves that recording, without one it
is a proxy that a logging process reaches with ``rr.connect_grpc(grpc_url(port))``. `view_url` is the page
to open: the viewer with the gRPC server to load from.
"""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

from rotor_rig.errors import RotorRigError

__all__ = ["free_port", "grpc_url", "rerun_binary", "start_web_viewer", "stop", "view_url"]


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def grpc_url(grpc_port: int) -> str:
    return f"rerun+http://127.0.0.1:{grpc_port}/proxy"


def view_url(web_port: int, grpc_port: int) -> str:
    """The web viewer's address with the gRPC server to load from."""
    return f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(grpc_url(grpc_port), safe='')}"


def listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def rerun_binary() -> str:
    """The ``rerun`` executable of the rerun-sdk wheel itself (``python -m rerun`` would be a wrapper
    process whose termination leaves the server running)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    exe = Path(sys.executable).parent / "rerun"
    if exe.is_file():
        return str(exe)
    found = shutil.which("rerun")
    if found is None:
        raise RotorRigError("no rerun executable (the rerun-sdk package provides it)")
    return found


def start_web_viewer(web_port: int, grpc_port: int, rrd: Path | None = None, log: Path | None = None,
                     timeout_s: float = 30.0) -> subprocess.Popen:
    """Start ``rerun --serve-web --bind 127.0.0.1`` and wait until both ports listen.

    Raises
    ------
    RotorRigError
        The server exited or did not listen within ``timeout_s`` (with its last log line).
    """
    cmd = [rerun_binary(), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
           "--port", str(grpc_port)]
    if rrd is not None:
        cmd.insert(1, str(rrd))
    out = log.open("wb") if log is not None else subprocess.DEVNULL
    try:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent())
    finally:
        if log is not None:
            out.close()
    deadline = time.monotonic() + timeout_s
    while not (listening(web_port) and listening(grpc_port)):
        if proc.poll() is not None or time.monotonic() > deadline:
            stop(proc)
            tail = log.read_text(errors="replace").strip().splitlines()[-1:] if log and log.exists() else []
            raise RotorRigError(f"the Rerun web viewer did not start on ports {web_port}, {grpc_port}"
                                + (f": {tail[0]}" if tail else ""))
        time.sleep(0.1)
    return proc


def _die_with_parent():
    """A preexec function for the child: SIGTERM it when the parent dies (Linux prctl PR_SET_PDEATHSIG), so
    a killed logging process leaves no server behind; None elsewhere. libc is loaded here, in the parent:
    after a fork only the call itself runs."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes
    import signal

    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    sigterm = int(signal.SIGTERM)
    return lambda: prctl(1, sigterm)  # PR_SET_PDEATHSIG = 1


def stop(proc: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """Terminate the server (SIGTERM, SIGKILL after ``timeout_s``)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
