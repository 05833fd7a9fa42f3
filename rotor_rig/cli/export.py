"""``rotor-rig export BAG --format npz|parquet|csv|mat --out PATH [--topics T ...] [--start S] [--end S]
[--volts]``: a recording as tables for pandas or MATLAB (`rotor_rig.export`), in one streaming pass.

``parquet`` and ``csv`` write the directory PATH with one file per table (``probes``, ``keyphasor``,
``speed``, ``events``, ``ground_truth``); ``npz`` and ``mat`` the file PATH with ``<table>_<column>`` arrays
(``probes_disk2_x_m``). It prints the rows written per table (``--json``: as JSON). Exit 0; 1 for a missing,
cut or damaged bag (nothing left at PATH); 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..config import RigConfig


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register the ``export`` sub-command."""
    from ..export import FORMATS, TABLES

    p = sub.add_parser("export", help="a recording as tables for pandas or MATLAB (npz, parquet, csv, mat)",
                       description="Export a recording's probe channels (m, and volts with --volts), "
                                   "keyphasor, speed, events and ground truth as tables, streaming.")
    p.add_argument("bag", type=Path, metavar="BAG",
                   help="the recording: a run directory (holding bag/), a bag directory or an .mcap file")
    p.add_argument("--format", required=True, choices=FORMATS, help="the output format")
    p.add_argument("--out", required=True, type=Path, metavar="PATH",
                   help="the output: a directory for parquet and csv, a file for npz and mat")
    p.add_argument("--topics", nargs="+", default=None, metavar="T",
                   help="only these tables or topics: " + ", ".join(f"{n} ({t})" for n, t in TABLES.items()))
    p.add_argument("--start", type=float, default=None, metavar="S", help="from this time (s)")
    p.add_argument("--end", type=float, default=None, metavar="S", help="up to this time (s)")
    p.add_argument("--volts", action="store_true", help="also the probes' gap voltage (<channel>_v)")
    p.add_argument("--json", action="store_true", help="print the rows per table as JSON")
    p.set_defaults(func=export_bag, config=None, overrides=[])


def export_bag(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Check the output path, export, print the rows per table."""
    from ..export import export_recording, table_names
    from ..output_paths import check_output_dir, check_output_file

    table_names(args.topics)  # bad names exit 2 before the bag is read
    if args.format in ("parquet", "csv"):
        check_output_dir(args.out, "--out")
    else:
        check_output_file(args.out, "--out")
    counts = export_recording(args.bag, args.out, args.format, tables=args.topics, start_s=args.start,
                              end_s=args.end, volts=args.volts)
    if args.json:
        print(json.dumps({"out": str(args.out), "format": args.format, "rows": counts}))
    else:
        for table, n in counts.items():
            print(f"{table:13s} {n:10d} rows")
        print(f"written to {args.out} ({args.format})")
    return 0
