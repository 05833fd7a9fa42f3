"""``rotor-rig modes | critical | campbell``: the linear analyses of the rotor on its linearised bearings
(damped modes at one speed, critical speeds with the unbalance-response peaks, the Campbell diagram).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import RigConfig, validate_speed_rpm
from ..errors import ConfigError
from ..output_paths import check_output_file
from ._common import EXIT_OK, finite_or_none, print_json

if TYPE_CHECKING:
    from ..model import RotorModel

DEFAULT_SPEED_RANGE_RPM = (1000.0, 8000.0)  # the paper's speed sweep (MODEL.md §12.1)
UNBALANCE_GRID_RPM = 10.0  # as in MODEL.md §15.4
MAX_CAMPBELL_POINTS = 2000


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register ``modes``, ``campbell`` and ``critical``."""
    speed_range = {"type": float, "nargs": 2, "default": DEFAULT_SPEED_RANGE_RPM, "metavar": ("LO", "HI"),
                   "help": "speed range (rpm, default %(default)s)"}
    p = sub.add_parser("modes", parents=[common], help="damped modes at one speed")
    p.add_argument("--speed-rpm", type=float, required=True, metavar="R", help="shaft speed (rpm)")
    p.add_argument("--max-hz", type=float, default=2000.0, metavar="F", help="highest frequency listed (Hz)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=list_modes)

    p = sub.add_parser("campbell", parents=[common], help="Campbell diagram (PNG) with critical speeds")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="image to write")
    p.add_argument("--speed-range-rpm", **speed_range)
    p.add_argument("--points", type=int, default=80, help="speeds on the grid (default 80)")
    p.add_argument("--n-modes", type=int, default=16, help="lowest modes drawn per speed (default 16)")
    p.add_argument("--max-hz", type=float, default=400.0, metavar="F", help="top of the frequency axis (Hz)")
    p.add_argument("--json", action="store_true", help="print the Campbell data as JSON")
    p.set_defaults(func=draw_campbell)

    p = sub.add_parser("critical", parents=[common],
                       help="critical speeds and linear unbalance-response peaks")
    p.add_argument("--speed-range-rpm", **speed_range)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=list_critical_speeds)


# ----------------------------------------------------------------------------------------------------------
# Input checks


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


# ----------------------------------------------------------------------------------------------------------
# Commands


def list_modes(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..linear import modes
    from ..model import build_model

    speed = _mode_speed(cfg, args.speed_rpm)
    max_hz = _positive(args.max_hz, "--max-hz", "Hz")
    found = modes(build_model(cfg), speed, max_frequency_hz=max_hz)
    rows = [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio, "whirl": m.whirl}
            for m in found]
    if args.json:
        print_json({"speed_rpm": speed, "modes": rows})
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
                    "whirl": c["whirl"], "damping_ratio": finite_or_none(zeta)})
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


def list_critical_speeds(args: argparse.Namespace, cfg: RigConfig) -> int:
    from ..model import build_model

    lo_hi = _speed_range(cfg, args.speed_range_rpm)
    model = build_model(cfg)
    crit = _critical_speeds(model, lo_hi)
    peaks = _unbalance_peaks(model, cfg, lo_hi)
    if args.json:
        print_json({"speed_range_rpm": list(lo_hi), "critical_speeds": crit, "unbalance_peaks": peaks})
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


def draw_campbell(args: argparse.Namespace, cfg: RigConfig) -> int:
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
        freq = [[finite_or_none(v) for v in row] for row in data.frequency_hz]
        zeta = [[finite_or_none(v) for v in row] for row in data.damping_ratio]
        whirl = [[w or None for w in row] for row in data.whirl]
        print_json({"out": str(out), "speed_rpm": [float(s) for s in data.speed_rpm], "frequency_hz": freq,
               "damping_ratio": zeta, "whirl": whirl, "critical_speeds": crit})
        return EXIT_OK
    print(f"wrote {out} ({args.points} speeds, {lo:g}-{hi:g} rpm, modes up to {max_hz:g} Hz)")
    for c in crit:
        print(f"critical speed {c['speed_rpm']:.0f} rpm: forward mode {c['mode']}, "
              f"{c['frequency_hz']:.2f} Hz")
    return EXIT_OK

