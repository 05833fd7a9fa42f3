"""``rotor-rig reproduce``: regenerate the paper's studies (MODEL.md §13) with a claim-by-claim table.

``rotor-rig reproduce --out docs/reproduction [--preset NAME] [--quick]`` runs the speed, eccentricity,
rub-gap and rub-stiffness sweeps (continuation both ways), draws the bifurcation diagrams and the state plots
at the values the paper shows, saves the sweep data and writes ``README.md`` with each claim beside our
classification (:mod:`rotor_rig.reproduce`).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from ..config import RigConfig, list_presets, load_config, preset_path
from ..errors import ConfigError
from ..output_paths import check_output_dir
from ._common import check_workers


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register the ``reproduce`` sub-command."""
    p = sub.add_parser("reproduce", parents=[common],
                       help="regenerate the paper's four studies and the claim-by-claim README")
    p.add_argument("--out", type=Path, default=Path("docs/reproduction"), metavar="DIR",
                   help="output directory (default docs/reproduction)")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help="shipped preset to start from (" + ", ".join(list_presets()) + "); --set applies "
                        "on top")
    p.add_argument("--quick", action="store_true", help="coarse steps (about 1/5 of the paper's values)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local processes per sweep (default: all cores)")
    p.add_argument("--json", action="store_true", help="print the row counts as JSON")
    p.set_defaults(func=reproduce_paper)


def reproduce_paper(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Run the reproduction and print the counts."""
    from ..progress import ProgressBar
    from ..reproduce import ReproductionSettings, reproduce

    check_workers(args.workers)
    preset = "nan2025"
    if args.preset is not None:
        if args.config is not None:
            raise ConfigError("--preset", args.preset, "either --preset or --config, not both")
        # The preset file is complete; merging it over nan2025 changes nothing it does not name.
        cfg = load_config(preset_path(args.preset), args.overrides)
        preset = args.preset
    elif args.config is not None:
        preset = f"nan2025 + {args.config}"
    check_output_dir(args.out, "--out")
    settings = ReproductionSettings.quick() if args.quick else ReproductionSettings.paper()
    bars: list[ProgressBar] = []

    def progress(kind: str) -> ProgressBar:
        for b in bars:
            b.close()
        bars.append(ProgressBar(f"{kind} sweep"))
        return bars[-1]

    rep = reproduce(cfg, args.out, settings, preset=preset, workers=args.workers or os.cpu_count(),
                    progress=progress)
    for b in bars[-1:]:
        b.close()
    counts = rep.counts
    if args.json:
        print(json.dumps({k: {"reproduced": n, "rows": m} for k, (n, m) in counts.items()}, indent=2))
    else:
        n, m = counts["all"]
        per = ", ".join(f"{k} {a}/{b}" for k, (a, b) in counts.items() if k != "all")
        print(f"reproduced {n} of {m} rows ({per}); wrote {args.out}/README.md")
    return 0
