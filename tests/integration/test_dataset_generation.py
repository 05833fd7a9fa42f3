"""`rotor-rig dataset` end to end: bags an independent reader decodes, the index, resuming, scoring, and the
same bags byte for byte from local worker processes and from a real Dask cluster (`cluster`, conftest.py)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyarrow.parquet as pq

from rotor_rig import cli

SHORT = ["--duration-s", "3"]


def _generate(capsys, out: Path, *extra: str, n: int = 2, seed: int = 5) -> dict:
    argv = ["dataset", "--n", str(n), "--seed", str(seed), "--out", str(out), *SHORT, "--json", *extra]
    assert cli.main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _bags(out: Path) -> dict[str, bytes]:
    return {p.parent.parent.name: p.read_bytes() for p in sorted(out.glob("runs/*/bag/*.mcap"))}


def test_local_dataset_index_resume_and_score(tmp_path: Path, capsys) -> None:
    from rosbags.highlevel import AnyReader

    out = tmp_path / "ds"
    s = _generate(capsys, out, "--workers", "1")
    assert (s["written"], s["skipped"]) == (2, 0)
    rows = pq.read_table(out / "index.parquet").to_pylist()
    assert [r["run_id"] for r in rows] == ["run_00000", "run_00001"]
    for r in rows:
        assert (out / r["bag_path"]).is_dir() and (out / r["scenario_path"]).is_file()
        doc = json.loads((out / r["scenario_path"]).read_text())
        assert r["conditions"] == doc["truth"]["conditions"]
        for label in json.loads(r["labels"]):
            assert label["condition"] in r["conditions"] or label["condition"] == "full_annular"
            assert 0 <= label["onset_s"] <= label["clear_s"] <= r["duration_s"]
        with AnyReader([out / r["bag_path"]]) as reader:  # an independent reader decodes every run
            probes = [c for c in reader.connections if c.topic == "/rig/probes"]
            assert sum(1 for _ in reader.messages(connections=probes)) == 300  # 3 s of 10-ms blocks
    meta = json.loads((out / "dataset.json").read_text())
    assert meta["generator"]["seed"] == 5 and meta["generator"]["n"] == 2
    first = _bags(out)

    # A rerun writes nothing; a run cut short (left as .partial) and a larger n are written.
    assert _generate(capsys, out, "--workers", "1")["written"] == 0
    shutil.move(out / "runs" / "run_00001", out / "runs" / "run_00001.partial")
    s = _generate(capsys, out, "--workers", "1", n=3)
    assert (s["written"], s["skipped"]) == (2, 1)
    again = _bags(out)
    assert again["run_00001"] == first["run_00001"]  # made again from (seed, index) alone, byte for byte
    assert len(pq.read_table(out / "index.parquet")) == 3

    assert cli.main(["score", str(out), "--json"]) == 0
    scored = json.loads(capsys.readouterr().out)
    assert [r["scenario"] for r in scored["runs"]] == ["run_00000", "run_00001", "run_00002"]


def test_dask_cluster_writes_the_same_bags(cluster: str, tmp_path: Path, capsys) -> None:
    s = _generate(capsys, tmp_path / "dask", "--scheduler", cluster, seed=9)
    assert s["where"].startswith(f"dask {cluster}") and s["written"] == 2
    _generate(capsys, tmp_path / "local", "--workers", "1", seed=9)
    remote, local = _bags(tmp_path / "dask"), _bags(tmp_path / "local")
    assert remote.keys() == local.keys() == {"run_00000", "run_00001"}
    assert remote == local
