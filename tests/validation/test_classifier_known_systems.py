"""The motion classifier (MODEL.md §12.5) on systems whose answers are known independently of any rotor.

* Logistic map x → r x (1 − x): fixed point at r = 2.8, period doubling to 2, 4, 8 at r = 3.2, 3.5, 3.56,
  the period-3 window (from 1 + √8 ≈ 3.828) at r = 3.83, chaos at r = 3.8 and 4 (May 1976; Feigenbaum
  1978). At r = 4 the
  Lyapunov exponent is ln 2 exactly, and on a stable n-cycle it is (1/n) Σ ln |r (1 − 2 x_i)|.
* Hénon map (a, b) = (1.4, 0.3): correlation dimension 1.21 ± 0.01 (Grassberger & Procaccia 1983) and
  largest Lyapunov exponent 0.419 per iteration (Sprott, Chaos and Time-Series Analysis, 2003, App. A).
* Quasi-periodic sections built from two incommensurate frequencies (golden-mean rotation number): one
  closed curve, and two rings visited alternately (a Neimark–Sacker torus of a period-2 orbit, as in
  MODEL.md §13, e = 0.875 mm).
* Forced Duffing oscillator x'' + 0.05 x' + x³ = B cos t: B = 7.5 is Ueda's chaotic "Japanese attractor"
  (Ueda 1979, 1980); at B = 0.5 the one-term harmonic balance (3a³/4 − a)² + (0.05 a)² = B² has a single
  root, a ≈ 1.35, and the response is a period-1 harmonic orbit with that 1X amplitude.
* Robustness: white noise reads as chaos (no finite-record test tells noise from chaos), a constant as
  period-1, and a period-2 orbit with 1e-6 relative jitter is still period-2.

References: R. M. May, Nature 261 (1976) 459–467; M. J. Feigenbaum, J. Stat. Phys. 19 (1978) 25–52;
P. Grassberger, I. Procaccia, Phys. Rev. Lett. 50 (1983) 346–349; Y. Ueda, J. Stat. Phys. 20 (1979) 181–196
and "Steady motions exhibited by Duffing's equation: a picture book of regular and chaotic motions", in New
Approaches to Nonlinear Problems in Dynamics, SIAM (1980) 311–322.

The Duffing runs use scipy's DOP853 at rtol = 1e-9; the stroboscopic samples t = 2πk come from its dense
output (``t_eval``), so they do not bend the steps.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotor_rig.classify import (
    classify,
    correlation_dimension,
    largest_lyapunov,
    period_n,
    poincare_geometry,
    zero_one_test,
)
from rotor_rig.signal import dominant_lines, order_spectrum

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
# Dimensionless systems: an orbit of size 1 resolves to 1e-3 · 1e-3 = 1e-6 (the rig uses 1e-7 m).
FLOOR = 1e-3


def logistic_orbit(r: float, n: int, n_transient: int = 2000, x: float = 0.3) -> np.ndarray:
    out = np.empty(n)
    for _ in range(n_transient):
        x = r * x * (1.0 - x)
    for k in range(n):
        x = r * x * (1.0 - x)
        out[k] = x
    return out


def delay_section(x: np.ndarray) -> np.ndarray:
    """(x_k, x_{k+1}): the 2-D "section" of a 1-D map, its graph."""
    return np.c_[x[:-1], x[1:]]


def henon_orbit(n: int, n_transient: int = 1000) -> np.ndarray:
    x, y = 0.1, 0.1
    out = np.empty((n, 2))
    for k in range(n_transient + n):
        x, y = 1.0 - 1.4 * x * x + y, 0.3 * x
        if k >= n_transient:
            out[k - n_transient] = x, y
    return out


def henon_step(s: np.ndarray) -> np.ndarray:
    return np.array([1.0 - 1.4 * s[0] ** 2 + s[1], 0.3 * s[0]])


def duffing_rhs(B: float):
    def f(t: float, y: np.ndarray) -> np.ndarray:
        return np.array([y[1], -0.05 * y[1] - y[0] ** 3 + B * np.cos(t)])
    return f


def duffing_run(B: float, n_transient: int, n_section: int, n_spectrum: int = 128, ppr: int = 64,
                y0: tuple[float, float] = (3.0, 4.0)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stroboscopic section (x, x') at t = 2πk and x(t) at ``ppr`` points per period over the last periods."""
    t_sec = 2 * np.pi * np.arange(n_transient, n_transient + n_section)
    t_end = t_sec[-1]
    t_spec = t_end - 2 * np.pi * np.arange(n_spectrum * ppr, -1, -1) / ppr
    t_eval = np.union1d(t_sec, t_spec)
    sol = solve_ivp(duffing_rhs(B), (0.0, t_end), list(y0), method="DOP853", rtol=1e-9, atol=1e-12,
                    t_eval=t_eval)
    assert sol.success, sol.message
    sec = sol.y[:, np.isin(t_eval, t_sec)].T
    spec = np.isin(t_eval, t_spec)
    return sec, t_eval[spec], sol.y[0, spec]


