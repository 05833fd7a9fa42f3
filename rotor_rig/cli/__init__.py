"""The ``rotor-rig`` command line: linear analysis, simulation runs and the benchmark, over one configuration.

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
import datetime as _dt
import importlib
import json
import math
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, NoReturn

from .. import __version__
from ..config import RigConfig, config_to_toml, load_config, validate_speed_rpm
from ..errors import ConfigError, DivergenceError, RotorRigError
from ..output_paths import check_output_dir, check_output_file

if TYPE_CHECKING:
    from ..model import RotorModel
    from ..simulate import SimulationResult

# The heavy modules (scipy in linear, numba in the solver, matplotlib in plots) are imported inside the
# commands that need them, so `--version`, `--help` and input errors answer at once.

PROG = "rotor-rig"
EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

# The reference point of the paper (MODEL.md §13, Fig. 10) that `run-default` simulates.
DEFAULT_SPEED_RPM = 5200.0
DEFAULT_TRANSIENT_REVS = 200
DEFAULT_DURATION_S = 2.0  # 173 revolutions at 5200 rpm: >= 64 for the spectrum, 100-200 Poincaré points
DEFAULT_SPEED_RANGE_RPM = (1000.0, 8000.0)  # the paper's speed sweep (MODEL.md §12.1)
UNBALANCE_GRID_RPM = 10.0  # as in MODEL.md §15.4
MAX_CAMPBELL_POINTS = 2000

# run_constant_speed names its arguments in errors; the CLI reports the flag the user typed.
_SIMULATE_FLAGS = {"speed_rpm": "--speed-rpm", "duration_s": "--duration-s",
                   "transient_revs": "--transient-revs", "fs_hz": "--fs-hz"}
_ARG_NAME = re.compile(r"(?<![\w.])(" + "|".join(_SIMULATE_FLAGS) + r")\b")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line on stderr (exit 2), like every other input error."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {' '.join(message.split())}\n")


# ----------------------------------------------------------------------------------------------------------
# Input checks shared by the commands


def _positive(value: float, key: str, unit: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(key, value, f"a finite number > 0 ({unit})")
    return value


def _speed_range(cfg: RigConfig, lo_hi: Sequence[float], key: str = "--speed-range-rpm"
                 ) -> tuple[float, float]:
    """Check LO < HI within the rig's speed range; the oil film needs LO > 0."""
    lo, hi = (float(v) for v in lo_hi)
    film = cfg.bearing.model == "capone"
    top = cfg.solver.max_speed_rpm
    valid = (f"two speeds LO < HI in {'(0' if film else '[0'}, {top:g}] (rpm; solver.max_speed_rpm"
             f"{', the oil film needs LO > 0' if film else ''})")
    ok = all(math.isfinite(v) for v in (lo, hi)) and (lo > 0 if film else lo >= 0) and lo < hi <= top
    if not ok:
        raise ConfigError(key, [lo, hi], valid)
    return lo, hi


def _mode_speed(cfg: RigConfig, speed_rpm: float) -> float:
    return validate_speed_rpm(speed_rpm, cfg, "--speed-rpm", use="linearise")


def _json(obj: object) -> None:
    # allow_nan=False: a NaN would make the output invalid JSON; the commands convert gaps to null first.
    print(json.dumps(obj, indent=2, allow_nan=False))


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


# ----------------------------------------------------------------------------------------------------------
# Commands


def _cmd_modes(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..linear import modes
    from ..model import build_model

    speed = _mode_speed(cfg, args.speed_rpm)
    max_hz = _positive(args.max_hz, "--max-hz", "Hz")
    found = modes(build_model(cfg), speed, max_frequency_hz=max_hz)
    rows = [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio, "whirl": m.whirl}
            for m in found]
    if args.json:
        _json({"speed_rpm": speed, "modes": rows})
        return EXIT_OK
    print(f"modes at {speed:g} rpm ({cfg.bearing.model} bearings, linearised), up to {max_hz:g} Hz")
    print(f"{'#':>3}  {'frequency [Hz]':>14}  {'damping ratio':>13}  whirl")
    for i, r in enumerate(rows, 1):
        print(f"{i:>3}  {r['frequency_hz']:>14.3f}  {r['damping_ratio']:>13.4f}  {r['whirl']}")
    return EXIT_OK


