"""Rosenbrock tableaus and the Simulator against known solutions.

Independent references:
* A generic Rosenbrock stepper written here from the stage formulas in the docstring of
  `rotor_rig.solver.tableaus` (Hairer–Wanner form with the γ_i h ∂f/∂t term of non-autonomous problems),
  driven by the library's coefficient arrays, on the Prothero–Robinson problem
  y' = λ(y − sin t) + cos t, y(0) = 1, exact y = sin t + e^{λt}:
  mild (λ = −1): global order 4 (RODAS4) and 3 (RODAS3), embedded error estimates of local order
  ``error_order``; stiff (λ = −1e6): no instability and errors O(1/|λ|) (the well-known order reduction of
  Rosenbrock methods on this problem, Hairer & Wanner II §IV.15).
* Linear stability theory: the stability function R(z) of an L-stable, stiffly accurate method has
  |R(z)| ≤ 1 on the left half-plane and R(−∞) = 0.
* The linear steady-state unbalance response `linear.unbalance_response` (a frequency-domain solve on the
  full 60-DOF model): the Simulator on linear bearings with Rayleigh damping must reach the same 1X orbit
  after the transients decay (measured agreement ≤ 2.4e-5 on the semi-major axis with RODAS4).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig import linear
from rotor_rig.config import load_config
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.solver.tableaus import RODAS3, RODAS4, RosenbrockTableau
from rotor_rig.speed import SpeedProfile

ORDER = {"rodas3": 3, "rodas4": 4}


def rosenbrock_step(tab: RosenbrockTableau, f, jac, dfdt, t: float, y: np.ndarray, h: float):
    """One step: (1/(hγ) I − J) K_i = f(t + α_i h, y + Σ a_ij K_j) + Σ (c_ij/h) K_j + γ_i h f_t."""
    n = len(y)
    W = np.eye(n) / (h * tab.gamma) - jac(t, y)
    ft = dfdt(t, y)
    K = np.zeros((tab.stages, n), dtype=np.result_type(y, W))
    for i in range(tab.stages):
        Y = y + sum((tab.a[i, j] * K[j] for j in range(i)), np.zeros(n))
        r = f(t + tab.alpha[i] * h, Y) + sum((tab.c[i, j] / h * K[j] for j in range(i)), np.zeros(n))
        K[i] = np.linalg.solve(W, r + tab.gamma_i[i] * h * ft)
    return y + tab.m @ K, tab.e @ K


def prothero_robinson(lam: float):
    def f(t, y):
        return lam * (y - np.sin(t)) + np.cos(t)

    def jac(t, y):
        return np.array([[lam]])

    def dfdt(t, y):
        return np.array([-lam * np.cos(t) - np.sin(t)])

    def exact(t):
        return np.sin(t) + np.exp(lam * t)

    return f, jac, dfdt, exact


def global_errors(tab: RosenbrockTableau, lam: float, ns=(10, 20, 40, 80, 160)) -> np.ndarray:
    f, jac, dfdt, exact = prothero_robinson(lam)
    out = []
    for n in ns:
        h, y, t = 1.0 / n, np.array([1.0]), 0.0
        for _ in range(n):
            y, _ = rosenbrock_step(tab, f, jac, dfdt, t, y, h)
            t += h
        out.append(abs(y[0] - exact(1.0)))
    return np.array(out)


@pytest.mark.parametrize("tab", [RODAS3, RODAS4], ids=lambda t: t.name)
def test_global_order_mild(tab: RosenbrockTableau) -> None:
    err = global_errors(tab, -1.0)
    order = np.log2(err[:-1] / err[1:])
    p = ORDER[tab.name]
    assert np.all(np.abs(order - p) < 0.1), order


@pytest.mark.parametrize("tab", [RODAS3, RODAS4], ids=lambda t: t.name)
def test_local_and_embedded_error_order(tab: RosenbrockTableau) -> None:
    """One step from the exact solution: local error O(h^{p+1}); error estimate O(h^{error_order})."""
    f, jac, dfdt, exact = prothero_robinson(-1.0)
    hs = 0.1 / 2.0 ** np.arange(5)
    loc, est = [], []
    for h in hs:
        y1, e = rosenbrock_step(tab, f, jac, dfdt, 0.5, np.array([exact(0.5)]), h)
        loc.append(abs(y1[0] - exact(0.5 + h)))
        est.append(abs(e[0]))
    lo = np.log2(np.array(loc[:-1]) / np.array(loc[1:]))
    eo = np.log2(np.array(est[:-1]) / np.array(est[1:]))
    assert abs(lo[-1] - (ORDER[tab.name] + 1)) < 0.1, lo
    assert abs(eo[-1] - tab.error_order) < 0.1, eo
    # It estimates the lower-order embedded solution's error, so it dominates (is conservative for) the
    # true local error of the propagated solution at small h.
    assert est[-1] > 10 * loc[-1]


@pytest.mark.parametrize("tab", [RODAS3, RODAS4], ids=lambda t: t.name)
def test_stiff_prothero_robinson(tab: RosenbrockTableau) -> None:
    err6 = global_errors(tab, -1e6)
    err7 = global_errors(tab, -1e7)
    assert np.all(np.isfinite(err6)) and np.all(err6 < 1e-7), err6  # measured ≤ 2.6e-8
    assert np.all(np.diff(err6) < 0)  # converges as h shrinks (order ≈ 1 in this regime)
    # O(1/|λ|): ten times stiffer, about ten times smaller.
    np.testing.assert_allclose(err6 / err7, 10.0, rtol=0.2)


def stability_function(tab: RosenbrockTableau, z: complex) -> complex:
    """R(z): one step of size 1 on y' = z y from y = 1."""

    def f(t, y):
        return z * y

    def jac(t, y):
        return np.array([[z]])

    def dfdt(t, y):
        return np.zeros(1, complex)

    y1, _ = rosenbrock_step(tab, f, jac, dfdt, 0.0, np.array([1.0 + 0j]), 1.0)
    return complex(y1[0])