def duffing_strobe(B: float):
    f = duffing_rhs(B)

    def step(s: np.ndarray) -> np.ndarray:
        return solve_ivp(f, (0.0, 2 * np.pi), s, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return step


# ----------------------------------------------------------------------------------------------------------
# Logistic map


@pytest.mark.parametrize(("r", "n"), [(2.8, 1), (3.2, 2), (3.5, 4), (3.56, 8), (3.83, 3)])
def test_logistic_periodic_windows(r: float, n: int) -> None:
    x = logistic_orbit(r, 1000)
    result = classify(delay_section(x), size_floor=FLOOR)
    assert result.motion == f"period-{n}"
    assert period_n(x, size_floor=FLOOR) == n
    assert abs(zero_one_test(x)) < 0.05
    # Benettin against the exact exponent of the n-cycle, (1/n) Σ ln |f'(x_i)| over its points; 4800
    # iterations are whole cycles for every n here, so no partial cycle biases the mean.
    lam = largest_lyapunov(lambda s: r * s * (1.0 - s), np.array([x[-1]]), 4800)
    assert lam == pytest.approx(np.mean(np.log(np.abs(r * (1.0 - 2.0 * x[-n:])))), abs=1e-6)
    assert lam < 0


def test_logistic_lyapunov_at_r4_is_ln2() -> None:
    lam = largest_lyapunov(lambda s: 4.0 * s * (1.0 - s), np.array([0.3]), 20_000, n_transient=100)
    assert lam == pytest.approx(np.log(2.0), rel=0.01)  # measured 0.69311


@pytest.mark.parametrize("r", [3.8, 4.0])
def test_logistic_chaos(r: float) -> None:
    x = logistic_orbit(r, 1001)
    lam = largest_lyapunov(lambda s: r * s * (1.0 - s), np.array([x[-1]]), 5000)
    result = classify(delay_section(x), series=x[:-1], lyapunov=lam, size_floor=FLOOR)
    assert result.motion == "chaotic"
    assert result.period is None
    assert result.K > 0.95  # measured 0.998 at both r
    assert lam > 0.3  # r = 3.8: 0.432
    # The graph of a 1-D map is a curve (D2 ≈ 1, measured 0.89 and 0.90), so geometry does not vote: the
    # verdict rests on K and λ1. Without λ1 the two-of-three rule falls back to quasi-periodic, a limit of
    # the rule for sections that are curves.
    assert result.votes == {"zero_one": True, "geometry": False, "lyapunov": True, "spectrum": None}
    assert result.geometry["verdict"] == "curve"
    assert classify(delay_section(x), size_floor=FLOOR).motion == "quasi-periodic"


# ----------------------------------------------------------------------------------------------------------
# Hénon map: the estimators against published values


def test_henon_correlation_dimension_and_lyapunov() -> None:
    pts = henon_orbit(2000)
    assert correlation_dimension(pts) == pytest.approx(1.21, abs=0.05)  # measured 1.193
    lam = largest_lyapunov(henon_step, pts[-1], 20_000)
    assert lam == pytest.approx(0.419, rel=0.02)  # measured 0.4196
    result = classify(pts, lyapunov=lam, size_floor=FLOOR)
    assert result.motion == "chaotic"
    assert result.votes["zero_one"] and result.votes["lyapunov"]


# ----------------------------------------------------------------------------------------------------------
# Quasi-periodic sections


def test_quasi_periodic_circle() -> None:
    theta = 2 * np.pi * GOLDEN * np.arange(1000)
    pts = np.c_[np.cos(theta), np.sin(theta)]
    result = classify(pts, size_floor=FLOOR)
    assert result.motion == "quasi-periodic"
    assert result.D2 == pytest.approx(1.0, abs=0.05)  # measured 1.028
    assert abs(result.K) < 0.1  # measured −0.009
    assert result.geometry["verdict"] == "curve"
    assert result.geometry["closed"] and result.geometry["rings"] == 1


def test_quasi_periodic_two_rings() -> None:
    """A period-2 orbit after a Neimark–Sacker bifurcation: the section alternates between two rings."""
    k = np.arange(1000)
    theta = 2 * np.pi * GOLDEN * k
    centre = np.where(k % 2 == 0, 1.5, -1.5)
    pts = np.c_[centre + 0.5 * np.cos(theta), 0.3 * centre + 0.4 * np.sin(theta)]
    result = classify(pts, size_floor=FLOOR)
    assert result.motion == "quasi-periodic"
    assert result.geometry["rings"] == 2 and result.geometry["closed"]
    assert result.D2 == pytest.approx(1.0, abs=0.1)  # measured 1.053
    assert abs(result.K) < 0.1  # measured −0.012


def test_quasi_periodic_uneven_ring() -> None:
    """A non-circular ring visited with uneven density is still one closed curve."""
    theta = 2 * np.pi * GOLDEN * np.arange(1000)
    phi = theta + 0.6 * np.sin(theta)
    rho = 1.0 + 0.3 * np.cos(2 * phi)
    pts = np.c_[3.0 * rho * np.cos(phi) + 0.5, rho * np.sin(phi)]
    g = poincare_geometry(pts)
    assert g["verdict"] == "curve" and g["closed"] and g["rings"] == 1
    assert classify(pts, size_floor=FLOOR).motion == "quasi-periodic"


def test_quasi_periodic_line_spectrum_has_no_broadband_floor() -> None:
    phase = 2 * np.pi * np.arange(128 * 64 + 1) / 64
    x = np.cos(phase) + 0.3 * np.cos(GOLDEN * phase) + 0.05 * np.cos((1 + GOLDEN) * phase)
    theta = 2 * np.pi * GOLDEN * np.arange(300)
    result = classify(np.c_[np.cos(theta), np.sin(theta)], spectrum=order_spectrum(x, phase),
                      size_floor=FLOOR)
    assert result.spectrum_floor_db < 0.0  # measured −27 dB
    assert result.votes["spectrum"] is False


# ----------------------------------------------------------------------------------------------------------
# Forced Duffing oscillator


@pytest.fixture(scope="module")
def ueda() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return duffing_run(7.5, n_transient=50, n_section=400)


def test_ueda_japanese_attractor_is_chaotic(ueda) -> None:
    sec, t, x = ueda
    lam = largest_lyapunov(duffing_strobe(7.5), sec[-1], 40)
    result = classify(sec, spectrum=order_spectrum(x, t), lyapunov=lam, size_floor=FLOOR)
    assert result.motion == "chaotic"
    assert result.K > 0.95  # measured 0.997
    assert result.D2 > 1.4  # measured 1.65: a scattered fractal set
    assert result.geometry["verdict"] == "scattered" and not result.geometry["closed"]
    assert lam > 0.3  # measured 0.76 per forcing period over 40 periods
    assert result.spectrum_floor_db > 40.0  # measured +61 dB
    assert result.votes == {"zero_one": True, "geometry": True, "lyapunov": True, "spectrum": True}
    # Without λ1 the other two tests still agree.
    assert classify(sec, size_floor=FLOOR).motion == "chaotic"


def test_duffing_small_forcing_is_period_one() -> None:
    sec, t, x = duffing_run(0.5, n_transient=200, n_section=100)
    result = classify(sec, spectrum=order_spectrum(x, t), size_floor=FLOOR)
    assert result.motion == "period-1" and result.period == 1
    order, amp = dominant_lines(*order_spectrum(x, t), n=1)[0]
    assert order == pytest.approx(1.0, abs=1e-6)
    assert amp == pytest.approx(1.35, rel=0.05)  # one-term harmonic balance; measured 1.307 (3X: 0.088)


# ----------------------------------------------------------------------------------------------------------
# Robustness


def test_white_noise_reads_as_chaos() -> None:
    """No finite-record test tells noise from chaos: K ≈ 1 and D2 ≈ 2 (documented in zero_one_test)."""
    rng = np.random.default_rng(7)
    result = classify(rng.standard_normal((500, 2)))
    assert result.K > 0.95
    assert result.D2 > 1.7  # measured 1.88 (finite-sample bias below 2)
    assert result.motion == "chaotic"


def test_constant_section_is_period_one() -> None:
    assert classify(np.full((100, 2), 2.5e-4)).motion == "period-1"
    assert zero_one_test(np.full(500, 2.5e-4)) == 0.0


def test_jitter_on_period_two_stays_period_two() -> None:
    rng = np.random.default_rng(3)
    k = np.arange(200)
    orbit = 1e-4 * np.c_[(-1.0) ** k, 0.3 * (-1.0) ** k]  # metres, A = 2e-4 m
    size = 2e-4
    assert classify(orbit + 1e-6 * size * rng.standard_normal(orbit.shape)).motion == "period-2"
    # Jitter at the tolerance (1e-3 A) is no longer a converged orbit.
    assert period_n(orbit + 1e-3 * size * rng.standard_normal(orbit.shape)) is None
