"""Tests of the paper reproduction (rotor_rig.reproduce, ``rotor-rig reproduce``): the matching rules on
synthetic runs, and a tiny end-to-end reproduction whose README must hold every row and a consistent count.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from rotor_rig import cli
from rotor_rig.config import config_to_dict, list_presets, load_config, preset_path
from rotor_rig.reproduce import (
    CLAIMS,
    STUDIES,
    Claim,
    ReproductionSettings,
    evaluate,
    motion,
    reproduce,
    rub,
    study_values,
)
from rotor_rig.sweeps import PointResult, SweepResult, SweepSpec

N_REVS = 64


def _run(value: float, motion_: str, *, rub_kind: str = "none", lines: dict[float, float] | None = None,
         r_max: float = 3e-4, contact: float = 0.0, direction: str = "up") -> PointResult:
    """A synthetic run: a spectrum with Hann-shaped peaks at the given orders (amplitudes in m)."""
    orders = np.arange(5 * N_REVS + 1) / N_REVS
    amp = np.zeros_like(orders)
    for order, a in (lines or {1.0: 3e-4}).items():
        k = int(round(order * N_REVS))
        amp[k] += a
        amp[k - 1] += a / 2  # Hann leakage into the neighbours keeps the peak a strict maximum
        amp[k + 1] += a / 2
    cls = {"motion": motion_, "period": None, "rub": rub_kind != "none", "rub_kind": rub_kind}
    return PointResult(value, direction, np.zeros((64, 2)), orders, amp, np.zeros((0, 2)), cls, r_max,
                       contact, (0.5, 0.5), 0.0)


def _result(kind: str, points: list[PointResult]) -> SweepResult:
    spec = SweepSpec(kind=kind, values=tuple(sorted({p.value for p in points})))
    return SweepResult(spec, {}, points, 0.0, "test")


def _claim(setting: str) -> Claim:
    return next(c for c in CLAIMS if c.setting == setting)


def test_point_rules_motion_rub_and_lines() -> None:
    claim = _claim("5200 rpm (Fig. 10)")
    good = _run(5200.0, "period-2", rub_kind="local", lines={1.0: 3e-4, 0.5: 5e-5})
    no_half = _run(5200.0, "period-2", rub_kind="local", lines={1.0: 3e-4, 2.0: 5e-5})
    full = _run(5200.0, "period-2", rub_kind="full annular", lines={1.0: 3e-4, 0.5: 5e-5})
    for run, expected in ((good, True), (no_half, False), (full, False)):
        (v,) = evaluate({"speed": _result("speed", [run])}, claims=[claim])
        assert v.reproduced is expected, v.reason
    (v,) = evaluate({"speed": _result("speed", [no_half])}, claims=[claim])
    assert "0.5X" in v.reason


def test_one_x_only_allows_harmonics_but_not_fractional_lines() -> None:
    claim = _claim("2000 rpm (Fig. 7)")
    harmonic = _run(2000.0, "period-1", lines={1.0: 6e-5, 2.0: 3e-5, 3.0: 1e-5})
    sub = _run(2000.0, "period-1", lines={1.0: 6e-5, 0.45: 1e-5})
    assert evaluate({"speed": _result("speed", [harmonic])}, claims=[claim])[0].reproduced
    assert not evaluate({"speed": _result("speed", [sub])}, claims=[claim])[0].reproduced


def test_region_fraction_majority_and_needs_one() -> None:
    p1 = Claim("speed", "r", "P1", "region", region=(1000.0, 1900.0), rules=(motion("period-1"),))
    pts = [_run(1000.0 + 100 * i, "period-1") for i in range(10)]
    assert evaluate({"speed": _result("speed", pts)}, claims=[p1])[0].reproduced
    pts[3] = _run(1300.0, "quasi-periodic")
    pts[4] = _run(1400.0, "quasi-periodic")  # 80 % < 90 %
    assert not evaluate({"speed": _result("speed", pts)}, claims=[p1])[0].reproduced
    mostly = Claim("speed", "r", "mostly chaos", "region", region=(1000.0, 1300.0),
                   rules=(motion("chaotic"),), majority=True, needs_one=(motion("periodic"),))
    all_chaos = [_run(1000.0 + 100 * i, "chaotic") for i in range(4)]
    assert not evaluate({"speed": _result("speed", all_chaos)}, claims=[mostly])[0].reproduced
    all_chaos[0] = _run(1000.0, "period-3")
    assert evaluate({"speed": _result("speed", all_chaos)}, claims=[mostly])[0].reproduced


def test_judged_on_the_increasing_sweep_and_the_other_direction_is_reported() -> None:
    claim = Claim("gap", "δ", "P1, no rub", value=1e-3, rules=(motion("period-1"), rub("none")))
    pts = [_run(1e-3, "chaotic", rub_kind="local"), _run(1e-3, "period-1", direction="down")]
    (v,) = evaluate({"gap": _result("gap", pts)}, claims=[claim])
    assert not v.reproduced and "down sweep matches" in v.reason


def test_critical_and_onset_locations() -> None:
    crit = _claim("first critical")
    pts = [_run(s, "period-1", r_max=(1.0 if s == 3500.0 else 0.2) * 1e-3) for s in (3000.0, 3500.0, 4000.0)]
    assert evaluate({"speed": _result("speed", pts)}, claims=[crit])[0].reproduced  # +2.3 %
    pts[1] = _run(3500.0, "period-1", r_max=1e-4)
    pts[2] = _run(4000.0, "period-1", r_max=2e-3)
    assert not evaluate({"speed": _result("speed", pts)}, claims=[crit])[0].reproduced  # +17 %
    onset = _claim("k_r = 9e6 (Fig. 25)")
    ks = [_run(k, "period-2" if k >= 1e7 else "period-1") for k in (8e6, 9e6, 1e7, 1.1e7)]
    assert evaluate({"stiffness": _result("stiffness", ks)}, claims=[onset])[0].reproduced


def test_study_values_hold_the_shown_values_exactly() -> None:
    for study in STUDIES:
        for step in (study.step, study.quick_step):
            vals = study_values(study, step)
            assert all(v in vals for v in study.show)
            assert list(vals) == sorted(vals) and len(set(vals)) == len(vals)
            assert vals[0] == pytest.approx(study.start) and vals[-1] == pytest.approx(study.stop)


def test_tiny_reproduction_writes_every_row(tmp_path: Path) -> None:
    # End points plus the shown values only, short runs and no Lyapunov exponent: seconds, not minutes.
    settings = ReproductionSettings(steps={s.kind: s.stop - s.start for s in STUDIES}, transient_revs=10,
                                    recorded_revs=32, chaos_revs=32, lyapunov="never", label="tiny")
    rep = reproduce(load_config(), tmp_path, settings, workers=1)
    text = (tmp_path / "README.md").read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if re.match(r"\| \d+ \|", line)]
    assert len(rows) == len(CLAIMS) == len(rep.verdicts)
    n_ok = sum("**reproduced**" in r for r in rows)
    assert sum("**differs**" in r for r in rows) == len(CLAIMS) - n_ok
    assert f"**Reproduced: {n_ok} of {len(CLAIMS)} rows.**" in text
    assert rep.counts["all"] == (n_ok, len(CLAIMS))
    data = json.loads((tmp_path / "rows.json").read_text())
    assert data["counts"]["all"] == {"reproduced": n_ok, "rows": len(CLAIMS)}
    assert sum(r["reproduced"] for r in data["rows"]) == n_ok
    for v in rep.verdicts:
        assert v.figure is not None and (tmp_path / v.figure).is_file()
    for study in STUDIES:
        assert (tmp_path / study.kind / "sweep.npz").is_file()
        assert (tmp_path / study.kind / "bifurcation.png").is_file()
    assert load_config(tmp_path / "config.toml") == load_config()


def test_cli_rejects_an_unknown_preset_and_preset_with_config(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["reproduce", "--out", str(tmp_path), "--preset", "no-such-preset"]) == 2
    assert "preset" in capsys.readouterr().err
    cfg = tmp_path / "c.toml"
    cfg.write_text("[rub]\nclearance = 0.5e-3\n")
    assert cli.main(["reproduce", "--out", str(tmp_path), "--preset", "nan2025", "--config", str(cfg)]) == 2
    assert "--preset" in capsys.readouterr().err


@pytest.mark.parametrize("name", [p for p in list_presets() if p != "nan2025"])
def test_tuned_presets_differ_from_nan2025_exactly_in_the_keys_marked_changed(name: str) -> None:
    text = preset_path(name).read_text(encoding="utf-8")
    assert text.startswith(f'# Preset "{name}"')
    marked, section = set(), ""
    for line in text.splitlines():
        if line.startswith("["):
            section = line.strip("[] ")
        elif "CHANGED" in line and "=" in line and not line.lstrip().startswith("#"):
            marked.add(f"{section}.{line.split('=')[0].strip()}")
    base, mine = config_to_dict(load_config()), config_to_dict(load_config(preset_path(name)))
    differ = {f"{s}.{k}" for s, keys in mine.items() for k, v in keys.items() if base[s][k] != v}
    assert differ and differ == marked
