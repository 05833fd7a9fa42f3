"""``rotor-rig sweep``: bifurcation sweeps over speed, eccentricity, rub gap or rub stiffness (MODEL §12.1).

``rotor-rig sweep speed --start 1000 --stop 8000 --step 20 --out DIR`` (units: rpm, m, m, N/m^1.5; the
other parameters from ``--config``/``--set``) writes ``DIR/sweep.npz``, ``DIR/sweep.json``,
``DIR/bifurcation.png`` and, for each ``--show`` value, ``DIR/state_<kind>_<value>.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import RigConfig, validate_speed_rpm
from ..errors import ConfigError
from ..output_paths import check_output_dir
from ._common import add_worker_options, check_workers

if TYPE_CHECKING:
    from ..sweeps import SweepSpec


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register the ``sweep`` sub-command."""
    from ..sweep_kinds import SWEEP_KINDS

    p = sub.add_parser("sweep", parents=[common], help="bifurcation sweep (Poincaré, spectra, classes)")
    p.add_argument("kind", choices=list(SWEEP_KINDS), help="swept parameter")
    p.add_argument("--start", type=float, required=True, help="first value (rpm | m | m | N/m^1.5)")
    p.add_argument("--stop", type=float, required=True, help="last value, inclusive")
    p.add_argument("--step", type=float, required=True, help="increment")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.add_argument("--speed-rpm", type=float, default=5200.0, metavar="R",
                   help="run speed of the non-speed sweeps (rpm, default 5200)")
    p.add_argument("--transient-revs", type=int, default=150, metavar="N",
                   help="revolutions discarded per value (default 150)")
    p.add_argument("--recorded-revs", type=int, default=64, metavar="N",
                   help="revolutions recorded per value (default 64)")
    p.add_argument("--chaos-revs", type=int, default=256, metavar="N",
                   help="revolutions recorded in total for a value that is not periodic (default 256)")
    p.add_argument("--initial", choices=("continuation", "fixed"), default="continuation",
                   help="start each value from the previous one, or from the static equilibrium")
    p.add_argument("--direction", choices=("up", "down", "both"), default="both",
                   help="continuation direction(s) (default both: exposes hysteresis)")
    p.add_argument("--lyapunov", choices=("auto", "always", "never"), default="auto",
                   help="largest Lyapunov exponent: where its vote decides the class (auto), for every "
                        "value, or never")
    p.add_argument("--rtol", type=float, default=1e-4,
                   help="integrator tolerance (default 1e-4; the period test needs a steady section)")
    add_worker_options(p)
    p.add_argument("--show", default="", metavar="V[,V...]",
                   help="values to draw state plots for (orbit + stator, Poincaré, spectrum)")
    p.add_argument("--json", action="store_true",
                   help='print {"values", "classes", "rub_values", "wall_s"} on stdout')
    # argparse reads "-1e-3" as an option (its negative-number pattern has no exponent), so "--start -1e-3"
    # would fail as a missing argument instead of reaching the range check; accept exponent forms too.
    p._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
    p.set_defaults(func=sweep_and_plot)


def _check_speed(speed_rpm: float, cfg: RigConfig, flag: str) -> None:
    """A run speed within the rig's range and, on the oil film, above the speed that carries the rotor."""
    validate_speed_rpm(speed_rpm, cfg, flag, use="integrate")


def _check_run_size(cfg: RigConfig, spec: SweepSpec, local_workers: int | None) -> None:
    """Refuse, before the first value, a sweep whose runs cannot finish or whose buffers do not fit.

    Each value takes up to ``transient + chaos`` revolutions, at least ``solver.steps_per_rev_min`` solver
    steps each (limit :data:`rotor_rig.simulate.MAX_SOLVER_STEPS`); the longest of its ``advance`` calls
    holds ``POINTS_PER_REV`` samples per revolution, in each of ``local_workers`` processes at once (not
    checked on a Dask cluster, ``None``: its workers' memory is not this machine's).
    """
    from ..model import build_model
    from ..reduced_model import reduce_model
    from ..simulate import MAX_SOLVER_STEPS, available_memory_bytes, size_text
    from ..sweeps import POINTS_PER_REV

    spr = cfg.solver.steps_per_rev_min
    revs = {"--transient-revs": spec.transient_revs, "--chaos-revs": spec.chaos_revs}
    flag = max(revs, key=lambda k: revs[k])
    steps = (spec.transient_revs + spec.chaos_revs) * spr
    if steps > MAX_SOLVER_STEPS:
        raise ConfigError(flag, revs[flag], f"runs that can finish: a value takes up to "
                                            f"{spec.transient_revs} transient + {spec.chaos_revs} recorded "
                                            "revolutions x "
                                            f"solver.steps_per_rev_min = {spr}, {steps:.3g} solver steps, "
                                            f"more than the limit of {MAX_SOLVER_STEPS:.0e}")
    if local_workers is None:
        return
    n = reduce_model(build_model(cfg)).n
    # The call's output buffer and the Chunk built from it: 2 x (2n + 3) values per sample.
    need = local_workers * revs[flag] * POINTS_PER_REV * 8 * 2 * (2 * n + 3)
    limit = available_memory_bytes()
    if need > limit:
        raise ConfigError(flag, revs[flag], f"runs that fit in memory: {revs[flag]} revolutions at "
                                            f"{POINTS_PER_REV} samples each in {local_workers} processes "
                                            f"need about {size_text(need)}, more than the "
                                            f"{size_text(limit)} available")


