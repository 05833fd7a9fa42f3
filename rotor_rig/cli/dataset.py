"""``rotor-rig dataset``: N seeded random rig runs from the fault library, each a rig bag, with an index.

``rotor-rig dataset --n N --seed S --out DIR [--faults-mix FILE] [--duration-s T] [--workers K |
--scheduler tcp://HOST:PORT] [--json]`` writes

* ``DIR/runs/run_NNNNN/`` per run: ``bag/`` (the rig's topics, as `rotor-rig scenarios` writes them) and
  ``scenario.json`` (the run's definition and its measured truth), so ``rotor-rig score DIR`` scores a
  dataset as it scores the suite;
* ``DIR/index.parquet``: one row per run (run id, seed, fault kind, profile, faults, noise, the true
  conditions and their labels with onset and clear times, file paths);
* ``DIR/dataset.json``: the generator (n, seed, faults mix, run length, rotor_rig version).

Runs are drawn from (seed, index) alone (`rotor_rig.dataset`), so local worker processes and a Dask
cluster write the same bags, byte for byte. A rerun of the same command skips the runs already complete;
the same DIR with another seed, mix or length is refused.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

from ..config import RigConfig
from ..errors import ClusterError, ConfigError, RotorRigError
from ._common import add_worker_options, check_workers, print_json

DATASET_JSON = "dataset.json"
INDEX = "index.parquet"


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register the ``dataset`` sub-command (no --config/--set: each run defines its machine)."""
    p = sub.add_parser("dataset", help="N seeded random labelled rig runs (bags, index.parquet, "
                                       "dataset.json)",
                       description="Generate a labelled dataset: N random rig runs drawn from the fault "
                                   "library by a seed, each a rig bag with its truth, and an index table. "
                                   "Each run defines its machine (the nan2025 preset plus its own "
                                   "overrides, recorded in its bag), so there is no --config or --set.")
    p.add_argument("--n", type=int, required=True, metavar="N", help="number of runs")
    p.add_argument("--seed", type=int, required=True, metavar="S", help="the dataset's seed")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    p.add_argument("--faults-mix", type=Path, default=None, metavar="FILE",
                   help="JSON {kind: weight} over the fault kinds none, unbalance_change, preload, crack, "
                        "rub, gap_closure (default: all alike)")
    p.add_argument("--duration-s", type=float, default=6.0, metavar="T",
                   help="length of each run (s, default 6; the fault starts between T/3 and 0.6 T)")
    add_worker_options(p)
    p.add_argument("--json", action="store_true",
                   help='print {"out", "n", "written", "skipped", "wall_s", ...} on stdout')
    p.set_defaults(func=generate_dataset, config=None, overrides=[])


def _spec(args: argparse.Namespace) -> Any:
    from ..dataset import DatasetSpec, FaultsMix

    mix = FaultsMix.from_file(args.faults_mix) if args.faults_mix is not None else FaultsMix.default()
    return DatasetSpec(args.n, args.seed, mix, args.duration_s)


def _check_existing(out: Path, spec: Any) -> None:
    """A DIR that already holds a dataset must hold this one (the same generator), else nothing is added."""
    path = out / DATASET_JSON
    if not path.is_file():
        return
    try:
        old = json.loads(path.read_text(encoding="utf-8"))["generator"]
    except (OSError, ValueError, KeyError, TypeError):
        raise ConfigError("--out", str(out), f"a new directory or one of this dataset ({path} is unreadable)"
                          ) from None
    new = spec.to_dict()
    if {k: old.get(k) for k in new if k != "n"} != {k: v for k, v in new.items() if k != "n"}:
        raise ConfigError("--out", str(out), f"a new directory or one of the same seed, faults mix and run "
                                             f"length (it holds seed {old.get('seed')}, mix "
                                             f"{old.get('faults_mix')}, {old.get('duration_s')} s runs)")


