"""The sweep library: specification checks, task planning, continuation, divergence, files and figures.

Independent references: the contract of the sweep (MODEL.md §12.1: per value a transient, then one
Poincaré point per revolution at the keyphasor phase), arithmetic (the inclusive range), determinism (a
continuation chain's first value is a fixed start; a value's numbers do not depend on which process ran
it) and the physics of the rotor away from any jump (below the first critical speed the response is a
single period-1 orbit, so both continuation directions and a fresh start settle on it).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from rotor_rig.classify import Classification
from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.sweep_io import load_sweep, save_sweep
from rotor_rig.sweep_plots import nearest, plot_bifurcation, plot_state
from rotor_rig.sweep_runner import check_scheduler_address, plan_tasks, run_sweep, run_task
from rotor_rig.sweeps import (
    MIN_RECORDED_REVS,
    SweepResult,
    SweepSpec,
    _lyapunov_decides,
    run_value,
    values_of,
)

# Short runs: the 2-core CI machine runs the whole suite. 40 transient revolutions leave a few per cent of
# the start-up transient below the first critical speed, enough for the agreement tests' 10 % bounds.
SHORT = {"transient_revs": 40, "recorded_revs": MIN_RECORDED_REVS, "chaos_revs": MIN_RECORDED_REVS,
         "lyapunov": "never"}
DIVERGING = ["bearing.eps_max=0.5", "bearing.bushing=false"]  # the film cannot carry the rotor


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def both_ways(cfg) -> SweepResult:
    """Continuation up and down over 2000–2400 rpm (below the first critical: one period-1 orbit)."""
    spec = SweepSpec.from_range("speed", 2000.0, 2400.0, 200.0, **SHORT)
    return run_sweep(cfg, spec, workers=1)


def _no_nan_json(text: str) -> object:
    def reject(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=reject)


# ----------------------------------------------------------------------------------------------------------
# Specification


@pytest.mark.parametrize(("kwargs", "flag"), [
    ({"kind": "torque"}, "sweep"),
    ({"values": ()}, "--start/--stop/--step"),
    ({"values": (1000.0, float("nan"))}, "--start/--stop/--step"),
    ({"values": (2000.0, 1000.0)}, "--start/--stop/--step"),
    ({"values": (-100.0, 1000.0)}, "--start"),
    ({"speed_rpm": 0.0}, "--speed-rpm"),
    ({"initial": "random"}, "--initial"),
    ({"directions": ("sideways",)}, "--direction"),
    ({"directions": ()}, "--direction"),
    ({"transient_revs": -1}, "--transient-revs"),
    ({"recorded_revs": MIN_RECORDED_REVS - 1}, "--recorded-revs"),
    ({"chaos_revs": 40, "recorded_revs": 64}, "--chaos-revs"),
    ({"lyapunov": "sometimes"}, "--lyapunov"),
    ({"rtol": 0.0}, "--rtol"),
    ({"rtol": 0.5}, "--rtol"),
])
def test_spec_rejects_bad_settings_naming_the_flag(kwargs: dict, flag: str) -> None:
    base = {"kind": "speed", "values": (1000.0, 2000.0)}
    with pytest.raises(ConfigError) as info:
        SweepSpec(**{**base, **kwargs})
    assert info.value.key == flag
    assert str(info.value).startswith(f"{flag} = ")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("args", "flag"), [
    ((1000.0, 2000.0, 0.0), "--step"),
    ((1000.0, 2000.0, -10.0), "--step"),
    ((2000.0, 1000.0, 10.0), "--stop"),
    ((float("nan"), 2000.0, 10.0), "--start"),
    ((1000.0, float("inf"), 10.0), "--stop"),
    ((0.0, 1e9, 1.0), "--step"),  # 10^9 values
])
def test_from_range_rejects_bad_ranges(args: tuple, flag: str) -> None:
    with pytest.raises(ConfigError) as info:
        SweepSpec.from_range("speed", *args)
    assert info.value.key == flag


def test_from_range_includes_the_end() -> None:
    paper = SweepSpec.from_range("speed", 1000.0, 8000.0, 20.0)
    assert len(paper.values) == 351
    assert paper.values[0] == 1000.0 and paper.values[-1] == 8000.0
    assert np.allclose(np.diff(paper.values), 20.0)
    # Steps that are not exact in binary still reach the end: 0.5–1.5 mm in 0.005 mm is 201 values.
    ecc = SweepSpec.from_range("eccentricity", 0.5e-3, 1.5e-3, 0.005e-3)
    assert len(ecc.values) == 201 and math.isclose(ecc.values[-1], 1.5e-3, rel_tol=1e-12)
    # A step that does not divide the range stops at the last value below the end.
    assert SweepSpec.from_range("gap", 0.0, 1.0, 0.3).values == pytest.approx((0.0, 0.3, 0.6, 0.9))
    assert SweepSpec.from_range("speed", 3000.0, 3000.0, 100.0).values == (3000.0,)


def test_scheduler_address_is_checked() -> None:
    assert check_scheduler_address("tcp://127.0.0.1:8786") == ("127.0.0.1", 8786)
    assert check_scheduler_address("tcp://[::1]:8786") == ("::1", 8786)
    for bad in ("foo", "127.0.0.1:8786", "tcp://127.0.0.1", "tcp://:8786", "tcp://host:0", "tcp://host:x"):
        with pytest.raises(ConfigError) as info:
            check_scheduler_address(bad)
        assert info.value.key == "--scheduler"


# ----------------------------------------------------------------------------------------------------------
# Tasks


def test_plan_tasks_continuation_is_one_chain_per_direction() -> None:
    values = (1000.0, 1100.0, 1200.0, 1300.0)
    tasks = plan_tasks(SweepSpec("speed", values), n_workers=8)
    assert [(t.direction, t.chain) for t in tasks] == [("up", True), ("down", True)]
    assert tasks[0].values == values and tasks[1].values == values[::-1]
    (only,) = plan_tasks(SweepSpec("speed", values, directions=("down",)), n_workers=2)
    assert only.direction == "down" and only.values == values[::-1]


@pytest.mark.parametrize(("n_values", "n_workers"), [(1, 2), (10, 1), (10, 2), (10, 3), (351, 2)])
def test_plan_tasks_fixed_batches_cover_every_value_once(n_values: int, n_workers: int) -> None:
    values = tuple(1000.0 + 20.0 * np.arange(n_values))
    tasks = plan_tasks(SweepSpec("speed", values, initial="fixed"), n_workers)
    assert len(tasks) == min(n_values, 4 * n_workers)
    assert all(t.direction == "fixed" and not t.chain and t.values for t in tasks)
    assert sorted(v for t in tasks for v in t.values) == list(values)
    sizes = [len(t.values) for t in tasks]
    assert max(sizes) - min(sizes) <= 1


def test_plan_tasks_needs_a_worker() -> None:
    with pytest.raises(ConfigError, match="--workers"):
        plan_tasks(SweepSpec("speed", (1000.0,)), 0)


# ----------------------------------------------------------------------------------------------------------
# One value, continuation


def test_run_value_records_one_poincare_point_per_revolution(cfg) -> None:
    # 70 rather than 64 recorded revolutions: a window whose ends fall between chunk boundaries.
    spec = SweepSpec("speed", (3000.0,), transient_revs=30, recorded_revs=70, chaos_revs=70, lyapunov="never")
    res, end = run_value(cfg, spec, 3000.0, "fixed")
    assert res.poincare.shape == (70, 2)
    assert res.orbit.shape == (20 * 64, 2)
    assert res.orders[0] == 0.0 and res.orders[-1] == pytest.approx(5.0)
    assert res.amplitude.shape == res.orders.shape
    assert res.diverged is None and res.classification["motion"] != "diverged"
    z, phase = end
    assert z.shape == (2 * 16,) and np.all(np.isfinite(z)) and 0.0 <= phase < 2 * np.pi
    # From a fixed start (φ = 0 at t = 0) every 64th output sample is at φ = 2πk: the last 20 section points
    # are the orbit (the last 20 revolutions) sampled once per revolution, in order, nothing missed.
    assert np.allclose(res.poincare[-20:], res.orbit[::64], rtol=0, atol=1e-9 * np.abs(res.orbit).max())


def _chain_second_value(cfg, spec, values):
    _, end = run_value(cfg, spec, values[0], "up")
    return run_value(cfg, spec, values[1], "up", start=end)[0]


def _spawned(fn, *args):
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        return pool.submit(fn, *args).result()


def test_continuation_hands_the_state_forward(cfg) -> None:
    values = (2000.0, 2200.0)
    cont = run_sweep(cfg, SweepSpec("speed", values, directions=("up",), **SHORT), workers=1)
    fixed = run_sweep(cfg, SweepSpec("speed", values, initial="fixed", **SHORT), workers=1)
    # The chain's first value starts from the static equilibrium: the very same run as a fixed start.
    assert np.array_equal(cont.points[0].poincare, fixed.points[0].poincare)
    assert cont.points[0].classification == fixed.points[0].classification
    # The second starts from the first's end, so it is a different run ...
    assert not np.array_equal(cont.points[1].poincare, fixed.points[1].poincare)
    # ... exactly the run that `run_value` makes from that end state, in a fresh process like the sweep's
    # (inside this long-lived test process a run has differed from a spawned one in the last bits) ...
    again = _spawned(_chain_second_value, cfg, cont.spec, values)
    assert np.array_equal(again.poincare, cont.points[1].poincare)
    # ... which settles on the same orbit as the fresh start (one period-1 orbit below the critical).
    size = np.ptp(fixed.points[1].orbit, axis=0).max()
    gap = np.abs(cont.points[1].poincare.mean(axis=0) - fixed.points[1].poincare.mean(axis=0)).max()
    assert gap < 0.1 * size


def test_up_and_down_agree_away_from_hysteresis(both_ways: SweepResult) -> None:
    up, down = values_of(both_ways.points, "up"), values_of(both_ways.points, "down")
    assert [p.value for p in up] == [p.value for p in down] == [2000.0, 2200.0, 2400.0]
    assert [p.value for p in both_ways.points] == [2000.0, 2200.0, 2400.0, 2400.0, 2200.0, 2000.0]
    # Exactly one point per recorded revolution, also along a chain, whose recorded windows start just
    # before a keyphasor instant rather than on one.
    assert all(len(p.poincare) == MIN_RECORDED_REVS for p in both_ways.points)
    for p, q in zip(up, down, strict=True):
        size = np.ptp(p.orbit, axis=0).max()
        assert size > 1e-6
        assert np.abs(p.poincare.mean(axis=0) - q.poincare.mean(axis=0)).max() < 0.1 * size
        assert p.max_radius_m == pytest.approx(q.max_radius_m, rel=0.1)
    summary = both_ways.summary()
    assert summary["values"] == 3 and summary["runs"] == 6
    assert sum(summary["classes"].values()) == 6


def test_diverging_value_is_reported_and_saved_without_nan(cfg, tmp_path: Path) -> None:
    bad = load_config(overrides=DIVERGING)
    spec = SweepSpec("speed", (5200.0, 5400.0), directions=("up",), **SHORT)
    res, end = run_value(bad, spec, 5200.0, "up")
    assert end is None  # breaks the chain: the next value restarts from its equilibrium
    assert res.diverged and "diverged" in res.diverged
    assert res.classification["motion"] == "diverged" and res.classification["rub"] is False
    assert res.poincare.shape == (0, 2) and res.orbit.shape == (0, 2)
    sweep = run_sweep(bad, spec, workers=1)
    assert [p.diverged is not None for p in sweep.points] == [True, True]
    assert sweep.summary()["diverged"] == 2
    npz, js = save_sweep(sweep, tmp_path)
    with np.load(npz, allow_pickle=False) as z:
        for name in z.files:
            if z[name].dtype.kind == "f":
                assert np.all(np.isfinite(z[name])), name
        assert z["diverged"].tolist() == [True, True]
    meta = _no_nan_json(js.read_text())
    assert [r["diverged"] is not None for r in meta["runs"]] == [True, True]
    back = load_sweep(tmp_path)
    assert all(math.isnan(p.max_radius_m) for p in back.points)
    plot_bifurcation(tmp_path / "bifurcation.png", sweep)  # nothing to draw but the markers
    assert (tmp_path / "bifurcation.png").stat().st_size > 5_000


def test_rub_flag_measures_from_an_offset_stator() -> None:
    # Stator centre 0.25 mm below the axis: the 0.32 mm orbit at 5200 rpm stays inside δ = 0.45 mm about the
    # axis, yet reaches about 0.57 mm from the stator centre, so it is in contact on part of each revolution.
    # Judged by the radius about the axis this would be "no rub" with a contact share above zero.
    off = load_config(overrides=["stator.offset_y=-0.25e-3"])
    spec = SweepSpec("gap", (0.45e-3,), initial="fixed", **SHORT)
    res, _ = run_value(off, spec, 0.45e-3, "fixed")
    assert res.max_radius_m < 0.45e-3  # still the radius about the axis
    assert 0.2 < res.contact_fraction < 0.5
    assert res.classification["rub"] is True and res.classification["rub_kind"] == "local"


def test_lyapunov_runs_only_where_its_vote_decides(cfg) -> None:
    def cls(period: int | None, zero_one: bool | None, geometry: bool | None) -> Classification:
        votes = {"zero_one": zero_one, "geometry": geometry, "lyapunov": None, "spectrum": None}
        return Classification("x", period, None, None, None, None, None, votes, False, "none", 0.0)

    assert not _lyapunov_decides(cls(1, None, None))
    assert not _lyapunov_decides(cls(None, False, False))  # λ1 alone cannot make two chaos votes
    assert _lyapunov_decides(cls(None, True, False))
    assert _lyapunov_decides(cls(None, None, True))
    assert not _lyapunov_decides(cls(None, True, True))  # chaotic whatever λ1 says
    spec = SweepSpec("speed", (3000.0,), **{**SHORT, "lyapunov": "always"}, lyapunov_revs=5)
    res, _ = run_value(cfg, spec, 3000.0, "fixed")
    assert math.isfinite(res.classification["lyapunov"])
    never, _ = run_value(cfg, replace(spec, lyapunov="never"), 3000.0, "fixed")
    assert never.classification["lyapunov"] is None


# ----------------------------------------------------------------------------------------------------------
# Files and figures


def test_save_load_round_trip(both_ways: SweepResult, tmp_path: Path) -> None:
    npz, js = save_sweep(both_ways, tmp_path / "out")
    assert npz.name == "sweep.npz" and js.name == "sweep.json"
    back = load_sweep(npz)
    assert back.same_runs(both_ways)
    assert back.spec == both_ways.spec
    assert back.config == both_ways.config
    assert back.scheduler == both_ways.scheduler and back.provenance == both_ways.provenance
    for p, q in zip(back.points, both_ways.points, strict=True):
        assert (p.max_radius_m, p.contact_fraction) == (q.max_radius_m, q.contact_fraction)
        assert p.wall_s == q.wall_s
        assert p.max_eccentricity_ratio == q.max_eccentricity_ratio
    with np.load(npz, allow_pickle=False) as z:
        assert {"values", "direction", "motion", "poincare_xy", "poincare_offsets", "orders", "amplitude",
                "orbit", "meta_json"} <= set(z.files)
        for name in z.files:
            assert z[name].dtype != object, name
            if z[name].dtype.kind == "f":
                assert np.all(np.isfinite(z[name])), name
        meta = _no_nan_json(str(z["meta_json"]))
    # Self-describing: what was swept, how each value started, and with what.
    assert meta["format"] == "rotor_rig.sweep/1"
    assert meta["spec"] == json.loads(json.dumps(asdict(both_ways.spec)))
    assert meta["spec"]["initial"] == "continuation" and meta["spec"]["directions"] == ["up", "down"]
    assert meta["config"]["rub"]["clearance"] == both_ways.config["rub"]["clearance"]
    assert _no_nan_json(js.read_text()) == meta


def _assert_png(path: Path) -> None:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = imread(path)
    assert img.shape[0] >= 300 and img.shape[1] >= 300
    assert float(np.std(img[..., :3])) > 0.02  # not a blank canvas
    assert path.stat().st_size > 10_000


def test_figures_are_written(both_ways: SweepResult, cfg, tmp_path: Path) -> None:
    _assert_png(plot_bifurcation(tmp_path / "bif.png", both_ways))
    p = nearest(both_ways.points, 2210.0, "down")
    assert (p.value, p.direction) == (2200.0, "down")
    _assert_png(plot_state(tmp_path / "state.png", p, cfg.rub.clearance, title="2200 rpm"))
    _assert_png(plot_state(tmp_path / "offset.png", p, cfg.rub.clearance, title="2200 rpm",
                           center=(0.0, -0.25e-3)))


# ----------------------------------------------------------------------------------------------------------
# Scheduling


def test_results_do_not_depend_on_the_number_of_processes(cfg, both_ways: SweepResult) -> None:
    ticks: list[tuple[int, int]] = []
    two = run_sweep(cfg, both_ways.spec, workers=2, progress=lambda d, t: ticks.append((d, t)))
    assert two.scheduler == "local (2 processes)" and both_ways.scheduler == "local (1 process)"
    assert two.same_runs(both_ways)
    assert ticks[-1] == (6, 6) and [d for d, _ in ticks] == sorted(d for d, _ in ticks)
    # Fixed starts are split into interleaved batches, and come back sorted by value.
    fixed = replace(both_ways.spec, initial="fixed")
    one = run_sweep(cfg, fixed, workers=1)
    assert run_sweep(cfg, fixed, workers=2).same_runs(one)
    assert [p.value for p in one.points] == [2000.0, 2200.0, 2400.0]
    assert all(p.direction == "fixed" for p in one.points)
    # A fixed start is the first value of the upward chain.
    assert np.array_equal(one.points[0].poincare, both_ways.points[0].poincare)


def test_run_task_reports_each_value(cfg, both_ways: SweepResult) -> None:
    from rotor_rig.config import config_to_dict

    (task, _) = plan_tasks(both_ways.spec, 1)
    seen: list[float] = []
    out = run_task(config_to_dict(cfg), both_ways.spec, task, lambda r: seen.append(r.value))
    assert seen == [p.value for p in out] == list(task.values)


def test_same_runs_sees_a_changed_section(both_ways: SweepResult) -> None:
    import copy

    other = copy.deepcopy(both_ways)
    assert other.same_runs(both_ways)
    other.points[3].poincare = other.points[3].poincare + 1e-15
    assert not other.same_runs(both_ways)
    shorter = SweepResult(both_ways.spec, both_ways.config, both_ways.points[:-1], 0.0, "x")
    assert not shorter.same_runs(both_ways)
