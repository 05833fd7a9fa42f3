"""``rotor-rig bench``: the solver real-time-factor benchmark, ``bench/solver_rtf.py``, with the command's
``--config``/``--set`` as the base configuration of every case.
"""

from __future__ import annotations

import argparse
import importlib
from types import ModuleType

from ..config import RigConfig
from ..errors import RotorRigError
from ._common import EXIT_ERROR


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register ``bench``."""
    p = sub.add_parser("bench", parents=[common],
                       help="solver real-time-factor benchmark (bench/solver_rtf.py)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--quick", action="store_true", help="short version")
    p.set_defaults(func=run_benchmark)


def _import_bench() -> ModuleType:
    """Import ``bench.solver_rtf``; ``bench/`` is installed with the project (pyproject's package list)."""
    return importlib.import_module("bench.solver_rtf")


def run_benchmark(args: argparse.Namespace, cfg: RigConfig | None) -> int:
    """Run ``bench.solver_rtf.main`` with this command's flags; its exit code is the command's."""
    try:
        bench = _import_bench()
    except ImportError as exc:
        raise RotorRigError(f"the benchmark bench/solver_rtf.py is not importable ({exc}); run from a "
                            "checkout of the repository that contains bench/solver_rtf.py") from None
    if not hasattr(bench, "main"):
        raise RotorRigError("bench/solver_rtf.py defines no main(argv)")
    # --config/--set become the base configuration of every case (the cases add their own keys).
    flags = (["--json"] if args.json else []) + (["--quick"] if args.quick else [])
    flags += ["--config", str(args.config)] if args.config is not None else []
    flags += [f for t in args.overrides for f in ("--set", t)]
    try:
        return int(bench.main(flags) or 0)
    except SystemExit as exc:  # the benchmark's own argument parser; main returns rather than exits
        return exc.code if isinstance(exc.code, int) else EXIT_ERROR
