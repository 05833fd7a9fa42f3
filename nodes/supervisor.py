"""Supervisor: the rig's nodes as separate processes, started, polled and stopped together.

Each node runs as ``sys.executable -m nodes.<module> --ros-args -p name:=value ...`` (the project is
installed, so this works from any directory with the venv's python), its stdout and stderr in
``<log_dir>/<node>.log``. The children run in their own process group, so a Ctrl-C in the terminal reaches
the supervisor alone, which then stops them in order: every node but the recorder first (SIGINT, then SIGKILL
after a timeout), the recorder last so that it drains what the others sent and closes its bag.

However the supervisor ends (``kill -9`` included), its nodes end with it: each child is told the
supervisor's pid (``ROTOR_RIG_SUPERVISOR_PID``) and `nodes.spin.run_node` asks the kernel for a SIGTERM when
its parent dies (``PR_SET_PDEATHSIG``), which it handles as a clean stop (the recorder closes its bag). The
kernel ties that signal to the *thread* that started the child, so start the children from a thread that
lives as long as the supervisor (the main thread, as the CLI does).

Environment of the children: ``ROS_DOMAIN_ID`` from ``domain_id`` (else inherited), ``ROS_LOG_DIR`` set to
``<log_dir>/ros`` when unset.
"""

from __future__ import annotations

import ctypes
import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

STOP_TIMEOUT_S = 10.0
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
RECORDER = "rig_recorder"
#: Environment variable naming the supervisor's pid, for `nodes.spin.run_node`'s parent-death check.
SUPERVISOR_PID_ENV = "ROTOR_RIG_SUPERVISOR_PID"


def set_pdeathsig(sig: int) -> bool:
    """Ask the kernel for ``sig`` when this process's parent (thread) dies; False where prctl is missing."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):  # not Linux
        return False


def ros_param(name: str, value: object) -> str:
    """One ``--ros-args -p`` argument, ``name:=value``, with the value in ROS's YAML syntax."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = repr(value)
    elif isinstance(value, int):
        text = str(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_yaml_scalar(v) for v in value) + "]"
    else:
        text = _yaml_scalar(value)
    return f"{name}:={text}"


def _yaml_scalar(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    s = str(value).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{s}"'


@dataclass
class Child:
    """One node process."""

    name: str  # the ROS node name, e.g. rig_simulator
    module: str  # e.g. nodes.simulator_node
    proc: subprocess.Popen
    log_path: Path
    _log: IO[bytes] = field(repr=False)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def last_lines(self, n: int = 5) -> list[str]:
        """The last ``n`` non-empty lines of the node's log."""
        try:
            text = self.log_path.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return []
        return [ln for ln in text.splitlines() if ln.strip()][-n:]


def _exit_text(code: int) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with code {code}"


class Supervisor:
    """Start rig nodes, watch them, stop them all when one dies or on request.

    Parameters
    ----------
    log_dir : Path
        Where each node's log goes (created).
    domain_id : int, optional
        ROS_DOMAIN_ID of the children (default: inherited).
    env : mapping, optional
        Base environment (default ``os.environ``).
    """

    def __init__(self, log_dir: Path, domain_id: int | None = None, env: Mapping[str, str] | None = None
                 ) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ if env is None else env)
        if domain_id is not None:
            self.env["ROS_DOMAIN_ID"] = str(domain_id)
        if not self.env.get("ROS_LOG_DIR"):
            self.env["ROS_LOG_DIR"] = str(self.log_dir / "ros")
        self.env[SUPERVISOR_PID_ENV] = str(os.getpid())
        self.children: list[Child] = []

    def start(self, name: str, module: str, params: Mapping[str, object] | Iterable[str] = ()) -> Child:
        """Start ``python -m module --ros-args -p ...``; ``params`` maps names to values (or is ready
        ``name:=value`` strings)."""
        args = [sys.executable, "-m", module, "--ros-args"]
        items = ([ros_param(k, v) for k, v in params.items()] if isinstance(params, Mapping)
                 else list(params))
        for p in items:
            args += ["-p", p]
        log_path = self.log_dir / f"{name}.log"
        log = log_path.open("ab")
        try:
            proc = subprocess.Popen(args, env=self.env, stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
        except BaseException:
            log.close()  # the caller stops the children already started
            raise
        child = Child(name, module, proc, log_path, log)
        self.children.append(child)
        return child

    def start_command(self, name: str, command: str) -> Child:
        """Start a user's command line (a detector node, say) in the rig's environment, logged like a node.

        It is not one of our nodes, so it cannot follow the supervisor itself: the kernel sends it a SIGTERM
        when the supervisor dies (set between fork and exec), and `stop` sends it a SIGINT like the others.
        """
        argv = shlex.split(command)
        log_path = self.log_dir / f"{name}.log"
        log = log_path.open("ab")
        try:
            proc = subprocess.Popen(argv, env=self.env, stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True,
                                    preexec_fn=lambda: set_pdeathsig(signal.SIGTERM))
        except BaseException:
            log.close()
            raise
        child = Child(name, argv[0], proc, log_path, log)
        self.children.append(child)
        return child

    def child(self, name: str) -> Child:
        return next(c for c in self.children if c.name == name)

    def poll(self) -> Child | None:
        """The first child that has exited, or None while all run."""
        for c in self.children:
            if c.proc.poll() is not None:
                return c
        return None

    def failure(self, child: Child) -> str:
        """``rig_simulator exited with code 2: <its last log line>``."""
        code = child.proc.returncode
        last = child.last_lines(1)
        return f"{child.name} {_exit_text(code)}" + (f": {last[0].strip()}" if last else "")

    def stop(self, timeout_s: float = STOP_TIMEOUT_S, names: Sequence[str] | None = None) -> dict[str, int]:
        """Stop the children (those named, else all): SIGINT, wait, SIGKILL after ``timeout_s``; the
        recorder after every other node. Return each stopped child's exit code."""
        chosen = [c for c in self.children if names is None or c.name in names]
        first = [c for c in chosen if c.name != RECORDER]
        last = [c for c in chosen if c.name == RECORDER]
        codes = {}
        for group in (first, last):
            codes.update(_stop_all(group, timeout_s))
        for c in chosen:
            if not c._log.closed:
                c._log.close()
        return codes

    def tail(self, child: Child, n: int = 10) -> str:
        return "\n".join(f"  {child.name}| {ln}" for ln in child.last_lines(n))


def _stop_all(children: Sequence[Child], timeout_s: float) -> dict[str, int]:
    for c in children:
        if c.proc.poll() is None:
            try:
                c.proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + timeout_s
    for c in children:
        try:
            c.proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()
    return {c.name: c.proc.returncode for c in children}
