"""`rotor_rig.dataset`: runs drawn from (seed, index) alone, faults mixes, and `rotor-rig dataset`'s input
checks (each one line, exit 2, before any work)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rotor_rig import cli
from rotor_rig.dataset import KINDS, DatasetSpec, FaultsMix, draw_run, draw_scenario
from rotor_rig.errors import ConfigError


def test_a_run_is_a_function_of_seed_and_index() -> None:
    spec = DatasetSpec(50, 7, FaultsMix.default())
    runs = [draw_scenario(spec, i) for i in range(50)]
    assert runs == [draw_scenario(spec, i) for i in range(50)]  # again, in another order of calls
    assert draw_scenario(spec, 3) == draw_scenario(DatasetSpec(4, 7, FaultsMix.default()), 3)  # not on n
    other = [draw_scenario(DatasetSpec(50, 8, FaultsMix.default()), i) for i in range(50)]
    assert all(a != b for a, b in zip(runs, other, strict=True))
    assert len({r.seed for r in runs}) == 50  # each run its own noise


def test_every_drawn_run_is_valid_and_the_mix_decides_the_kinds() -> None:
    spec = DatasetSpec(200, 1, FaultsMix.default())
    kinds = []
    for i in range(200):
        kind, sc = draw_run(spec, i)
        assert sc == draw_scenario(spec, i)
        sc.fault_schedule()  # every fault entry within its key's range, on this run's machine
        prof = sc.speed_profile()
        assert prof.duration_s == pytest.approx(spec.duration_s)
        kinds.append(kind)
        if kinds[-1] == "none":
            assert sc.faults == ""
        else:
            onset = float(sc.faults.split(":", 1)[0])
            assert spec.duration_s / 3 <= onset <= 0.6 * spec.duration_s
    assert set(kinds) == set(KINDS)  # 200 draws of six equally likely kinds
    only = DatasetSpec(30, 1, FaultsMix.from_mapping({"crack": 1, "preload": 0}))
    assert {draw_run(only, i)[0] for i in range(30)} == {"crack"}


@pytest.mark.parametrize(("mix", "names"), [
    ({"bearing_wear": 1}, "--faults-mix kind"),
    ({"crack": -1}, "--faults-mix weight of crack"),
    ({"crack": "a lot"}, "--faults-mix weight of crack"),
    ({"crack": float("nan")}, "--faults-mix weight of crack"),
    ({"crack": 0, "rub": 0}, "--faults-mix weights"),
    ([1, 2], "--faults-mix"),
    ({}, "--faults-mix"),
])
def test_a_bad_faults_mix_names_the_entry(mix, names: str) -> None:
    with pytest.raises(ConfigError) as err:
        FaultsMix.from_mapping(mix)
    assert str(err.value).startswith(names)


@pytest.mark.parametrize(("args", "names"), [
    (["--n", "0"], "--n"),
    (["--n", "1000000"], "--n"),
    (["--seed", "-1"], "--seed"),
    (["--duration-s", "1"], "--duration-s"),
    (["--duration-s", "nan"], "--duration-s"),
    (["--faults-mix", "MISSING"], "--faults-mix"),
    (["--faults-mix", "BADJSON"], "--faults-mix"),
    (["--faults-mix", "BADKIND"], "--faults-mix kind"),
    (["--workers", "0"], "--workers"),
    (["--scheduler", "localhost"], "--scheduler"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys, args: list[str], names: str) -> None:
    (tmp_path / "BADJSON").write_text("{crack: 1")
    (tmp_path / "BADKIND").write_text(json.dumps({"bearing_wear": 1}))
    args = [str(tmp_path / a) if a in ("MISSING", "BADJSON", "BADKIND") else a for a in args]
    base = {"--n": "2", "--seed": "1"}
    for flag in list(base):
        if flag in args:
            del base[flag]
    argv = ["dataset", *[x for kv in base.items() for x in kv], "--out", str(tmp_path / "ds"), *args]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0] and "Traceback" not in err[0], err
    assert not (tmp_path / "ds").exists()  # refused before anything was written


def test_another_dataset_in_the_same_directory_is_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "ds"
    out.mkdir()
    gen = DatasetSpec(2, 1, FaultsMix.default()).to_dict()
    (out / "dataset.json").write_text(json.dumps({"generator": gen}))
    assert cli.main(["dataset", "--n", "2", "--seed", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "seed 1" in err
