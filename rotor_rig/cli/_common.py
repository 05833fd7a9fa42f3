"""What every ``rotor-rig`` command shares: the exit codes, the parser class and the ``--config``/``--set``
options, the argument checks used by several commands, the run-directory helper, and errors → exit codes.

Exit codes: 0 success; 2 bad input (`ConfigError`, found before any work starts); 3 the simulation diverged
(`DivergenceError`); 1 any other rotor_rig error or an output that fails while written; 130 interrupted.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from ..errors import ConfigError, DivergenceError, RotorRigError

if TYPE_CHECKING:
    from ..config import RigConfig
    from ..faults import FaultSchedule

PROG = "rotor-rig"
EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line on stderr (exit 2), like every other input error."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {' '.join(message.split())}\n")


def config_options() -> Parser:
    """The parent parser of ``--config FILE`` and ``--set KEY=VALUE`` (repeatable), shared by the commands
    that build or read a configuration."""
    common = Parser(add_help=False)
    common.add_argument("--config", metavar="FILE", type=Path,
                        help="TOML file merged over the nan2025 preset")
    common.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one key, e.g. --set rub.clearance=0.5e-3 (repeatable, in order)")
    return common


# ----------------------------------------------------------------------------------------------------------
# Argument checks shared by several commands (each raises a ConfigError naming the flag: exit 2)


def add_worker_options(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--scheduler``, ``--connect-timeout``: where a command's independent runs go."""
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler instead of local processes")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to reach the scheduler and then its first worker (default 10)")


def check_workers(workers: int | None) -> None:
    """``--workers``: unset (all cores) or at least one process."""
    if workers is not None and workers < 1:
        raise ConfigError("--workers", workers, "an integer >= 1")


def check_port(port: int, flag: str) -> None:
    """A TCP port for a web viewer; 0 lets the system pick a free one."""
    if not 0 <= port <= 65535:
        raise ConfigError(flag, port, "a TCP port in [0, 65535] (0: a free one)")


def check_domain(domain: int | None, valid: str = "a ROS domain id in [0, 232] (1..101 are safe on Linux)"
                 ) -> None:
    """``--domain-id``: unset (the environment's ``ROS_DOMAIN_ID``) or a ROS 2 domain id."""
    if domain is not None and not 0 <= domain <= 232:
        raise ConfigError("--domain-id", domain, valid)


def add_faults_option(p: argparse.ArgumentParser) -> None:
    """``--faults T:KEY=VALUE[/RAMP_S],...`` or a file of such entries (repeatable: the entries add up)."""
    p.add_argument("--faults", action="append", default=[], metavar="T:KEY=VALUE[/RAMP_S],...|FILE",
                   help="fault schedule: at simulation time T (s) the run-time key KEY steps to VALUE, or "
                        "ramps to it over RAMP_S s, e.g. '6:disk2.eccentricity=1.0e-3,10:rub.clearance="
                        "0.30e-3/5'; or a file of such entries, one or more per line, # comments "
                        "(repeatable)")


def fault_schedule(texts: list[str], cfg: RigConfig) -> FaultSchedule:
    """The ``--faults`` schedule, checked against ``cfg`` (a bad entry: a ConfigError naming ``--faults``
    or the entry's key, and what is valid)."""
    from ..faults import FaultSchedule, parse_faults

    schedule = parse_faults(texts, "--faults") if texts else FaultSchedule.empty()
    schedule.check(cfg)
    return schedule


# ----------------------------------------------------------------------------------------------------------
# Output


def print_json(obj: object) -> None:
    """Print ``obj`` as indented JSON; a NaN is an error (invalid JSON), so commands turn gaps into null."""
    print(json.dumps(obj, indent=2, allow_nan=False))


def finite_or_none(v: float) -> float | None:
    """``v`` as a float, or None (JSON null) where it is NaN or infinite."""
    return float(v) if math.isfinite(v) else None


def new_run_dir(root: Path, stamp: str | None = None) -> Path:
    """``root/<stamp>`` (default the local time, ``YYYYmmdd-HHMMSS``), with a ``-2``, ``-3``... suffix if two
    runs start in the same second."""
    root.mkdir(parents=True, exist_ok=True)
    stamp = stamp or _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    for i in range(1, 1000):
        d = root / (stamp if i == 1 else f"{stamp}-{i}")
        try:
            d.mkdir()
            return d
        except FileExistsError:
            continue
    raise RotorRigError(f"cannot create a new run directory under {root}")


# ----------------------------------------------------------------------------------------------------------
# Errors → exit codes


def fail(message: str) -> None:
    """One line on stderr, prefixed with the program name."""
    print(f"{PROG}: {' '.join(message.split())}", file=sys.stderr)


def run_with_exit_codes(command: Callable[[], int]) -> int:
    """Run ``command`` and return its exit code; each rotor_rig error becomes its exit code and one line on
    stderr, never a traceback (the module docstring lists the codes)."""
    try:
        return command()
    except ConfigError as exc:
        fail(f"error: {exc}")
        return EXIT_USAGE
    except DivergenceError as exc:
        fail(str(exc))
        return EXIT_DIVERGED
    except RotorRigError as exc:
        fail(f"error: {exc}")
        return EXIT_ERROR
    except OSError as exc:  # an output path that cannot be written, a full disk
        fail(f"error: {exc}")
        return EXIT_ERROR
    except KeyboardInterrupt:
        fail("interrupted")
        return EXIT_INTERRUPTED
