"""``rotor-rig simulate | run-default``: nonlinear runs at constant speed without ROS (`rotor_rig.simulate`),
printed as a summary and written as ``.npz`` and figures.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import RigConfig, config_to_toml
from ..errors import ConfigError
from ..output_paths import check_output_dir, check_output_file
from ._common import EXIT_OK, add_faults_option, fault_schedule, new_run_dir, print_json

if TYPE_CHECKING:
    from ..faults import FaultSchedule
    from ..simulate import SimulationResult

# The reference point of the paper (MODEL.md §13, Fig. 10) that `run-default` simulates.
DEFAULT_SPEED_RPM = 5200.0
DEFAULT_TRANSIENT_REVS = 200
DEFAULT_DURATION_S = 2.0  # 173 revolutions at 5200 rpm: >= 64 for the spectrum, 100-200 Poincaré points

# run_constant_speed names its arguments in errors; the CLI reports the flag the user typed.
_SIMULATE_FLAGS = {"speed_rpm": "--speed-rpm", "duration_s": "--duration-s",
                   "transient_revs": "--transient-revs", "fs_hz": "--fs-hz"}
_ARG_NAME = re.compile(r"(?<![\w.])(" + "|".join(_SIMULATE_FLAGS) + r")\b")


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register ``simulate`` and ``run-default``."""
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
    add_faults_option(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=simulate_constant_speed)

    p = sub.add_parser("run-default", parents=[common],
                       help=f"the reference run ({DEFAULT_SPEED_RPM:g} rpm) with its record and figures")
    p.add_argument("--out", type=Path, default=Path("recordings"), metavar="DIR",
                   help="parent of the time-stamped run directory (default recordings/)")
    p.add_argument("--json", action="store_true", help="print where things went and the summary as JSON")
    p.set_defaults(func=run_reference)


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
    ] + _fault_lines(s.get("faults", []))


def _fault_lines(faults: list[dict], most: int = 10) -> list[str]:
    """The schedule, one entry per line up to ``most`` (no line without faults; the JSON has them all)."""
    lines = [f"fault at t = {f['t_s']:g} s (from the start, transient included): {f['key']} = {f['value']:g}"
             + (f" over {f['ramp_s']:g} s" if f["ramp_s"] else "") for f in faults[:most]]
    return lines + ([f"... and {len(faults) - most} more faults"] if len(faults) > most else [])


def _run_constant_speed(cfg: RigConfig, speed_rpm: float, duration_s: float, transient_revs: int,
         fs_hz: float | None, faults: FaultSchedule | None = None) -> SimulationResult:
    from ..simulate import run_constant_speed

    try:
        return run_constant_speed(cfg, speed_rpm, duration_s, transient_revs, fs_hz, faults=faults)
    except ConfigError as exc:
        if exc.key in _SIMULATE_FLAGS:
            # The text may name the other arguments too ("shorten duration_s or lower fs_hz"); a name
            # inside a config key (solver.max_speed_rpm) is left alone.
            valid = _ARG_NAME.sub(lambda m: _SIMULATE_FLAGS[m.group(0)], exc.valid)
            raise ConfigError(_SIMULATE_FLAGS[exc.key], exc.value, valid) from None
        raise


def simulate_constant_speed(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..simulate import save_npz

    if args.out is not None:
        check_output_file(args.out, "--out")
    if args.figures is not None:
        check_output_dir(args.figures, "--figures")
    faults = fault_schedule(args.faults, cfg)
    result = _run_constant_speed(cfg, args.speed_rpm, args.duration_s, args.transient_revs, args.fs_hz,
                                 faults)
    written = []
    if args.out is not None:
        written.append(save_npz(result, args.out))
    if args.figures is not None:
        from ..plots import save_run_figures

        written += save_run_figures(result, args.figures)
    if args.json:
        print_json(result.summary)
        return EXIT_OK
    for line in _summary_lines(result.summary, cfg):
        print(line)
    for p in written:
        print(f"wrote {p}")
    return EXIT_OK


def run_reference(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..plots import save_run_figures
    from ..simulate import save_npz

    check_output_dir(args.out, "--out")
    result = _run_constant_speed(cfg, DEFAULT_SPEED_RPM, DEFAULT_DURATION_S, DEFAULT_TRANSIENT_REVS, None)
    run_dir = new_run_dir(Path(args.out))
    files = [save_npz(result, run_dir / "run.npz")]
    files.append(run_dir / "summary.json")
    files[-1].write_text(json.dumps(result.summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    files.append(run_dir / "config.toml")
    files[-1].write_text(config_to_toml(cfg), encoding="utf-8")
    files += save_run_figures(result, run_dir)
    if args.json:
        print_json({"out_dir": str(run_dir), "files": [str(p) for p in files], "summary": result.summary})
        return EXIT_OK
    print(f"reference run of Nan et al. 2025 (MODEL.md §13): {DEFAULT_SPEED_RPM:g} rpm")
    for line in _summary_lines(result.summary, cfg):
        print(line)
    print(f"wrote {run_dir}/: " + ", ".join(p.name for p in files))
    return EXIT_OK

