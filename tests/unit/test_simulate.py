"""Tests of rotor_rig.simulate: the recorded window, the summary contract, errors and the .npz record."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import rotor_rig.simulate as simulate
from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.simulate import ARRAY_FIELDS, load_npz, run_constant_speed, save_npz
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile

CONTRACT_KEYS = {"max_disk2_radius_m", "contact_fraction", "max_eccentricity_ratio", "spectral_lines", "rtf",
                 "speed_rpm", "duration_s", "transient_revs", "poincare_points", "steps", "rejected_steps"}


@pytest.fixture(scope="module")
def reduced():
    return reduce_model(build_model(load_config()))


@pytest.fixture(scope="module")
def short_run(reduced):
    return run_constant_speed(reduced.model.config, 5200.0, 0.1, 10, fs_hz=10_000.0, reduced=reduced)


def test_recorded_window_follows_the_transient(short_run) -> None:
    r = short_run
    t_rev = 60.0 / 5200.0
    assert len(r.t_s) == 1000
    assert r.t_s[0] == pytest.approx(10 * t_rev, abs=1e-4)  # the transient is not recorded
    assert np.allclose(np.diff(r.t_s), 1e-4)
    assert np.allclose(r.speed_rad_s, 5200.0 * 2 * np.pi / 60)
    # Keyphasor instants come from the integrator's steps, not the sample grid: the first may lie up to one
    # sample period before the first sample.
    assert np.all((r.poincare_t_s > r.t_s[0] - 1e-4) & (r.poincare_t_s <= r.t_s[-1] + 1e-4))
    # Keyphasor instants are whole revolutions: φ = 2πk.
    k = r.poincare_t_s / t_rev
    assert np.allclose(k, np.round(k), atol=1e-9)
    assert r.bearing_x_m.shape == r.eccentricity_ratio.shape == (1000, 2)
    assert r.in_contact.dtype == bool


def test_arrays_are_read_only(short_run) -> None:
    for name in ARRAY_FIELDS:
        assert not getattr(short_run, name).flags.writeable, name
    with pytest.raises(dataclasses.FrozenInstanceError):
        short_run.t_s = np.zeros(3)  # type: ignore[misc]


def test_summary_contract(short_run) -> None:
    s = short_run.summary
    assert CONTRACT_KEYS <= set(s)
    json.dumps(s, allow_nan=False)  # plain JSON
    assert s["poincare_points"] == len(short_run.poincare_t_s)
    assert s["max_disk2_radius_m"] == pytest.approx(np.hypot(short_run.disk2_x_m, short_run.disk2_y_m).max())
    assert s["max_eccentricity_ratio"] == pytest.approx(list(short_run.eccentricity_ratio.max(axis=0)))
    assert s["spectral_lines"][0]["order"] == pytest.approx(1.0, abs=0.01)
    assert set(s["spectral_lines"][0]) == {"order", "amplitude_m"}


def test_the_transient_changes_no_sample(reduced) -> None:
    """The transient is skipped (`Simulator.skip`), not recorded and dropped: the recording is the one a
    simulator that kept every sample gives."""
    cfg = reduced.model.config
    a = run_constant_speed(cfg, 5200.0, 0.05, 3, fs_hz=5000.0, reduced=reduced)
    sim = Simulator(reduced, SpeedProfile.constant(5200.0), fs_hz=5000.0)
    sim.advance(3 * 60.0 / 5200.0)
    chunk = sim.advance(0.05)
    np.testing.assert_array_equal(a.t_s, chunk.t_s)
    np.testing.assert_array_equal(a.disk2_x_m, chunk.q @ reduced.physical(cfg.disk2.node, 0))
    assert all(not getattr(a, name).flags.writeable for name in ARRAY_FIELDS)


def test_less_than_a_revolution_has_no_lines(reduced) -> None:
    r = run_constant_speed(reduced.model.config, 5200.0, 0.005, 0, fs_hz=5000.0, reduced=reduced)
    assert r.summary["spectral_lines"] == []


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"speed_rpm": -1.0}, "speed_rpm"),
        ({"speed_rpm": 50.0}, "speed_rpm"),  # below solver.min_speed_rpm for the oil film
        ({"speed_rpm": float("nan")}, "speed_rpm"),
        ({"duration_s": 0.0}, "duration_s"),
        ({"duration_s": float("inf")}, "duration_s"),
        ({"transient_revs": -1}, "transient_revs"),
        ({"fs_hz": 0.0}, "fs_hz"),
    ],
)
def test_bad_arguments_name_themselves(reduced, kwargs: dict, key: str) -> None:
    args = {"speed_rpm": 5200.0, "duration_s": 0.1, "transient_revs": 0, "fs_hz": None} | kwargs
    with pytest.raises(ConfigError) as info:
        run_constant_speed(reduced.model.config, reduced=reduced, **args)
    assert info.value.key == key


@pytest.mark.parametrize(
    ("kwargs", "key", "fragment"),
    [
        ({"fs_hz": 1e12}, "fs_hz", "[100, 1e+06] (Hz)"),
        ({"fs_hz": 99.0}, "fs_hz", "[100, 1e+06] (Hz)"),
        ({"duration_s": 1e9}, "duration_s", "solver steps, more than the limit of 1e+08"),
        ({"transient_revs": 10**12}, "transient_revs", "3.2e+13 solver steps"),
        ({"fs_hz": 1e6, "duration_s": 1e4}, "duration_s", "fits in memory"),
    ],
)
def test_work_and_memory_are_bounded_up_front(reduced, kwargs: dict, key: str, fragment: str) -> None:
    """Issue 10 items 11-12: refused in milliseconds instead of a MemoryError or an endless run."""
    args = {"speed_rpm": 3000.0, "duration_s": 0.05, "transient_revs": 5, "fs_hz": None} | kwargs
    with pytest.raises(ConfigError) as info:
        run_constant_speed(reduced.model.config, reduced=reduced, **args)
    assert info.value.key == key and fragment in str(info.value)


def test_memory_estimate_names_the_part_that_does_not_fit() -> None:
    gib = 1 << 30
    # 1 s at 1 MHz: 1e6 samples of 2 x 18 + 3 values, plus the result arrays: 0.51 GiB.
    simulate.check_output_memory(18, 1.0, 1e6, available_bytes=gib)
    with pytest.raises(ConfigError) as info:
        simulate.check_output_memory(18, 2.0, 1e6, available_bytes=gib)
    assert info.value.key == "duration_s" and "1.03 GiB, more than the 1 GiB available" in str(info.value)


def test_largest_allowed_work_is_accepted() -> None:
    cfg = load_config()
    steps_per_s = 3000.0 / 60 * cfg.solver.steps_per_rev_min
    simulate._check_work(cfg, 3000.0, simulate.MAX_SOLVER_STEPS / steps_per_s, 0)
    with pytest.raises(ConfigError):
        simulate._check_work(cfg, 3000.0, 1.01 * simulate.MAX_SOLVER_STEPS / steps_per_s, 0)


def test_npz_round_trip(short_run, tmp_path) -> None:
    path = save_npz(short_run, tmp_path / "deep" / "run.npz")
    assert path.is_file()
    assert [p.name for p in path.parent.iterdir()] == ["run.npz"]  # no temporary file left behind
    back = load_npz(path)
    assert back.config == short_run.config
    assert back.summary == short_run.summary
    for name in ARRAY_FIELDS:
        assert np.array_equal(getattr(back, name), getattr(short_run, name)), name