def _critical_speeds(model: RotorModel, lo_hi: tuple[float, float]) -> list[dict]:
    """Forward 1X crossings, each with the damping ratio of the crossing mode.

    A crossing by a heavily damped root (an oil-film mode with ζ near 1) is no resonance; the damping ratio
    lets the reader tell.
    """
    from ..linear import critical_speeds, modes

    out = []
    for c in critical_speeds(model, lo_hi):
        forward = [m for m in modes(model, c["speed_rpm"]) if m.whirl == "forward"]
        near = min(forward, key=lambda m: abs(m.frequency_hz - c["frequency_hz"]), default=None)
        zeta = near.damping_ratio if near is not None else math.nan
        out.append({"speed_rpm": c["speed_rpm"], "frequency_hz": c["frequency_hz"], "mode": c["mode"],
                    "whirl": c["whirl"], "damping_ratio": _finite_or_none(zeta)})
    return out


def _unbalance_peaks(model: RotorModel, cfg: RigConfig, lo_hi: tuple[float, float]) -> list[dict]:
    """Interior maxima of the linear 1X unbalance response of both disks on a 10-rpm grid (MODEL.md §15.4)."""
    import numpy as np

    from ..linear import unbalance_response

    lo, hi = lo_hi
    speeds = np.arange(lo, hi + 0.5 * UNBALANCE_GRID_RPM, UNBALANCE_GRID_RPM)
    nodes = [cfg.disk1.node, cfg.disk2.node]
    amp = unbalance_response(model, speeds, nodes)
    peaks = []
    for j, node in enumerate(nodes):
        a = amp[:, j]
        i = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
        peaks += [{"node": node, "speed_rpm": float(speeds[k]), "amplitude_m": float(a[k])} for k in i]
    return peaks