@pytest.mark.parametrize("tab", [RODAS3, RODAS4], ids=lambda t: t.name)
def test_l_stability(tab: RosenbrockTableau) -> None:
    assert abs(stability_function(tab, -1e12)) < 1e-10
    for y in np.logspace(-2, 6, 60):
        assert abs(stability_function(tab, 1j * y)) <= 1.0 + 1e-12
    rng = np.random.default_rng(1)
    for _ in range(200):
        z = -rng.exponential(10.0) + 1j * rng.normal(0, 30.0)
        assert abs(stability_function(tab, z)) <= 1.0 + 1e-12
    # Consistency with e^z for small z (order conditions of the linear part).
    z = -0.01 + 0.02j
    assert abs(stability_function(tab, z) - np.exp(z)) < 5 * abs(z) ** (ORDER[tab.name] + 1)


def test_tableau_structure() -> None:
    for tab in (RODAS3, RODAS4):
        s = tab.stages
        assert np.all(np.triu(tab.a) == 0) and np.all(np.triu(tab.c) == 0)
        # Stiffly accurate: y1 is the last stage's input plus its own increment (m = a[s-1] + e_{s-1}).
        expect = tab.a[s - 1].copy()
        expect[s - 1] = 1.0
        np.testing.assert_array_equal(tab.m, expect)
        # The embedded solution is the previous stage input: err = K_s (the last increment).
        np.testing.assert_array_equal(tab.e, np.eye(s)[s - 1])
        assert tab.alpha[0] == 0.0 and tab.alpha[-1] == 1.0


# ------------------------------------------------------------------------------------------------------
# The Simulator on a linear rotor: steady 1X orbit against the frequency-domain solution


LINEAR = ["bearing.model=linear", "rub.enabled=false", "damping.rayleigh_a=30", "damping.rayleigh_b=2e-5"]


def semi_major_axis(sim: Simulator, chunk, node: int) -> tuple[float, float]:
    """Fit x, y = c + a cos φ + b sin φ, return (semi-major axis of the fitted ellipse, residual/axis)."""
    x, y = sim.node_xy(chunk, node)
    ph = chunk.phase_rad
    B = np.stack([np.ones_like(ph), np.cos(ph), np.sin(ph)], axis=1)
    cx = np.linalg.lstsq(B, x, rcond=None)[0]
    cy = np.linalg.lstsq(B, y, rcond=None)[0]
    g = np.linspace(0.0, 2 * np.pi, 40001)
    r = np.hypot(cx[1] * np.cos(g) + cx[2] * np.sin(g), cy[1] * np.cos(g) + cy[2] * np.sin(g)).max()
    return r, float(np.hypot(x - B @ cx, y - B @ cy).max() / r)


@pytest.mark.parametrize("rpm", [2000.0, 3650.0, 4500.0])
@pytest.mark.parametrize(("method", "rtol", "bound"), [("rodas4", None, 1e-4), ("rodas3", 1e-4, 1e-3)])
def test_simulator_matches_linear_unbalance_response(rpm: float, method: str, rtol: float | None,
                                                     bound: float) -> None:
    """Below, at (5e6-N/m supports: 3648 rpm) and above the first critical; Rayleigh ζ ≈ 4.5 % on mode 1.

    Gravity stays on: the linear system superposes the static sag, which the fit's constant absorbs.
    Measured: RODAS4 at the default settings ≤ 2.4e-5; RODAS3 at rtol 1e-4 ≤ 3.6e-4. RODAS3 at the default
    rtol 1e-2 is 3.4e-3 low at 3650 rpm: at h = T_rev/32 its numerical damping (|R(0.2i)| < 1) is a
    sizeable fraction of the physical 4.5 % at resonance.
    """
    model = build_model(load_config(overrides=LINEAR))
    sim = Simulator(reduce_model(model), SpeedProfile.constant(rpm), method=method, rtol=rtol)
    t_rev = 60.0 / rpm
    sim.advance(np.ceil(0.6 / t_rev) * t_rev)  # > 10 decay times of the least-damped mode
    ch = sim.advance(10 * t_rev)
    ref = linear.unbalance_response(model, [rpm], [8, 14])[0]
    for node, r_ref in zip((8, 14), ref, strict=True):
        r, residual = semi_major_axis(sim, ch, node)
        assert abs(r / r_ref - 1.0) < bound, (node, r, r_ref)
        assert residual < 1e-3  # what is left is a pure 1X orbit