def _show_values(text: str) -> list[float]:
    out = []
    for part in filter(None, (t.strip() for t in text.split(","))):
        try:
            v = float(part)
        except ValueError:
            raise ConfigError("--show", part, "comma-separated numbers in the sweep's unit") from None
        if not math.isfinite(v):
            raise ConfigError("--show", part, "finite numbers")
        out.append(v)
    return out


def sweep_and_plot(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Run the sweep, write its files, print the summary."""
    from ..progress import ProgressBar
    from ..sweep_io import save_sweep
    from ..sweep_kinds import SWEEP_KINDS
    from ..sweep_plots import nearest, plot_bifurcation, plot_state
    from ..sweep_runner import check_scheduler_address, run_sweep
    from ..sweeps import SweepSpec

    check_workers(args.workers)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    if not (math.isfinite(args.connect_timeout) and args.connect_timeout > 0):
        raise ConfigError("--connect-timeout", args.connect_timeout, "a number of seconds > 0")
    check_output_dir(args.out, "--out")
    show = _show_values(args.show)
    # Checked before SweepSpec, whose own check (> 0) does not know the rig's range: one range per flag.
    kind = SWEEP_KINDS[args.kind]
    _check_speed(args.start if kind.is_speed else args.speed_rpm, cfg,
                 "--start" if kind.is_speed else "--speed-rpm")
    directions = ("up", "down") if args.direction == "both" else (args.direction,)
    spec = SweepSpec.from_range(args.kind, args.start, args.stop, args.step, speed_rpm=args.speed_rpm,
                                transient_revs=args.transient_revs, recorded_revs=args.recorded_revs,
                                chaos_revs=max(args.chaos_revs, args.recorded_revs), initial=args.initial,
                                directions=directions, lyapunov=args.lyapunov, rtol=args.rtol)
    # Both ends of the range: the values in between are valid when the ends are (every check is a range).
    ends = (("--start", spec.values[0]), ("--stop", spec.values[-1]))
    if kind.is_speed:
        for flag, v in ends:
            _check_speed(v, cfg, flag)
    else:
        _check_speed(args.speed_rpm, cfg, "--speed-rpm")
        for flag, v in ends:
            try:
                kind.config_for(cfg, v)  # the same validation as --set
            except ConfigError as err:
                raise ConfigError(flag, v, f"{err.valid} ({err.key})") from None
    workers = args.workers or os.cpu_count() or 1
    _check_run_size(cfg, spec, None if args.scheduler is not None else min(workers, len(spec.values)))
    bar = ProgressBar(f"{args.kind} sweep")
    try:
        result = run_sweep(cfg, spec, workers=workers, scheduler=args.scheduler,
                           progress=bar, connect_timeout_s=args.connect_timeout)
    finally:
        bar.close()
    args.out.mkdir(parents=True, exist_ok=True)
    files = list(save_sweep(result, args.out))
    files.append(plot_bifurcation(args.out / "bifurcation.png", result))
    for v in show:
        p = nearest(result.points, v)
        delta = kind.config_for(cfg, p.value).rub.clearance  # the stator circle: δ swept or set
        files.append(plot_state(args.out / f"state_{args.kind}_{p.value:.6g}.png", p, delta,
                                title=f"{args.kind} = {p.value:.6g} ({p.direction})"))
    summary = result.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        classes = ", ".join(f"{k} {v}" for k, v in summary["classes"].items())
        print(f"{summary['values']} values, {summary['runs']} runs in {summary['wall_s']:.1f} s "
              f"({result.scheduler}); classes: {classes}; rub at {summary['rub_values']} runs")
        print(f"wrote {args.out}/: " + ", ".join(f.name for f in files))
    return 0
