"""Unit tests of rotor_rig.classify: each test function's definition, edge cases and errors."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from rotor_rig.classify import (
    Classification,
    broadband_floor_db,
    classify,
    cluster_count,
    correlation_dimension,
    largest_lyapunov,
    orbit_size,
    period_n,
    poincare_geometry,
    zero_one_test,
)
from rotor_rig.signal import order_spectrum

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def circle(n: int, radius: float = 1.0) -> np.ndarray:
    theta = 2 * np.pi * GOLDEN * np.arange(n)
    return radius * np.c_[np.cos(theta), np.sin(theta)]


def cycle(n: int, repeats: int, seed: int = 0) -> np.ndarray:
    """n distinct random 2-D points repeated in order: an exact period-n sequence."""
    return np.tile(np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 2)), (repeats, 1))


# ----------------------------------------------------------------------------------------------------------
# period_n, cluster_count, orbit_size


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 16])
def test_period_of_exact_cycles(n: int) -> None:
    assert period_n(cycle(n, 64 // n + 2)) == n


def test_period_above_n_max_is_none() -> None:
    assert period_n(cycle(17, 4)) is None
    assert period_n(cycle(17, 4), n_max=17) == 17


def test_quasi_periodic_points_have_no_period() -> None:
    assert period_n(circle(500)) is None


def test_scalar_series_is_accepted() -> None:
    assert period_n(np.tile([0.1, 0.9, 0.5], 20), size_floor=1e-3) == 3


def test_period_tolerance_is_relative_to_orbit_size() -> None:
    rng = np.random.default_rng(1)
    base = cycle(2, 100)
    for scale in (1e-5, 1.0, 1e5):  # metres or dimensionless: the same verdict
        p = scale * base
        size = orbit_size(p)
        assert period_n(p + 1e-5 * size * rng.standard_normal(p.shape)) == 2
        assert period_n(p + 3e-3 * size * rng.standard_normal(p.shape)) is None


def test_size_floor_sets_the_tolerance_of_a_fixed_point() -> None:
    p = np.full((40, 2), 1e-4) + 1e-11 * np.random.default_rng(2).standard_normal((40, 2))
    assert orbit_size(p) == 1e-7  # the spread is below the 1e-7 m floor
    assert period_n(p) == 1  # steps of a few 1e-11 m stay below tol = 1e-3 · 1e-7 m
    assert period_n(p, size_floor=1e-9) is None  # a smaller floor resolves the noise


def test_cluster_cross_check_rejects_unresolved_cycle() -> None:
    """A 3-cycle with two of its points closer than tol_P gives two clusters, so it is not called period-3."""
    pts = np.array([[0.0, 0.0], [1e-5, 0.0], [1.0, 1.0]])
    p = np.tile(pts, (20, 1))
    assert cluster_count(p, 1e-3 * orbit_size(p)) == 2
    assert period_n(p) is None
    assert period_n(p, tol_rel=1e-6) == 3  # a finer tolerance separates them


def test_period_uses_every_point() -> None:
    p = cycle(2, 50)
    p[3] += 0.01  # one unconverged point (a transient) breaks the period
    assert period_n(p) is None


def test_period_n_errors() -> None:
    with pytest.raises(ValueError, match="at least 32"):
        period_n(cycle(1, 31))
    with pytest.raises(ValueError, match="at least 8"):
        period_n(cycle(1, 7), n_max=4)
    bad = cycle(2, 30)
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        period_n(bad)
    with pytest.raises(ValueError, match="tol_rel"):
        period_n(cycle(2, 30), tol_rel=0.0)
    with pytest.raises(ValueError, match="n_max"):
        period_n(cycle(2, 30), n_max=0)
    with pytest.raises(ValueError, match="size_floor"):
        period_n(cycle(2, 30), size_floor=0.0)
    with pytest.raises(ValueError, match="shape"):
        period_n(np.zeros((40, 2, 2)))


def test_cluster_count_is_single_linkage() -> None:
    chain = np.c_[np.arange(10) * 0.9, np.zeros(10)]  # links of 0.9 chain the whole row at tol = 1
    assert cluster_count(chain, 1.0) == 1
    assert cluster_count(chain, 0.8) == 10
    assert cluster_count(np.array([[0.0], [1.0]]), 1.0) == 2  # the test is strict: exactly tol apart
    assert cluster_count(cycle(4, 5), 1e-9) == 4


def test_cluster_count_errors() -> None:
    with pytest.raises(ValueError, match="tol"):
        cluster_count(cycle(2, 2), 0.0)
    with pytest.raises(ValueError, match="tol"):
        cluster_count(cycle(2, 2), np.nan)
    with pytest.raises(ValueError, match="at least 1"):
        cluster_count(np.zeros((0, 2)), 1.0)
    with pytest.raises(ValueError, match="NaN"):
        cluster_count(np.array([[np.inf, 0.0]]), 1.0)


# ----------------------------------------------------------------------------------------------------------
# zero_one_test


def direct_k(phi: np.ndarray, n_c: int = 100, seed: int = 0) -> float:
    """The correlation method written out as in Gottwald & Melbourne (2009), O(N · n_cut) per c."""
    c = np.random.default_rng(seed).uniform(np.pi / 5, 4 * np.pi / 5, n_c)
    psi = phi - phi.mean()
    j = np.arange(1, len(phi) + 1)
    lags = np.arange(1, len(phi) // 10 + 1)
    ks = []
    for cc in c:
        z = np.cumsum(psi * np.exp(1j * j * cc))
        m = [np.mean(np.abs(z[n:] - z[:-n]) ** 2) for n in lags]
        ks.append(np.corrcoef(lags, m)[0, 1])
    return float(np.median(ks))


def test_zero_one_matches_its_definition() -> None:
    rng = np.random.default_rng(4)
    for phi in (rng.standard_normal(400), np.cos(2 * np.pi * GOLDEN * np.arange(400))):
        assert zero_one_test(phi) == pytest.approx(direct_k(phi), abs=1e-9)


def test_zero_one_is_deterministic_given_the_seed() -> None:
    phi = np.random.default_rng(5).standard_normal(300)
    assert zero_one_test(phi, seed=3) == zero_one_test(phi, seed=3)
    assert zero_one_test(phi, seed=3) != zero_one_test(phi, seed=4)
    assert zero_one_test(phi, seed=4) > 0.9


def test_zero_one_ignores_offset_and_scale() -> None:
    """The Poincaré x carries the static sag: a mean 1e4 times the fluctuation must not change K."""
    phi = 1e-6 * np.cos(2 * np.pi * GOLDEN * np.arange(500))
    k = zero_one_test(phi)
    assert abs(k) < 0.1
    assert zero_one_test(phi + 1e-2) == pytest.approx(k, abs=1e-6)
    assert zero_one_test(1e6 * phi) == pytest.approx(k, abs=1e-9)


def test_zero_one_regular_and_chaotic_extremes() -> None:
    assert zero_one_test(np.full(200, 3.0)) == 0.0
    assert abs(zero_one_test(np.tile([1.0, -1.0], 250))) < 0.1
    x, out = 0.3, np.empty(1000)
    for k in range(1000):
        x = 4.0 * x * (1.0 - x)
        out[k] = x
    assert zero_one_test(out) > 0.95


def test_zero_one_errors() -> None:
    with pytest.raises(ValueError, match="at least 100"):
        zero_one_test(np.arange(99.0))
    with pytest.raises(ValueError, match="NaN"):
        zero_one_test(np.r_[np.arange(150.0), np.nan])
    with pytest.raises(ValueError, match="1-D"):
        zero_one_test(np.zeros((200, 2)))
    with pytest.raises(ValueError, match="c_range"):
        zero_one_test(np.arange(200.0), c_range=(0.0, 1.0))
    with pytest.raises(ValueError, match="n_c"):
        zero_one_test(np.arange(200.0), n_c=0)


# ----------------------------------------------------------------------------------------------------------
# correlation_dimension, poincare_geometry


def test_correlation_dimension_of_known_sets() -> None:
    rng = np.random.default_rng(6)
    assert correlation_dimension(rng.uniform(size=1000)) == pytest.approx(1.0, abs=0.05)
    assert correlation_dimension(circle(500)) == pytest.approx(1.0, abs=0.06)
    # A finite sample of a square reads below 2 (edge effects at C up to 0.2): measured 1.86.
    assert correlation_dimension(rng.uniform(size=(1000, 2))) == pytest.approx(1.85, abs=0.1)
    assert correlation_dimension(cycle(3, 40)) == 0.0
    assert correlation_dimension(np.ones((60, 2))) == 0.0


def test_correlation_dimension_normalises_coordinates() -> None:
    p = circle(500)
    stretched = p * [1e-4, 3.0]  # an ellipse in mixed units is the same curve after normalisation
    assert correlation_dimension(stretched) == pytest.approx(correlation_dimension(p), abs=1e-9)


def test_correlation_dimension_thins_long_records() -> None:
    p = circle(5000)
    d = correlation_dimension(p, max_points=1000)
    assert d == correlation_dimension(p, max_points=1000)
    assert d == pytest.approx(1.0, abs=0.05)


def test_correlation_dimension_errors() -> None:
    with pytest.raises(ValueError, match="at least 50"):
        correlation_dimension(circle(49))
    p = circle(100)
    p[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        correlation_dimension(p)
    with pytest.raises(ValueError, match="c_range"):
        correlation_dimension(circle(100), c_range=(0.3, 0.2))
    with pytest.raises(ValueError, match="n_r"):
        correlation_dimension(circle(100), n_r=2)


def test_geometry_verdicts() -> None:
    ring = poincare_geometry(circle(400))
    assert ring["verdict"] == "curve" and ring["closed"] and ring["rings"] == 1
    assert ring["ratio"] < 1.5
    cloud = poincare_geometry(np.random.default_rng(8).standard_normal((400, 2)))
    assert cloud["verdict"] == "scattered" and not cloud["closed"] and cloud["ratio"] > 4
    assert poincare_geometry(cycle(4, 20))["verdict"] == "points"
    # A finite set blurred by noise has the noise's dimension at the scales inside its clusters.
    blurred = poincare_geometry(cycle(4, 20) + 1e-9 * np.random.default_rng(9).standard_normal((80, 2)))
    assert blurred["verdict"] == "scattered"
    three = poincare_geometry(np.r_[circle(300) + [5, 0], circle(300) - [5, 0], circle(300) + [0, 6]])
    assert three["rings"] == 3 and three["closed"]


def test_geometry_errors() -> None:
    with pytest.raises(ValueError, match="at least 2 coordinates"):
        poincare_geometry(np.random.default_rng(0).standard_normal(100))
    with pytest.raises(ValueError, match="at least 50"):
        poincare_geometry(circle(20))


# ----------------------------------------------------------------------------------------------------------
# largest_lyapunov


def test_lyapunov_of_linear_maps() -> None:
    # Started at the fixed point 0, so the reference stays there and only the separation evolves.
    assert largest_lyapunov(lambda x: 2.0 * x, np.array([0.0]), 50) == pytest.approx(np.log(2.0), abs=1e-12)
    assert largest_lyapunov(lambda x: 0.5 * x, np.array([0.0]), 50) == pytest.approx(-np.log(2.0), abs=1e-12)
    a = np.array([[3.0, 1.0], [0.0, 0.5]])
    lam = largest_lyapunov(lambda x: a @ x, np.zeros(2), 200, d0=1e-6, renorm_every=5)
    assert lam == pytest.approx(np.log(3.0), abs=0.01)  # the initial direction decays out of the mean


def test_lyapunov_renorm_period_and_partial_block() -> None:
    for every in (1, 3, 7):  # 20 iterations: 7 leaves a partial block, which still counts
        lam = largest_lyapunov(lambda x: 1.5 * x, 0.0, 20, renorm_every=every)
        assert lam == pytest.approx(np.log(1.5), abs=1e-12)


def test_lyapunov_scale_sets_the_norm() -> None:
    """Mixed units: with scale (1e-3, 1e3) this map is a plain swap of the scaled variables, λ1 = 0."""
    a = np.array([[0.0, 1e-6], [1e6, 0.0]])
    w = np.array([1e-3, 1e3])
    assert largest_lyapunov(lambda x: a @ x, np.zeros(2), 10, scale=w) == pytest.approx(0.0, abs=1e-12)
    # In the raw norm the first step reads as a stretch of 7e5: finite-time exponents depend on the norm.
    assert largest_lyapunov(lambda x: a @ x, np.zeros(2), 1) == pytest.approx(np.log(1e6 / np.sqrt(2)))


def test_lyapunov_superstable_orbit_is_finite() -> None:
    lam = largest_lyapunov(lambda x: 2.0 * x * (1.0 - x), np.array([0.5]), 100)
    assert np.isfinite(lam) and lam < -10


def test_lyapunov_is_deterministic() -> None:
    step = lambda x: 4.0 * x * (1.0 - x)  # noqa: E731
    assert largest_lyapunov(step, [0.3], 500) == largest_lyapunov(step, [0.3], 500)


def test_lyapunov_errors() -> None:
    with pytest.raises(FloatingPointError, match="non-finite"):
        largest_lyapunov(lambda x: x * np.inf, np.array([1.0]), 5)
    with pytest.raises(ValueError, match="shape"):
        largest_lyapunov(lambda x: np.r_[x, x], np.array([1.0]), 5)
    with pytest.raises(ValueError, match="x0"):
        largest_lyapunov(lambda x: x, np.array([np.nan]), 5)
    with pytest.raises(ValueError, match="n_iter"):
        largest_lyapunov(lambda x: x, np.array([1.0]), 0)
    with pytest.raises(ValueError, match="renorm_every"):
        largest_lyapunov(lambda x: x, np.array([1.0]), 5, renorm_every=0)
    with pytest.raises(ValueError, match="d0"):
        largest_lyapunov(lambda x: x, np.array([1.0]), 5, d0=-1.0)
    with pytest.raises(ValueError, match="scale"):
        largest_lyapunov(lambda x: x, np.array([1.0, 2.0]), 5, scale=np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="lost to rounding"):
        largest_lyapunov(lambda x: 2.0 * x, np.array([1.0]), 60)  # 2^60 swamps d0 = 1e-9


# ----------------------------------------------------------------------------------------------------------
# broadband_floor_db


def synthetic_spectrum(floor: float) -> tuple[np.ndarray, np.ndarray]:
    orders = np.arange(0, 3201) / 100.0
    amp = np.full(orders.shape, floor)
    amp[0] = 5.0  # DC: excluded
    amp[98:103] = [0.5, 0.9, 1.0, 0.9, 0.5]  # 1X and its leakage: excluded by the guard band
    amp[45:50] = 0.1  # a 0.47X line
    amp[1000:] = 1e-12  # nothing above 10X: outside the default band
    return orders, amp


def test_floor_level_against_reference() -> None:
    orders, amp = synthetic_spectrum(1e-3)
    lines = [(1.0, 1.0), (0.47, 0.1)]
    # Reference 1e-5 of the top line: 20 log10(1e-3 / 1e-5) = 40 dB.
    assert broadband_floor_db(orders, amp, lines) == pytest.approx(40.0, abs=1e-9)
    assert broadband_floor_db(orders, amp, [1.0, 0.47]) == pytest.approx(40.0, abs=1e-9)
    assert broadband_floor_db(orders, amp, lines, noise_floor=1e-4) == pytest.approx(20.0, abs=1e-9)
    assert broadband_floor_db(orders, amp, lines, band=(10.0, 32.0)) == pytest.approx(-140.0, abs=1e-6)


def test_floor_of_a_pure_line_spectrum() -> None:
    orders, amp = synthetic_spectrum(0.0)
    assert broadband_floor_db(orders, amp, [1.0, 0.47]) == -np.inf


def test_floor_errors() -> None:
    orders, amp = synthetic_spectrum(1e-3)
    with pytest.raises(ValueError, match="evenly"):
        broadband_floor_db(orders ** 2, amp, [1.0])
    with pytest.raises(ValueError, match="finite"):
        broadband_floor_db(orders, np.r_[amp[:-1], np.nan], [1.0])
    with pytest.raises(ValueError, match="no bins left"):
        broadband_floor_db(orders[:8], amp[:8], [0.03])
    with pytest.raises(ValueError, match="equal length"):
        broadband_floor_db(orders, amp[:-1], [1.0])
    with pytest.raises(ValueError, match="noise floor"):
        broadband_floor_db(orders, amp, [1.0], noise_floor=0.0)


# ----------------------------------------------------------------------------------------------------------
# classify


def test_classify_periodic_runs_no_vote() -> None:
    result = classify(1e-4 * cycle(2, 100))
    assert result.motion == "period-2" and result.period == 2
    assert result.K is None and result.D2 is None and result.geometry is None
    assert set(result.votes.values()) == {None}


def test_classify_two_of_three_rule() -> None:
    qp = circle(400)
    assert classify(qp, size_floor=1e-3).motion == "quasi-periodic"
    one_vote = classify(qp, lyapunov=0.5, size_floor=1e-3)  # λ alone says chaos: not enough
    assert one_vote.motion == "quasi-periodic"
    assert one_vote.votes == {"zero_one": False, "geometry": False, "lyapunov": True, "spectrum": None}
    noise = np.random.default_rng(10).standard_normal((400, 2))
    assert classify(noise).motion == "chaotic"  # K and geometry, no λ
    # A measured λ below the threshold does not veto two other votes.
    assert classify(noise, lyapunov=-0.1).motion == "chaotic"


def test_classify_short_series_does_not_vote() -> None:
    noise = np.random.default_rng(11).standard_normal((80, 2))
    result = classify(noise)  # 80 < 100 samples: no 0–1 test; geometry alone cannot make chaos
    assert result.K is None and result.votes["zero_one"] is None
    assert result.votes["geometry"] is True and result.motion == "quasi-periodic"
    assert classify(noise, lyapunov=1.0).motion == "chaotic"


def test_classify_uses_the_given_series() -> None:
    pts = circle(300)
    chaotic_series = np.random.default_rng(12).standard_normal(300)
    result = classify(pts, series=chaotic_series, lyapunov=0.2, size_floor=1e-3)
    assert result.votes["zero_one"] is True and result.motion == "chaotic"


@pytest.mark.parametrize(("fraction", "kind"), [(0.0, "none"), (0.2, "local"), (0.6, "partial"),
                                                (0.95, "full annular"), (1.0, "full annular")])
def test_rub_kind_from_contact_fraction(fraction: float, kind: str) -> None:
    result = classify(1e-4 * cycle(1, 40), contact_fraction=fraction)
    assert result.rub_kind == kind
    assert result.rub is (fraction > 0)


def test_rub_flag_from_radius() -> None:
    p = 1e-4 * cycle(1, 40)
    assert classify(p, max_radius=0.46e-3, clearance=0.45e-3, contact_fraction=0.1).rub_kind == "local"
    # A touch shorter than a sample is still a rub, and a local one.
    assert classify(p, max_radius=0.46e-3, clearance=0.45e-3, contact_fraction=0.0).rub_kind == "local"
    no_rub = classify(p, max_radius=0.40e-3, clearance=0.45e-3)
    assert no_rub.rub is False and no_rub.rub_kind == "none"
    unknown = classify(p, max_radius=0.46e-3, clearance=0.45e-3)
    assert unknown.rub is True and unknown.rub_kind is None
    nothing = classify(p)
    assert nothing.rub is None and nothing.rub_kind is None and nothing.contact_fraction is None


def test_classify_errors() -> None:
    p = 1e-4 * cycle(2, 30)
    with pytest.raises(ValueError, match="both or neither"):
        classify(p, max_radius=1e-4)
    with pytest.raises(ValueError, match="contact_fraction"):
        classify(p, contact_fraction=1.5)
    with pytest.raises(ValueError, match="lyapunov"):
        classify(p, lyapunov=np.nan)
    with pytest.raises(ValueError, match="at least 32"):
        classify(p[:31])
    q = p.copy()
    q[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        classify(q)
    with pytest.raises(ValueError, match="NaN"):
        classify(circle(200), series=np.r_[np.zeros(199), np.nan])


def test_classification_is_frozen_and_json_ready() -> None:
    phase = 2 * np.pi * np.arange(64 * 64 + 1) / 64
    spec = order_spectrum(np.cos(phase) + 0.3 * np.cos(GOLDEN * phase), phase)
    result = classify(circle(300), spectrum=spec, lyapunov=0.001, contact_fraction=0.3, max_radius=2.0,
                      clearance=1.5, size_floor=1e-3)
    d = result.to_dict()
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    assert d["motion"] == "quasi-periodic" and d["geometry"]["rings"] == 1 and d["rub_kind"] == "local"
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.motion = "chaotic"
    with pytest.raises(TypeError):
        result.votes["lyapunov"] = True
    with pytest.raises(TypeError):
        result.geometry["verdict"] = "points"
    # Infinite values (no ring found, an all-zero floor) become null in strict JSON.
    odd = dataclasses.replace(result, spectrum_floor_db=-np.inf,
                              geometry={"ratio": np.inf, "rings": np.int64(0)})
    assert odd.to_dict()["spectrum_floor_db"] is None
    assert odd.to_dict()["geometry"] == {"ratio": None, "rings": 0}
    assert json.dumps(classify(1e-4 * cycle(3, 20)).to_dict(), allow_nan=False)
    assert isinstance(result, Classification)