def _cmd_critical(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..model import build_model

    lo_hi = _speed_range(cfg, args.speed_range_rpm)
    model = build_model(cfg)
    crit = _critical_speeds(model, lo_hi)
    peaks = _unbalance_peaks(model, cfg, lo_hi)
    if args.json:
        _json({"speed_range_rpm": list(lo_hi), "critical_speeds": crit, "unbalance_peaks": peaks})
        return EXIT_OK
    print(f"critical speeds {lo_hi[0]:g}-{lo_hi[1]:g} rpm (forward modes crossing 1X, linearised oil film)")
    print(f"{'speed [rpm]':>11}  {'frequency [Hz]':>14}  {'mode':>4}  {'damping ratio':>13}")
    for c in crit:
        zeta = f"{c['damping_ratio']:.3f}" if c["damping_ratio"] is not None else "-"
        print(f"{c['speed_rpm']:>11.0f}  {c['frequency_hz']:>14.2f}  {c['mode']:>4}  {zeta:>13}")
    print(f"peaks of the linear unbalance response ({UNBALANCE_GRID_RPM:g}-rpm grid)")
    print(f"{'node':>4}  {'speed [rpm]':>11}  {'amplitude [µm]':>14}")
    for p in peaks:
        print(f"{p['node']:>4}  {p['speed_rpm']:>11.0f}  {1e6 * p['amplitude_m']:>14.1f}")
    return EXIT_OK


def _cmd_campbell(args: argparse.Namespace, cfg: RigConfig) -> int:
    import numpy as np

    from ..linear import campbell
    from ..model import build_model
    from ..plots import plot_campbell

    lo, hi = _speed_range(cfg, args.speed_range_rpm)
    max_hz = _positive(args.max_hz, "--max-hz", "Hz")
    if not 2 <= args.points <= MAX_CAMPBELL_POINTS:
        # About 0.6 s per speed: 2000 points is 20 minutes, a million would be a week.
        raise ConfigError("--points", args.points, f"an integer in 2..{MAX_CAMPBELL_POINTS}")
    if args.n_modes < 1:
        raise ConfigError("--n-modes", args.n_modes, "an integer >= 1")
    check_output_file(args.out, "--out")
    model = build_model(cfg)
    data = campbell(model, np.linspace(lo, hi, args.points), n_modes=args.n_modes, max_frequency_hz=max_hz)
    crit = _critical_speeds(model, (lo, hi))
    out = plot_campbell(args.out, data, crit, max_frequency_hz=max_hz)
    if args.json:
        freq = [[_finite_or_none(v) for v in row] for row in data.frequency_hz]
        zeta = [[_finite_or_none(v) for v in row] for row in data.damping_ratio]
        whirl = [[w or None for w in row] for row in data.whirl]
        _json({"out": str(out), "speed_rpm": [float(s) for s in data.speed_rpm], "frequency_hz": freq,
               "damping_ratio": zeta, "whirl": whirl, "critical_speeds": crit})
        return EXIT_OK
    print(f"wrote {out} ({args.points} speeds, {lo:g}-{hi:g} rpm, modes up to {max_hz:g} Hz)")
    for c in crit:
        print(f"critical speed {c['speed_rpm']:.0f} rpm: forward mode {c['mode']}, "
              f"{c['frequency_hz']:.2f} Hz")
    return EXIT_OK


def _summary_lines(summary: dict, cfg: RigConfig) -> list[str]:
    s = summary
    b1, b2 = cfg.bearing.nodes
    e1, e2 = s["max_eccentricity_ratio"]
    lines = ", ".join(f"{d['order']:.3g}X {1e6 * d['amplitude_m']:.3g} µm" for d in s["spectral_lines"])
    rtf = f"{s['rtf']:.1f}" if s.get("rtf") is not None else "-"
    return [
        f"{s['speed_rpm']:g} rpm: {s['duration_s']:g} s recorded after {s['transient_revs']:g} transient "
        f"revolutions, {s['poincare_points']} Poincaré points",
        f"Disk 2: max radius {1e6 * s['max_disk2_radius_m']:.1f} µm (stator clearance "
        f"{1e6 * s['rub_clearance_m']:.0f} µm), in rub contact {100 * s['contact_fraction']:.1f} % "
        "of the time",
        f"journals: max eccentricity ratio {e1:.3f} (node {b1}), {e2:.3f} (node {b2})",
        f"Disk-2 x spectrum: {lines or 'no line (less than one revolution recorded)'}",
        f"solver: {s['steps']} steps, {s['rejected_steps']} rejected, real-time factor {rtf}",
    ]


def _run(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: int,
         fs_hz: float | None) -> SimulationResult:
    from ..simulate import run_constant_speed

    try:
        return run_constant_speed(cfg, speed_rpm, duration_s, transient_revs, fs_hz)
    except ConfigError as exc:
        if exc.key in _SIMULATE_FLAGS:
            # The text may name the other arguments too ("shorten duration_s or lower fs_hz"); a name
            # inside a config key (solver.max_speed_rpm) is left alone.
            valid = _ARG_NAME.sub(lambda m: _SIMULATE_FLAGS[m.group(0)], exc.valid)
            raise ConfigError(_SIMULATE_FLAGS[exc.key], exc.value, valid) from None
        raise


def _cmd_simulate(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..simulate import save_npz

    if args.out is not None:
        check_output_file(args.out, "--out")
    if args.figures is not None:
        check_output_dir(args.figures, "--figures")
    result = _run(cfg, args.speed_rpm, args.duration_s, args.transient_revs, args.fs_hz)
    written = []
    if args.out is not None:
        written.append(save_npz(result, args.out))
    if args.figures is not None:
        from ..plots import save_run_figures

        written += save_run_figures(result, args.figures)
    if args.json:
        _json(result.summary)
        return EXIT_OK
    for line in _summary_lines(result.summary, cfg):
        print(line)
    for p in written:
        print(f"wrote {p}")
    return EXIT_OK


def _new_run_dir(root: Path, stamp: str | None = None) -> Path:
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


def _cmd_run_default(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..plots import save_run_figures
    from ..simulate import save_npz

    check_output_dir(args.out, "--out")
    result = _run(cfg, DEFAULT_SPEED_RPM, DEFAULT_DURATION_S, DEFAULT_TRANSIENT_REVS, None)
    run_dir = _new_run_dir(Path(args.out))
    files = [save_npz(result, run_dir / "run.npz")]
    files.append(run_dir / "summary.json")
    files[-1].write_text(json.dumps(result.summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    files.append(run_dir / "config.toml")
    files[-1].write_text(config_to_toml(cfg), encoding="utf-8")
    files += save_run_figures(result, run_dir)
    if args.json:
        _json({"out_dir": str(run_dir), "files": [str(p) for p in files], "summary": result.summary})
        return EXIT_OK
    print(f"reference run of Nan et al. 2025 (MODEL.md §13): {DEFAULT_SPEED_RPM:g} rpm")
    for line in _summary_lines(result.summary, cfg):
        print(line)
    print(f"wrote {run_dir}/: " + ", ".join(p.name for p in files))
    return EXIT_OK


def _import_bench() -> ModuleType:
    """Import ``bench.solver_rtf``; ``bench/`` is installed with the project (pyproject's package list)."""
    return importlib.import_module("bench.solver_rtf")


def _cmd_bench(args: argparse.Namespace, cfg: RigConfig | None) -> int:
    try:
        bench = _import_bench()
    except ImportError as exc:
        raise RotorRigError(f"the benchmark bench/solver_rtf.py is not importable ({exc}); run from a "
                            "checkout of the repository that contains bench/solver_rtf.py") from None
    try:
        if hasattr(bench, "main"):
            # --config/--set become the base configuration of every case (the cases add their own keys).
            flags = (["--json"] if args.json else []) + (["--quick"] if args.quick else [])
            flags += ["--config", str(args.config)] if args.config is not None else []
            flags += [f for t in args.overrides for f in ("--set", t)]
            return int(bench.main(flags) or 0)
        if not hasattr(bench, "run"):
            raise RotorRigError("bench/solver_rtf.py defines neither main(argv) nor run(quick)")
        report = bench.run(quick=args.quick)
    except SystemExit as exc:  # the benchmark's own argument parser; main returns rather than exits
        return exc.code if isinstance(exc.code, int) else EXIT_ERROR
    if args.json:
        _json(report)
    else:
        for key, value in report.items():
            print(f"{key}: {value}")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------------------
# Parser and entry point


def build_parser() -> argparse.ArgumentParser:
    """The ``rotor-rig`` argument parser (one sub-command per analysis)."""
    common = _Parser(add_help=False)
    common.add_argument("--config", metavar="FILE", type=Path,
                        help="TOML file merged over the nan2025 preset")
    common.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one key, e.g. --set rub.clearance=0.5e-3 (repeatable, in order)")
    speed_range = {"type": float, "nargs": 2, "default": DEFAULT_SPEED_RANGE_RPM, "metavar": ("LO", "HI"),
                   "help": "speed range (rpm, default %(default)s)"}
    parser = _Parser(prog=PROG, description="Virtual test rig of the dual-disk rotor of Nan et al. (2025).")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("modes", parents=[common], help="damped modes at one speed")
    p.add_argument("--speed-rpm", type=float, required=True, metavar="R", help="shaft speed (rpm)")
    p.add_argument("--max-hz", type=float, default=2000.0, metavar="F", help="highest frequency listed (Hz)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser("campbell", parents=[common], help="Campbell diagram (PNG) with critical speeds")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="image to write")
    p.add_argument("--speed-range-rpm", **speed_range)
    p.add_argument("--points", type=int, default=80, help="speeds on the grid (default 80)")
    p.add_argument("--n-modes", type=int, default=16, help="lowest modes drawn per speed (default 16)")
    p.add_argument("--max-hz", type=float, default=400.0, metavar="F", help="top of the frequency axis (Hz)")
    p.add_argument("--json", action="store_true", help="print the Campbell data as JSON")
    p.set_defaults(func=_cmd_campbell)

    p = sub.add_parser("critical", parents=[common],
                       help="critical speeds and linear unbalance-response peaks")
    p.add_argument("--speed-range-rpm", **speed_range)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_critical)

    p = sub.add_parser("simulate", parents=[common], help="nonlinear run at constant speed")
    p.add_argument("--speed-rpm", type=float, required=True, metavar="R", help="shaft speed (rpm)")
    p.add_argument("--duration-s", type=float, default=DEFAULT_DURATION_S, metavar="T",
                   help=f"recorded time after the transient (s, default {DEFAULT_DURATION_S:g})")
    p.add_argument("--transient-revs", type=int, default=DEFAULT_TRANSIENT_REVS, metavar="N",
                   help=f"revolutions integrated first and discarded (default {DEFAULT_TRANSIENT_REVS})")
    p.add_argument("--fs-hz", type=float, default=None, metavar="F",
                   help="output sample rate (Hz, default solver.probe_rate_hz)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE.npz",
                   help="write the run to this .npz file")
    p.add_argument("--figures", type=Path, default=None, metavar="DIR",
                   help="write orbit.png, poincare.png, spectrum.png and overview.png into DIR")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("run-default", parents=[common],
                       help=f"the reference run ({DEFAULT_SPEED_RPM:g} rpm) with its record and figures")
    p.add_argument("--out", type=Path, default=Path("recordings"), metavar="DIR",
                   help="parent of the time-stamped run directory (default recordings/)")
    p.add_argument("--json", action="store_true", help="print where things went and the summary as JSON")
    p.set_defaults(func=_cmd_run_default)

    from . import sweep

    sweep.add_parser(sub, common)

    from . import rig

    rig.add_parser(sub, common)

    from . import diagnose

    diagnose.add_parser(sub, common)

    from . import play

    play.add_parser(sub, common)

    from . import score

    score.add_parser(sub, common)

    from . import reproduce

    reproduce.add_parser(sub, common)

    from . import view

    view.add_parser(sub, common)

    from . import info

    info.add_parser(sub, common)

    p = sub.add_parser("bench", parents=[common],
                       help="solver real-time-factor benchmark (bench/solver_rtf.py)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--quick", action="store_true", help="short version")
    p.set_defaults(func=_cmd_bench)
    return parser


def _fail(message: str) -> None:
    print(f"{PROG}: {' '.join(message.split())}", file=sys.stderr)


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
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help, --version and usage errors; main returns rather than exits
            return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_USAGE)
        # Validated here for every command, so bad input exits 2 before any work starts.
        cfg = load_config(args.config, args.overrides)
        return args.func(args, cfg)
    except ConfigError as exc:
        _fail(f"error: {exc}")
        return EXIT_USAGE
    except DivergenceError as exc:
        _fail(str(exc))
        return EXIT_DIVERGED
    except RotorRigError as exc:
        _fail(f"error: {exc}")
        return EXIT_ERROR
    except OSError as exc:  # an output path that cannot be written, a full disk
        _fail(f"error: {exc}")
        return EXIT_ERROR
    except KeyboardInterrupt:
        _fail("interrupted")
        return EXIT_INTERRUPTED

