"""Sweep results on disk: one self-describing ``sweep.npz`` plus a readable ``sweep.json``.

The npz holds the numbers (no pickled objects, so ``np.load(allow_pickle=False)`` reads it); its
``meta_json`` entry and the JSON file hold the sweep specification, the configuration, the provenance
(rotor_rig version, seed, time) and each run's classification. Ragged Poincaré sections are stored
concatenated with offsets: run i owns ``poincare_xy[poincare_offsets[i]:poincare_offsets[i + 1]]``.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .sweeps import PointResult, SweepResult, SweepSpec


def _meta(result: SweepResult) -> dict:
    return {
        "format": "rotor_rig.sweep/1",
        "spec": asdict(result.spec),
        "summary": result.summary(),
        "scheduler": result.scheduler,
        "provenance": result.provenance,
        "config": result.config,
        "runs": [{"value": p.value, "direction": p.direction, "classification": p.classification,
                  "max_radius_m": _finite_or_none(p.max_radius_m), "contact_fraction":
                  _finite_or_none(p.contact_fraction), "max_eccentricity_ratio":
                  [_finite_or_none(e) for e in p.max_eccentricity_ratio], "diverged": p.diverged,
                  "wall_s": p.wall_s} for p in result.points],
    }


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def save_sweep(result: SweepResult, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``sweep.npz`` and ``sweep.json`` into ``out_dir`` (created); return both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pts = result.points
    offsets = np.cumsum([0] + [len(p.poincare) for p in pts])
    n_orbit = max((len(p.orbit) for p in pts), default=0)
    orbit = np.zeros((len(pts), n_orbit, 2))
    orbit_len = np.zeros(len(pts), dtype=np.int64)
    for i, p in enumerate(pts):
        orbit[i, :len(p.orbit)] = p.orbit
        orbit_len[i] = len(p.orbit)
    meta = _meta(result)
    arrays = {
        "values": np.array([p.value for p in pts]),
        "direction": np.array([p.direction for p in pts]),
        "motion": np.array([p.classification["motion"] for p in pts]),
        "period": np.array([p.classification.get("period") or 0 for p in pts], dtype=np.int64),
        "rub": np.array([bool(p.classification.get("rub")) for p in pts]),
        "diverged": np.array([p.diverged is not None for p in pts]),
        "poincare_xy": np.concatenate([p.poincare for p in pts]) if pts else np.zeros((0, 2)),
        "poincare_offsets": offsets.astype(np.int64),
        "orders": pts[0].orders if pts else np.zeros(0),
        "amplitude": np.stack([p.amplitude for p in pts]) if pts else np.zeros((0, 0)),
        "orbit": orbit,
        "orbit_length": orbit_len,
        # Diverged runs have no radius: 0 here, null in meta_json, flagged in "diverged".
        "max_radius_m": np.array([p.max_radius_m if np.isfinite(p.max_radius_m) else 0.0 for p in pts]),
        "contact_fraction": np.array([p.contact_fraction if np.isfinite(p.contact_fraction) else 0.0
                                      for p in pts]),
        "meta_json": np.array(json.dumps(meta)),
    }
    npz = out / "sweep.npz"
    tmp = out / "sweep.npz.tmp.npz"
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, npz)
    js = out / "sweep.json"
    js.write_text(json.dumps(meta, indent=1))
    return npz, js


def load_sweep(path: str | Path) -> SweepResult:
    """Read a ``sweep.npz`` (or the directory holding it) back into a `SweepResult`."""
    p = Path(path)
    if p.is_dir():
        p = p / "sweep.npz"
    with np.load(p, allow_pickle=False) as z:
        meta = json.loads(str(z["meta_json"]))
        offsets = z["poincare_offsets"]
        points = []
        for i, run in enumerate(meta["runs"]):
            points.append(PointResult(
                value=float(z["values"][i]), direction=str(z["direction"][i]),
                poincare=z["poincare_xy"][offsets[i]:offsets[i + 1]].copy(), orders=z["orders"].copy(),
                amplitude=z["amplitude"][i].copy(), orbit=z["orbit"][i, :z["orbit_length"][i]].copy(),
                classification=run["classification"],
                max_radius_m=np.nan if run["max_radius_m"] is None else run["max_radius_m"],
                contact_fraction=np.nan if run["contact_fraction"] is None else run["contact_fraction"],
                max_eccentricity_ratio=tuple(np.nan if e is None else e
                                             for e in run["max_eccentricity_ratio"]),
                wall_s=run["wall_s"], diverged=run["diverged"]))
    spec = meta["spec"]
    spec["values"] = tuple(spec["values"])
    spec["directions"] = tuple(spec["directions"])
    return SweepResult(SweepSpec(**spec), meta["config"], points, meta["summary"]["wall_s"],
                       meta["scheduler"], meta["provenance"])