def generate_dataset(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Write the dataset's missing runs, then its index and description."""
    from .. import __version__
    from ..output_paths import check_output_dir
    from ..progress import ProgressBar
    from ..sweep_runner import check_scheduler_address

    spec = _spec(args)
    check_workers(args.workers)
    if args.scheduler:
        check_scheduler_address(args.scheduler)
    out = check_output_dir(args.out, "--out")
    _check_existing(out, spec)
    from nodes.dataset_writer import read_run, run_dir

    (out / "runs").mkdir(parents=True, exist_ok=True)
    done = [i for i in range(spec.n) if run_dir(out, i).is_dir()]
    todo = [i for i in range(spec.n) if not run_dir(out, i).is_dir()]
    meta = {"generator": spec.to_dict(), "rotor_rig": __version__,
            "layout": {"runs": "runs/run_NNNNN/{bag/, scenario.json}", "index": INDEX}}
    (out / DATASET_JSON).write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    bar = ProgressBar("dataset (runs)")
    w0 = time.perf_counter()
    docs: dict[int, dict] = {}

    def got(index: int, doc: dict) -> None:
        docs[index] = doc
        bar(len(done) + len(docs), spec.n)

    try:
        bar(len(done), spec.n)
        where = _run(todo, str(out), spec.to_dict(), args, got)
    finally:
        bar.close()
    wall = time.perf_counter() - w0
    for i in done:
        docs[i] = read_run(out, i)
    _write_index(out, docs, spec)
    simulated = sum(docs[i]["scenario"]["duration_s"] for i in todo)
    generation = sum(docs[i]["generation_wall_s"] for i in todo)
    summary = {"out": str(out), "n": spec.n, "written": len(todo), "skipped": len(done), "where": where,
               "wall_s": wall, "simulated_s": simulated,
               "simulated_s_per_wall_s": simulated / wall if todo and wall > 0 else None,
               "simulated_s_per_generation_s": simulated / generation if todo and generation > 0 else None,
               "index": str(out / INDEX)}
    if args.json:
        print_json(summary)
    else:
        print(f"{spec.n} runs in {out} ({len(todo)} written, {len(done)} already complete) in {wall:.1f} s "
              f"on {where}; index {out / INDEX}")
    return 0


def _run(todo: list[int], root: str, spec_dict: dict, args: argparse.Namespace, got) -> str:
    """Write the runs ``todo``; ``got(index, doc)`` after each; returns where they ran."""
    from nodes.dataset_writer import die_with_parent, write_run

    if not todo:
        return "nowhere (all runs complete)"
    if args.scheduler:
        return _run_dask(todo, root, spec_dict, args, got)
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from multiprocessing import get_context

    n_proc = min(args.workers or os.cpu_count() or 1, len(todo))
    # spawn, not fork: the parent may hold threads and numba state; each worker is a fresh interpreter.
    pool = ProcessPoolExecutor(max_workers=n_proc, mp_context=get_context("spawn"),
                               initializer=die_with_parent)
    try:
        pending = {pool.submit(write_run, root, spec_dict, i) for i in todo}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                got(*fut.result())
    except BaseException:
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return f"local ({n_proc} process{'es' if n_proc > 1 else ''})"


def _run_dask(todo: list[int], root: str, spec_dict: dict, args: argparse.Namespace, got) -> str:
    from distributed import as_completed

    from nodes.dataset_writer import write_run

    from ..sweep_runner import connect_cluster, one_line

    address = args.scheduler
    with connect_cluster(address, args.connect_timeout) as client:
        n_threads = sum(client.nthreads().values()) or 1
        futures = [client.submit(write_run, root, spec_dict, i, pure=False) for i in todo]
        for fut in as_completed(futures):
            try:
                got(*fut.result())
            except RotorRigError:
                raise
            except Exception as err:  # a worker that cannot import rotor_rig or write to DIR, a lost worker
                raise ClusterError(f"a dataset run failed on the Dask cluster at {address}: "
                                   f"{type(err).__name__}: {one_line(err)}") from None
    return f"dask {address} ({n_threads} worker threads)"


def _write_index(out: Path, docs: dict[int, dict], spec: Any) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ..dataset import index_rows

    cols = index_rows(list(docs.items()), spec)
    tmp = out / (INDEX + ".partial")
    pq.write_table(pa.table(cols), tmp)
    tmp.replace(out / INDEX)
