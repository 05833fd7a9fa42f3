"""Write one run of a dataset (`rotor_rig.dataset`) as a rig bag: the task a local worker process or a Dask
worker runs.

The run is drawn from the dataset's spec and its index alone (`rotor_rig.dataset.draw_scenario`) and
written by `nodes.scenario_writer.write_scenario`, so its bag is the one the scenario writer would write
for that scenario, byte for byte, wherever it runs. It goes to ``ROOT/runs/<run id>.partial/`` first and is
renamed to ``ROOT/runs/<run id>/`` once its ``scenario.json`` is written: a run directory that exists is
complete, and a rerun of the dataset skips it.
"""

from __future__ import annotations

import json
import shutil
import signal
from pathlib import Path
from typing import Any

from nodes.scenario_writer import write_scenario
from nodes.supervisor import set_pdeathsig
from rotor_rig.dataset import DatasetSpec, draw_scenario, run_id

__all__ = ["write_run", "run_dir"]


def die_with_parent() -> None:
    """Initializer of a local worker process: end with the `rotor-rig dataset` that started it, however it
    ends (a killed parent's pool would otherwise finish its run first). Its run stays ``.partial``."""
    set_pdeathsig(signal.SIGTERM)


def run_dir(root: str | Path, index: int) -> Path:
    return Path(root) / "runs" / run_id(index)


def write_run(root: str, spec_dict: dict[str, Any], index: int) -> tuple[int, dict[str, Any]]:
    """Simulate and write run ``index`` under ``root``; returns (index, its scenario.json document)."""
    spec = DatasetSpec.from_dict(spec_dict)
    final = run_dir(root, index)
    partial = final.with_name(final.name + ".partial")
    if partial.exists():  # a run cut short by a crash or Ctrl-C: start it again
        shutil.rmtree(partial)
    doc = write_scenario(draw_scenario(spec, index), partial)
    partial.rename(final)
    return index, doc


def read_run(root: str | Path, index: int) -> dict[str, Any]:
    """The scenario.json document of a complete run."""
    return json.loads((run_dir(root, index) / "scenario.json").read_text(encoding="utf-8"))
