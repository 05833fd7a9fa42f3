"""Timoshenko shaft element and assembled bare shaft against closed-form beam theory.

Independent references:
* Euler–Bernoulli free-free frequencies, f_n = (β_n L)² / (2π L²) √(EI/ρA), β_n L = 4.7300, 7.8532, 10.9956.
* The Rayleigh beam (Euler–Bernoulli plus rotary inertia, which the κ → ∞ element keeps): its free-free
  frequency determinant is built and solved below (brentq), and the solver is itself checked by reproducing
  the Euler–Bernoulli β_n L when ρI is set to zero.
* The exact Timoshenko frequency equation of a simply supported uniform beam (rotary inertia and shear):
  for w = W sin(kz), φ = Φ cos(kz), k = nπ/L, the 2×2 determinant
  (κGAk² − ρAω²)(EIk² + κGA − ρIω²) − (κGAk)² = 0 is a quadratic in ω²; its lower root is bending mode n.
* Free-free torsion c/(2L)·n, c = √(G/ρ), which the consistent-mass FE must approach from above.
* Rigid-body kinematics: the null space of K, the mass, the rotational inertia and the polar moment that
  rigid motions must see (ρAL, ρA∫(z−z_c)² + ρIL, ρJL).
* MODEL.md §3.5 prototype values (bending 187.98 / 516.2 / 1006.8 Hz, torsion 2301.5 / 4631.9 Hz).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from rotor_rig.fe.assembly import assemble_shaft, dof, torsional_dofs
from rotor_rig.fe.shaft import shaft_element_matrices, shear_coefficient

E = 2.11e11
RHO = 7850.0
NU = 0.3
G_S = E / (2.0 * (1.0 + NU))
D = 0.02
L_TOT = 0.7
A = math.pi * D**2 / 4.0
I_SEC = math.pi * D**4 / 64.0
J_SEC = 2.0 * I_SEC
KAPPA_COWPER = shear_coefficient(NU, "cowper")
BETA_L_FREE = np.array([4.730040745, 7.853204624, 10.995607838])


def x_plane(n_nodes: int) -> np.ndarray:
    """Global indices of the x–z bending plane (x, θy) of every node, in node order."""
    return np.array([dof(n, k) for n in range(1, n_nodes + 1) for k in (0, 3)])


def bending_frequencies(n_el: int, length: float, kappa: float, drop: tuple[int, ...] = ()) -> np.ndarray:
    """Natural frequencies (Hz) of one bending plane; ``drop`` lists plane-local DOFs to constrain."""
    M, K, _ = assemble_shaft(n_el, length / n_el, E, G_S, RHO, D, kappa)
    idx = np.delete(x_plane(n_el + 1), list(drop))
    w2 = sla.eigh(K[np.ix_(idx, idx)], M[np.ix_(idx, idx)], eigvals_only=True)
    return np.sqrt(np.abs(w2)) / (2.0 * np.pi)


def free_free_elastic(n_el: int, kappa: float, length: float = L_TOT) -> np.ndarray:
    f = bending_frequencies(n_el, length, kappa)
    return f[2:]  # two rigid-body modes per plane


def euler_bernoulli_free_free(length: float = L_TOT) -> np.ndarray:
    return BETA_L_FREE**2 / (2.0 * np.pi * length**2) * math.sqrt(E * I_SEC / (RHO * A))


def rayleigh_free_free(n_modes: int, rho_i: float = RHO * I_SEC, length: float = L_TOT) -> np.ndarray:
    """Free-free frequencies (Hz) of a uniform Rayleigh beam, EI w'''' + ρI ω² w'' − ρA ω² w = 0.

    w = C1 cosh αz + C2 sinh αz + C3 cos βz + C4 sin βz with α², −β² the roots of EI s⁴ + ρIω² s² − ρAω² = 0.
    Free ends: bending moment EI w'' = 0 and shear force EI w''' + ρI ω² w' = 0.
    """
    ei, rho_a = E * I_SEC, RHO * A

    def det(f: float) -> float:
        w2 = (2.0 * np.pi * f) ** 2
        p = rho_i * w2 / ei
        qq = rho_a * w2 / ei
        root = math.sqrt(p * p + 4.0 * qq)
        al = math.sqrt((-p + root) / 2.0)
        be = math.sqrt((p + root) / 2.0)
        sa, ca = math.sinh(al * length), math.cosh(al * length)
        sb, cb = math.sin(be * length), math.cos(be * length)
        va = al**3 + p * al  # shear-force factor of the hyperbolic terms (per EI)
        vb = be**3 - p * be  # and of the trigonometric terms
        m = np.array([
            [al**2, 0.0, -(be**2), 0.0],
            [0.0, va, 0.0, -vb],
            [al**2 * ca, al**2 * sa, -(be**2) * cb, -(be**2) * sb],
            [va * sa, va * ca, vb * sb, -vb * cb],
        ])
        # Scale the columns so the determinant stays O(1) while cosh grows.
        m /= np.abs(m).max(axis=0)
        return float(np.linalg.det(m))

    grid = np.linspace(20.0, 3000.0, 6000)
    vals = np.array([det(f) for f in grid])
    roots = []
    for i in np.where(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]:
        roots.append(brentq(det, grid[i], grid[i + 1], xtol=1e-12, rtol=1e-14))
        if len(roots) == n_modes:
            break
    return np.array(roots)


def timoshenko_simply_supported(n: int, kappa: float, length: float) -> float:
    """Exact bending frequency (Hz) of mode n of a simply supported Timoshenko beam (lower root)."""
    k = n * np.pi / length
    ka = kappa * G_S * A
    rho_a, rho_i, ei = RHO * A, RHO * I_SEC, E * I_SEC
    a2 = rho_a * rho_i
    a1 = -(rho_a * (ei * k**2 + ka) + rho_i * ka * k**2)
    a0 = ka * k**2 * ei * k**2
    w2 = (-a1 - math.sqrt(a1 * a1 - 4.0 * a2 * a0)) / (2.0 * a2)
    return math.sqrt(w2) / (2.0 * np.pi)


# ------------------------------------------------------------------------------------------------------
# Reference solvers validate themselves first


def test_rayleigh_solver_reduces_to_euler_bernoulli() -> None:
    np.testing.assert_allclose(rayleigh_free_free(3, rho_i=0.0), euler_bernoulli_free_free(), rtol=1e-8)


# ------------------------------------------------------------------------------------------------------
# Free-free bare shaft, κ = ∞


def test_euler_bernoulli_element_free_free_vs_analytic() -> None:
    """14 elements within 0.5 % of the Euler–Bernoulli closed form (the gap is the rotary inertia)."""
    fe = free_free_elastic(14, np.inf)[:3]
    eb = euler_bernoulli_free_free()
    rel = fe / eb - 1.0
    assert np.all(np.abs(rel) < 5e-3), rel
    assert np.all(rel < 0.0)  # rotary inertia only lowers the frequencies


def test_euler_bernoulli_element_converges_to_rayleigh_beam() -> None:
    """The κ = ∞ element keeps ρI, so it converges to the Rayleigh beam: 14 el. < 3e-4, 28 el. closer."""
    exact = rayleigh_free_free(3)
    err14 = np.abs(free_free_elastic(14, np.inf)[:3] / exact - 1.0)
    err28 = np.abs(free_free_elastic(28, np.inf)[:3] / exact - 1.0)
    assert np.all(err14 < 3e-4), err14
    assert np.all(err28 < err14), (err14, err28)
    assert np.all(err28 < 2e-5), err28
    # The FE is an upper bound (consistent mass, Rayleigh–Ritz).
    assert np.all(free_free_elastic(28, np.inf)[:3] > exact * (1 - 1e-12))


# ------------------------------------------------------------------------------------------------------
# Timoshenko element


def test_timoshenko_free_free_model_values() -> None:
    """MODEL.md §3.5 lists 187.98 / 516.2 / 1006.8 Hz "with Cowper κ".

    The library's Cowper element gives 187.973 / 516.170 / 1006.549 Hz, 2.5e-4 below the third value; the
    listed numbers are those of κ = 0.9252 (Hutchinson), which the prototype used elsewhere (§15.6 note).
    Both readings are checked, each at its own precision.
    """
    cowper = free_free_elastic(14, KAPPA_COWPER)[:3]
    hutch = free_free_elastic(14, shear_coefficient(NU, "hutchinson"))[:3]
    np.testing.assert_allclose(hutch, [187.98, 516.2, 1006.8], rtol=1e-4)  # 4–5 digit rounding
    np.testing.assert_allclose(cowper, [187.98, 516.2, 1006.8], rtol=3e-4)
    # Timoshenko below the Rayleigh beam below Euler–Bernoulli, mode by mode.
    assert np.all(cowper < rayleigh_free_free(3))


@pytest.mark.parametrize("length", [L_TOT, 0.14])
def test_timoshenko_simply_supported_vs_exact(length: float) -> None:
    """56 elements against the exact Timoshenko simply-supported frequencies, < 1e-3 (mode 1..3)."""
    n_el = 56
    n_plane = 2 * (n_el + 1)
    fe = bending_frequencies(n_el, length, KAPPA_COWPER, drop=(0, n_plane - 2))[:3]
    exact = np.array([timoshenko_simply_supported(n, KAPPA_COWPER, length) for n in (1, 2, 3)])
    np.testing.assert_allclose(fe, exact, rtol=1e-3)
    if length < 0.2:
        # The stubby beam (L/d = 7) makes the check discriminating: Euler–Bernoulli would be > 5 % off.
        eb = bending_frequencies(n_el, length, np.inf, drop=(0, n_plane - 2))[2]
        assert eb / exact[2] - 1.0 > 0.05


def test_timoshenko_simply_supported_mesh_convergence() -> None:
    """Mode 3 of the stubby beam converges monotonically from above, at about O(h²).

    O(h²), not the O(h⁴) of the Hermite cubic, is expected: the interdependent element has a constant shear
    strain per element, so the shear energy of a smooth mode is approximated to O(h) in strain.
    """
    exact = timoshenko_simply_supported(3, KAPPA_COWPER, 0.14)
    n = [7, 14, 28, 56]
    errs = np.array([bending_frequencies(k, 0.14, KAPPA_COWPER, drop=(0, 2 * k))[2] / exact - 1.0 for k in n])
    assert np.all(errs > 0.0)
    order = np.log2(errs[:-1] / errs[1:])
    assert np.all(order > 1.8), order
    assert errs[-1] < 3e-4


def shape_functions(xi: float, le: float, phi: float) -> tuple[np.ndarray, ...]:
    """MODEL.md §3.3 shape functions of one plane (w1, φ1, w2, φ2) and their s-derivatives at ξ = s/Le."""
    dd = 1.0 + phi
    nw = np.array([1 - 3 * xi**2 + 2 * xi**3 + phi * (1 - xi),
                   le * (xi - 2 * xi**2 + xi**3 + phi * (xi - xi**2) / 2),
                   3 * xi**2 - 2 * xi**3 + phi * xi,
                   le * (-(xi**2) + xi**3 + phi * (-xi + xi**2) / 2)]) / dd
    dnw = np.array([-6 * xi + 6 * xi**2 - phi,
                    le * (1 - 4 * xi + 3 * xi**2 + phi * (1 - 2 * xi) / 2),
                    6 * xi - 6 * xi**2 + phi,
                    le * (-2 * xi + 3 * xi**2 + phi * (-1 + 2 * xi) / 2)]) / (dd * le)
    nphi = np.array([6 * (-xi + xi**2) / le, 1 - 4 * xi + 3 * xi**2 + phi * (1 - xi),
                     6 * (xi - xi**2) / le, -2 * xi + 3 * xi**2 + phi * xi]) / dd
    dnphi = np.array([6 * (-1 + 2 * xi) / le, -4 + 6 * xi - phi,
                      6 * (1 - 2 * xi) / le, -2 + 6 * xi + phi]) / (dd * le)
    return nw, dnw, nphi, dnphi


@pytest.mark.parametrize("le", [0.05, 0.0125])
def test_element_matrices_equal_gauss_integrated_energies(le: float) -> None:
    """The closed-form element equals the Gauss-integrated energies of the §3.3 shape functions.

    U = ½∫EI φ'² + ½∫κGA (w' − φ)²,  T = ½∫ρA ẇ² + ½∫ρI φ̇²,  G from ρJ ∫(N_θxᵀN_θy − N_θyᵀN_θx).
    """
    phi = 12 * E * I_SEC / (KAPPA_COWPER * G_S * A * le**2)
    xg, wg = np.polynomial.legendre.leggauss(8)
    kb = np.zeros((4, 4))
    mt = np.zeros((4, 4))
    mr = np.zeros((4, 4))
    for x, w in zip(xg, wg, strict=True):
        xi = (x + 1) / 2
        ds = w * le / 2
        nw, dnw, nphi, dnphi = shape_functions(xi, le, phi)
        gamma = dnw - nphi
        kb += ds * (E * I_SEC * np.outer(dnphi, dnphi) + KAPPA_COWPER * G_S * A * np.outer(gamma, gamma))
        mt += ds * RHO * A * np.outer(nw, nw)
        mr += ds * RHO * I_SEC * np.outer(nphi, nphi)
    M, K, G = shaft_element_matrices(E, G_S, RHO, D, le, KAPPA_COWPER)
    ix = np.array([0, 3, 5, 8])
    iy = np.array([1, 2, 6, 7])
    t4 = np.diag([1.0, -1.0, 1.0, -1.0])
    np.testing.assert_allclose(K[np.ix_(ix, ix)], kb, rtol=0, atol=1e-12 * np.abs(kb).max())
    np.testing.assert_allclose(K[np.ix_(iy, iy)], t4 @ kb @ t4, rtol=0, atol=1e-12 * np.abs(kb).max())
    np.testing.assert_allclose(M[np.ix_(ix, ix)], mt + mr, rtol=0, atol=1e-12 * np.abs(mt).max())
    np.testing.assert_allclose(M[np.ix_(iy, iy)], t4 @ (mt + mr) @ t4, rtol=0, atol=1e-12 * np.abs(mt).max())
    # Gyroscopic: θx = −(y-plane rotation) with the y-plane using (y, −θx) → N_θx = −N_φ T4-mapped.
    # In element DOFs, θy at IX[1,3] has shape N_φ over (x, θy); θx at IY[1,3] has shape N_φ over (y, −θx),
    # so θx(s) = −N_φ · (T4 q_IY). G = ρJ ∫ (N_θxᵀ N_θy − N_θyᵀ N_θx) ds.
    g = np.zeros((10, 10))
    for x, w in zip(xg, wg, strict=True):
        xi = (x + 1) / 2
        ds = w * le / 2
        _, _, nphi, _ = shape_functions(xi, le, phi)
        n_thy = np.zeros(10)
        n_thy[ix] = nphi
        n_thx = np.zeros(10)
        n_thx[iy] = -(t4 @ nphi)
        g += ds * RHO * J_SEC * (np.outer(n_thx, n_thy) - np.outer(n_thy, n_thx))
    np.testing.assert_allclose(G, g, rtol=0, atol=1e-12 * np.abs(g).max())
    # Shape functions reproduce the nodal values (sanity of the transcription).
    nw0, _, nphi0, _ = shape_functions(0.0, le, phi)
    nw1, _, nphi1, _ = shape_functions(1.0, le, phi)
    np.testing.assert_allclose(np.stack([nw0, nphi0, nw1, nphi1]), np.eye(4), atol=1e-14)


# ------------------------------------------------------------------------------------------------------
# Torsion


def test_torsion_free_free() -> None:
    M, K, _ = assemble_shaft(14, 0.05, E, G_S, RHO, D, KAPPA_COWPER)
    t = torsional_dofs(15)
    w2 = sla.eigh(K[np.ix_(t, t)], M[np.ix_(t, t)], eigvals_only=True)
    f = np.sqrt(np.abs(w2)) / (2.0 * np.pi)
    assert f[0] < 1e-2  # rigid spin
    np.testing.assert_allclose(f[1:3], [2301.5, 4631.9], rtol=3e-5)
    exact = math.sqrt(G_S / RHO) / (2.0 * L_TOT) * np.array([1.0, 2.0])
    assert np.all(f[1:3] > exact)  # consistent mass: upper bound
    np.testing.assert_allclose(f[1:3], exact, rtol=1e-2)


# ------------------------------------------------------------------------------------------------------
# Element and assembled matrix properties


def rigid_modes(z: np.ndarray) -> np.ndarray:
    """Columns: x translation, y translation, rotation about y, rotation about x, spin (5 DOF per node).

    θy = +dx/dz and θx = −dy/dz (MODEL.md §2): rotation about y by 1 rad gives x = z, θy = 1; rotation
    about x gives y = −z, θx = 1.
    """
    n = len(z)
    r = np.zeros((5 * n, 5))
    r[0::5, 0] = 1.0
    r[1::5, 1] = 1.0
    r[0::5, 2] = z
    r[3::5, 2] = 1.0
    r[1::5, 3] = -z
    r[2::5, 3] = 1.0
    r[4::5, 4] = 1.0
    return r


@pytest.mark.parametrize("kappa", [KAPPA_COWPER, np.inf])
@pytest.mark.parametrize("n_el", [1, 14])
def test_matrix_structure(kappa: float, n_el: int) -> None:
    le = 0.05
    if n_el == 1:
        M, K, G = shaft_element_matrices(E, G_S, RHO, D, le, kappa)
    else:
        M, K, G = assemble_shaft(n_el, le, E, G_S, RHO, D, kappa)
    length = n_el * le
    z = le * np.arange(n_el + 1)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-14 * np.abs(K).max())
    np.testing.assert_allclose(G, -G.T, rtol=0, atol=1e-14 * np.abs(G).max())
    assert np.linalg.eigvalsh(M).min() > 0.0
    # K positive semidefinite with exactly 5 zero eigenvalues, spanned by the rigid-body motions.
    ev = np.linalg.eigvalsh(K)
    scale = ev.max()
    assert ev.min() > -1e-10 * scale
    assert int(np.sum(ev < 1e-10 * scale)) == 5
    assert ev[5] > 1e-8 * scale
    R = rigid_modes(z)
    assert np.abs(K @ R).max() < 1e-9 * scale * np.abs(R).max()
    # Rigid-body inertia: mass, rotational inertia about the centre (translation + rotary), polar moment.
    zc = length / 2.0
    Rc = rigid_modes(z - zc)
    mass = RHO * A * length
    tilt = RHO * A * length**3 / 12.0 + RHO * I_SEC * length
    polar = RHO * J_SEC * length
    np.testing.assert_allclose(Rc[:, 0] @ M @ Rc[:, 0], mass, rtol=1e-13)
    np.testing.assert_allclose(Rc[:, 1] @ M @ Rc[:, 1], mass, rtol=1e-13)
    np.testing.assert_allclose(Rc[:, 2] @ M @ Rc[:, 2], tilt, rtol=1e-12)
    np.testing.assert_allclose(Rc[:, 3] @ M @ Rc[:, 3], tilt, rtol=1e-12)
    np.testing.assert_allclose(Rc[:, 4] @ M @ Rc[:, 4], polar, rtol=1e-13)
    # No inertial coupling between translation and tilt about the centre, nor between the planes.
    off = Rc.T @ M @ Rc - np.diag(np.diag(Rc.T @ M @ Rc))
    assert np.abs(off).max() < 1e-12 * mass
    # Gyroscopic coupling of the rigid tilts: (tilt about x)ᵀ G (tilt about y) = +ρJL, the shaft's polar
    # moment, with the same sign as a disk's G[θx, θy] = +Jp (MODEL.md §4).
    np.testing.assert_allclose(Rc[:, 3] @ G @ Rc[:, 2], polar, rtol=1e-12)
    # Translations carry no gyroscopic force.
    assert np.abs(G @ Rc[:, 0]).max() < 1e-14 * polar
    assert np.abs(G @ Rc[:, 1]).max() < 1e-14 * polar


def test_x_and_y_planes_identical() -> None:
    """The y-z plane is the x-z plane conjugated by T4 = diag(1, −1, 1, −1): identical frequencies."""
    M, K, _ = assemble_shaft(14, 0.05, E, G_S, RHO, D, KAPPA_COWPER)
    ix = x_plane(15)
    iy = np.array([dof(n, k) for n in range(1, 16) for k in (1, 2)])
    fx = sla.eigh(K[np.ix_(ix, ix)], M[np.ix_(ix, ix)], eigvals_only=True)
    fy = sla.eigh(K[np.ix_(iy, iy)], M[np.ix_(iy, iy)], eigvals_only=True)
    np.testing.assert_allclose(fx[2:], fy[2:], rtol=1e-10)
    # And the planes are uncoupled in M and K.
    assert np.abs(K[np.ix_(ix, iy)]).max() == 0.0
    assert np.abs(M[np.ix_(ix, iy)]).max() == 0.0
