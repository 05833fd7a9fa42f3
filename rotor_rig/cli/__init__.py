"""The ``rotor-rig`` command: one module per command or family of commands, over the ROS-free library; the
only part of ``rotor_rig`` that may start ROS, and only inside the rig commands (``up``, ``run``, ``cmd``).

Modules: ``analysis`` (modes, campbell, critical), ``simulate`` (simulate, run-default), ``sweep``,
``reproduce``, ``rig/`` (up, run, cmd on the ROS rig), ``diagnose``, ``score`` (scenarios, score),
``dataset``, ``view``, ``play``, ``info``, ``export``, ``bench``; ``_common`` holds the exit codes, the
parser, the shared checks and the mapping of errors to exit codes.

Every command reads the shipped preset, then ``--config FILE`` (a partial TOML file merged over it), then each
``--set section.key=value`` in order (:func:`rotor_rig.config.load_config`).

Exit codes: 0 success; 2 bad input (a configuration key or a flag out of range, a wrong type, an unknown key,
an output path that cannot be written, a run too long or too large for memory), with one line on stderr
naming the key and what is valid, found before any work starts; 3 the simulation diverged or its step size
collapsed (one line: time and reason); 1 any other rotor_rig error or an output that fails while written;
130 interrupted (Ctrl-C). No traceback is printed for any of these.

Examples
--------
``rotor-rig modes --speed-rpm 5200 --json``, ``rotor-rig critical``,
``rotor-rig campbell --out campbell.png``,
``rotor-rig simulate --speed-rpm 5200 --duration-s 2 --out run.npz --figures figs``,
``rotor-rig run-default``, ``rotor-rig bench --quick``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from .. import __version__
from ..config import load_config
from ._common import EXIT_OK, EXIT_USAGE, PROG, Parser, config_options, run_with_exit_codes

# Each command lives in its own module and imports its heavy dependencies (scipy in linear, numba in the
# solver, matplotlib in plots, rclpy in the rig commands) inside the command, so `--version`, `--help` and
# input errors answer at once.


def build_parser() -> argparse.ArgumentParser:
    """The ``rotor-rig`` argument parser (one sub-command per analysis)."""
    from . import (
        analysis,
        bench,
        dataset,
        diagnose,
        export,
        info,
        play,
        reproduce,
        rig,
        score,
        simulate,
        sweep,
        view,
    )

    common = config_options()
    parser = Parser(prog=PROG, description="Virtual test rig of the dual-disk rotor of Nan et al. (2025).")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    # In this order in `rotor-rig --help`.
    for module in (analysis, simulate, sweep, rig, diagnose, play, score, dataset, reproduce, view, info,
                   export, bench):
        module.add_parser(sub, common)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rotor-rig`` with ``argv`` (default ``sys.argv[1:]``) and return the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name.

    Returns
    -------
    int
        0 success, 1 error, 2 bad input, 3 diverged, 130 interrupted (see the module docstring).
    """
    def command() -> int:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help, --version and usage errors; main returns rather than exits
            return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_USAGE)
        # Validated here for every command, so bad input exits 2 before any work starts.
        cfg = load_config(args.config, args.overrides)
        return args.func(args, cfg)

    return run_with_exit_codes(command)
