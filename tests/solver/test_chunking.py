"""Output of the Simulator does not depend on how a run is cut into chunks or on the probe rate.

Independent reference: the same run integrated in one piece. The integrator's steps never depend on where a
chunk ends and samples come from the Hermite interpolant on the absolute grid k/fs (MODEL.md §11.3), so
chunked runs must be bit-identical to the one-piece run, a restored snapshot must resume bit-identically,
and a different probe rate must give the same values at common sample times (to the rounding of the
interpolation parameter: measured ≤ 5e-14 relative). Keyphasor instants are checked against the exact
phase of the speed profile, φ(t_k) = 2πk.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Chunk, Simulator
from rotor_rig.speed import SpeedProfile

PROFILES = {
    "const5200": lambda: SpeedProfile.constant(5200.0),
    "ramp": lambda: SpeedProfile.parse("hold:3000:0.1,ramp:4000:2000,hold:4000:0.1"),
}


@pytest.fixture(scope="module")
def reduced():
    return reduce_model(build_model(load_config()))


def concat(chunks: list[Chunk]) -> dict[str, np.ndarray]:
    fields = ("t_s", "q", "v", "keyphasor_t_s", "keyphasor_q", "keyphasor_v", "speed_rad_s", "phase_rad")
    return {f: np.concatenate([getattr(c, f) for c in chunks]) for f in fields}


def assert_identical(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    for k in a:
        assert a[k].shape == b[k].shape, k
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_chunk_lengths_do_not_matter(reduced, name: str) -> None:
    prof = PROFILES[name]()
    one = Simulator(reduced, prof)
    ref = concat([one.advance(1.0)])
    assert len(ref["t_s"]) == 25600
    many = Simulator(reduced, prof)
    chunks = [many.advance(0.01) for _ in range(100)]
    assert all(len(c.t_s) == 256 for c in chunks)
    assert_identical(ref, concat(chunks))
    # Irregular sample counts, including empty and single-sample chunks.
    rng = np.random.default_rng(7)
    counts = [0, 1, 1, 3, 0, 2000]
    while sum(counts) < 25600:
        counts.append(int(min(rng.integers(0, 4000), 25600 - sum(counts))))
    odd = Simulator(reduced, prof)
    assert_identical(ref, concat([odd.advance_samples(n) for n in counts]))
    assert odd.t_s == many.t_s == one.t_s == 1.0
    # The sample grid is absolute and contiguous.
    np.testing.assert_array_equal(ref["t_s"], np.arange(25600) / 25600.0)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_skipped_samples_leave_the_same_state(reduced, name: str) -> None:
    """A transient skipped (no samples kept, one small buffer rewritten) takes the steps an advance takes:
    the run after it is bit-identical."""
    prof = PROFILES[name]()
    kept = Simulator(reduced, prof)
    kept.advance(0.53)
    skipped = Simulator(reduced, prof)
    skipped.skip(0.53)
    assert skipped.t_s == kept.t_s
    work = (skipped.stats.steps, skipped.stats.rhs_evaluations)
    assert work == (kept.stats.steps, kept.stats.rhs_evaluations)
    assert skipped.stats.simulated_s == kept.stats.simulated_s
    assert_identical(concat([kept.advance(0.2)]), concat([skipped.advance(0.2)]))


def test_skip_refuses_a_bad_duration(reduced) -> None:
    sim = Simulator(reduced, PROFILES["const5200"]())
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ConfigError) as info:
            sim.skip(bad)
        assert info.value.key == "duration_s"


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_keyphasor_on_exact_phase(reduced, name: str) -> None:
    prof = PROFILES[name]()
    sim = Simulator(reduced, prof)
    ch = sim.advance(1.0)
    k = prof.phase(ch.keyphasor_t_s) / (2 * np.pi)
    np.testing.assert_allclose(k, np.round(k), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(np.round(k), np.arange(1, len(k) + 1))  # every revolution, once
    assert len(k) == int(prof.phase(1.0) / (2 * np.pi))
    # The keyphasor state is the interpolated state: close to the nearest samples.
    i = np.searchsorted(ch.t_s, ch.keyphasor_t_s)
    dq = np.abs(ch.keyphasor_q - ch.q[i]).max()
    assert dq < 0.05 * np.abs(ch.q).max()


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_snapshot_restore(reduced, name: str) -> None:
    prof = PROFILES[name]()
    sim = Simulator(reduced, prof)
    sim.advance(0.3)
    snap = sim.snapshot()
    first = concat([sim.advance(0.25)])
    # Overwrite the state with something else first, then restore.
    sim.advance(0.1)
    sim.restore(snap)
    assert sim.t_s == pytest.approx(0.3)
    again = concat([sim.advance(0.05), sim.advance(0.2)])
    assert_identical(first, again)
    # A fresh simulator of the same model and profile resumes from the snapshot too.
    other = Simulator(reduced, prof)
    other.restore(snap)
    assert_identical(first, concat([other.advance(0.25)]))
    # The snapshot is a copy: advancing did not modify it.
    other.restore(snap)
    assert_identical(first, concat([other.advance(0.25)]))


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_probe_rate_does_not_change_the_solution(reduced, name: str) -> None:
    prof = PROFILES[name]()
    base = Simulator(reduced, prof).advance(0.5)
    size = np.abs(base.q).max()
    for fs, stride_base, stride in ((12800.0, 2, 1), (10000.0, 64, 25), (1000.0, 128, 5)):
        sim = Simulator(reduced, prof, fs_hz=fs)
        ch = sim.advance(0.5)
        np.testing.assert_allclose(ch.t_s[::stride], base.t_s[::stride_base], rtol=1e-15)
        err = max(np.abs(ch.q[::stride] - base.q[::stride_base]).max() / size,
                  np.abs(ch.v[::stride] - base.v[::stride_base]).max() / np.abs(base.v).max())
        assert err < 1e-10, (fs, err)
        # Keyphasor instants come from the steps, not from the samples.
        np.testing.assert_allclose(ch.keyphasor_t_s, base.keyphasor_t_s, rtol=0, atol=1e-15)
        np.testing.assert_allclose(ch.keyphasor_q, base.keyphasor_q, rtol=0, atol=1e-12 * size)
