"""Linear rotordynamics of the full model: static equilibrium, modes, Campbell data, critical speeds and
the linear unbalance response (MODEL.md §5.3, §9.4, §9.6, §15.3–§15.5).

With ``bearing.model = "capone"`` the supports are the oil-film coefficients linearised at the static
equilibrium of each speed; with ``"linear"`` they are the isotropic spring/damper of the config.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .config import BearingConfig
from .errors import ConfigError
from .fe.assembly import X, Y, dof
from .forces.capone import StaticEquilibrium, capone_static_equilibrium, linearized_coefficients
from .forces.parameters import ForceParameters
from .model import RotorModel
from .speed import RPM


@dataclass(frozen=True)
class BearingState:
    """Static journal position and linearised coefficients of one bearing at one speed."""

    node: int
    load_n: float
    x: float
    y: float
    eccentricity_ratio: float
    K: np.ndarray
    C: np.ndarray


def bearing_states(model: RotorModel, speed_rpm: float, *, bearing: BearingConfig | None = None,
                   preloads: Sequence[tuple[float, float]] | None = None) -> list[BearingState]:
    """Static equilibrium and linearised K, C of each bearing at ``speed_rpm`` (MODEL.md §9.4, §9.6).

    ``bearing`` replaces the model's configured bearing parameters (a run's `ForceParameters.bearing`),
    ``preloads`` its journal preloads (Fx, Fy) in N (default: ``bearing1``/``bearing2`` of the config).
    A preload is applied at the journal itself, so it does not bend the shaft: each film carries its
    share of the weight plus its preload (MODEL.md §16.5). The short-bearing film is isotropic, so its
    equilibrium under a load in any direction is the §9.4 one for the load's magnitude, turned with it.
    """
    b = model.config.bearing if bearing is None else bearing
    if preloads is None:
        preloads = ForceParameters.from_config(model.config).preloads_n
    loads = model.static_bearing_loads()
    out = []
    for node, w, (px, py) in zip(model.bearing_nodes, loads, preloads, strict=True):
        # The static force on the journal: weight share w along -y plus the preload.
        lx, ly = px, py - w
        if b.model == "linear":
            k, c = b.linear_stiffness, b.linear_damping
            out.append(BearingState(node, float(w), lx / k, ly / k, math.hypot(lx, ly) / k / b.clearance,
                                    k * np.eye(2), c * np.eye(2)))
            continue
        if speed_rpm <= 0:
            raise ConfigError("--speed-rpm", speed_rpm,
                              "the oil film needs a speed > 0 rpm (capone bearings)")
        omega = speed_rpm * RPM
        if px == 0.0 and py == 0.0:
            eq = _film_equilibrium(b, node, float(w), speed_rpm)
            x, y = eq.x, eq.y
        else:
            eq = _film_equilibrium(b, node, math.hypot(lx, ly), speed_rpm, preloaded=True)
            turn = math.atan2(ly, lx) + 0.5 * math.pi  # from the -y load of §9.4 to this load's direction
            x = eq.x * math.cos(turn) - eq.y * math.sin(turn)
            y = eq.x * math.sin(turn) + eq.y * math.cos(turn)
        K, C = linearized_coefficients(x, y, omega, b.viscosity, b.radius, b.length, b.clearance,
                                       b.eps_max)
        out.append(BearingState(node, float(w), x, y, eq.eccentricity_ratio, K, C))
    return out


def _film_equilibrium(b: BearingConfig, node: int, load_n: float, speed_rpm: float, *,
                      preloaded: bool = False) -> StaticEquilibrium:
    """`capone_static_equilibrium` of one bearing; a load the film cannot carry is a ConfigError naming the
    key to change (the force law's ValueError knows only its arguments)."""
    if preloaded:
        try:
            return capone_static_equilibrium(load_n, speed_rpm * RPM, b.viscosity, b.radius, b.length,
                                             b.clearance)
        except (ValueError, ArithmeticError) as exc:
            raise ConfigError(f"bearing{list(b.nodes).index(node) + 1}.preload_n", load_n,
                              f"a preload the film of node {node} carries at {speed_rpm:g} rpm "
                              f"({' '.join(str(exc).split())}): lower it, or raise the speed or "
                              "bearing.viscosity") from None
    if not load_n >= 0.0:  # also NaN
        raise ConfigError("bearing.nodes", list(b.nodes),
                          f"bearing nodes that carry the rotor from below: node {node} would have to pull "
                          f"it down (static load {load_n:.4g} N), which the film's static solution cannot")
    try:
        return capone_static_equilibrium(load_n, speed_rpm * RPM, b.viscosity, b.radius, b.length,
                                         b.clearance)
    except (ValueError, ArithmeticError) as exc:
        raise ConfigError("bearing.viscosity", b.viscosity,
                          f"a film that carries the static load {load_n:.4g} N of node {node} at "
                          f"{speed_rpm:g} rpm ({' '.join(str(exc).split())}): raise bearing.viscosity, "
                          "bearing.length or the speed, or lower the weight") from None


def _support_matrices(model: RotorModel, states: Sequence[BearingState]) -> tuple[np.ndarray, np.ndarray]:
    Kb = np.zeros_like(model.K)
    Cb = np.zeros_like(model.K)
    for s in states:
        idx = [dof(s.node, X), dof(s.node, Y)]
        Kb[np.ix_(idx, idx)] += s.K
        Cb[np.ix_(idx, idx)] += s.C
    return Kb, Cb


def static_deflection(model: RotorModel, speed_rpm: float, *, bearing: BearingConfig | None = None,
                      preloads: Sequence[tuple[float, float]] | None = None) -> np.ndarray:
    """Static deflection q0 (full DOFs) under gravity at ``speed_rpm`` (MODEL.md §10).

    Capone bearings: the journals sit at their §9.4 equilibria and the shaft deflects between them; linear
    bearings: (K + K_b) q = F_g + preloads. ``bearing`` and ``preloads`` replace the configured ones
    (`bearing_states`).
    """
    lat = model.lateral
    b = model.config.bearing if bearing is None else bearing
    states = bearing_states(model, speed_rpm, bearing=b, preloads=preloads)
    q = np.zeros(model.n_dof)
    if b.model == "linear":
        Kb, _ = _support_matrices(model, states)
        Kl = (model.K + Kb)[np.ix_(lat, lat)]
        f = model.f_gravity.copy()
        pre = ForceParameters.from_config(model.config).preloads_n if preloads is None else preloads
        for node, (px, py) in zip(model.bearing_nodes, pre, strict=True):
            f[dof(node, X)] += px
            f[dof(node, Y)] += py
        q[lat] = np.linalg.solve(Kl, f[lat])
        return q
    prescribed = {dof(s.node, X): s.x for s in states} | {dof(s.node, Y): s.y for s in states}
    q[lat] = solve_with_prescribed(model.K[np.ix_(lat, lat)], model.f_gravity[lat],
                                   {int(np.where(lat == g)[0][0]): v for g, v in prescribed.items()})
    return q


def solve_with_prescribed(K: np.ndarray, f: np.ndarray, prescribed: dict[int, float]) -> np.ndarray:
    """Solve K u = f for the free entries of u with some entries prescribed."""
    n = K.shape[0]
    p = np.array(sorted(prescribed), dtype=int)
    up = np.array([prescribed[i] for i in p])
    free = np.setdiff1d(np.arange(n), p)
    u = np.zeros(n)
    u[p] = up
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free] - K[np.ix_(free, p)] @ up)
    return u


@dataclass(frozen=True)
class Mode:
    """One damped mode: natural frequency (Hz, damped), damping ratio and whirl label."""

    frequency_hz: float
    damping_ratio: float
    whirl: str


def _whirl_label(vec: np.ndarray, n_nodes: int, lateral_energy: float, tol: float = 0.2) -> str:
    if lateral_energy < 0.5:
        return "torsional"
    x = vec[[dof(n, X) for n in range(1, n_nodes + 1)]]
    y = vec[[dof(n, Y) for n in range(1, n_nodes + 1)]]
    # x = Re(X e^{iωt}), y = Re(Y e^{iωt}): x ẏ − y ẋ averages to ω Im(X Ȳ); > 0 is +x → +y, the spin sense.
    spin = np.sum(np.imag(x * np.conj(y)))
    size = np.sum(np.abs(x) ** 2 + np.abs(y) ** 2) / 2
    if size == 0:
        return "torsional"
    r = spin / size
    if r > tol:
        return "forward"
    if r < -tol:
        return "backward"
    return "mixed"


def modes(model: RotorModel, speed_rpm: float, *, max_frequency_hz: float = 2000.0, damped: bool = True,
          gyroscopic: bool = True) -> list[Mode]:
    """Modes of the linearised rotor at ``speed_rpm``, sorted by frequency.

    Lateral modes come from the 60-DOF lateral model on the linearised supports, torsional modes from the
    torsion model (θz1 prescribed for an ideal drive). Overdamped (real) roots are not listed.
    """
    omega = speed_rpm * RPM
    states = bearing_states(model, speed_rpm)
    Kb, Cb = _support_matrices(model, states)
    out: list[Mode] = []
    lat = model.lateral
    for part in ("lateral", "torsion"):
        if part == "lateral":
            ix = np.ix_(lat, lat)
            M, K = model.M[ix], (model.K + Kb)[ix]
            D = (model.C + Cb)[ix] if damped else Cb[ix] * 0.0
            if gyroscopic:
                D = D + omega * model.G[ix]
        else:
            M, K, C = model.torsion_matrices()
            D = C if damped else 0.0 * C
        n = M.shape[0]
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ D]])
        lam, vec = sla.eig(A)
        for k in np.argsort(np.abs(lam)):
            lk = lam[k]
            if lk.imag <= 1e-6 * max(1.0, abs(lk)):
                continue
            f = abs(lk.imag) / (2 * np.pi)
            if f > max_frequency_hz:
                continue
            zeta = float(-lk.real / abs(lk))
            if zeta > 0.999:
                continue  # numerically split real (overdamped) root, not an oscillating mode
            if part == "lateral":
                full = np.zeros(model.n_dof, dtype=complex)
                full[lat] = vec[:n, k]
                label = _whirl_label(full, model.n_nodes, 1.0)
            else:
                label = "torsional"
            out.append(Mode(float(f), zeta, label))
    out.sort(key=lambda m: m.frequency_hz)
    return out


@dataclass(frozen=True)
class CampbellData:
    """Mode frequencies against speed; ``frequency_hz[i, k]`` is the k-th mode of kind ``whirl[i, k]``."""

    speed_rpm: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    whirl: np.ndarray


def campbell(model: RotorModel, speeds_rpm: Sequence[float], *, n_modes: int = 8, damped: bool = True,
             max_frequency_hz: float = 2000.0) -> CampbellData:
    """Campbell data: the lowest ``n_modes`` lateral/torsional modes at each speed (NaN where fewer)."""
    speeds = np.asarray(speeds_rpm, dtype=float)
    f = np.full((len(speeds), n_modes), np.nan)
    z = np.full((len(speeds), n_modes), np.nan)
    w = np.full((len(speeds), n_modes), "", dtype=object)
    for i, s in enumerate(speeds):
        ms = modes(model, s, damped=damped, max_frequency_hz=max_frequency_hz)[:n_modes]
        for k, m in enumerate(ms):
            f[i, k], z[i, k], w[i, k] = m.frequency_hz, m.damping_ratio, m.whirl
    return CampbellData(speeds, f, z, w)


def critical_speeds(model: RotorModel, speed_range_rpm: tuple[float, float] = (200.0, 12000.0), *,
                    order: float = 1.0, n_grid: int = 120, damped: bool = True,
                    max_frequency_hz: float = 2000.0, max_damping_ratio: float = 0.3) -> list[dict]:
    """Speeds where a forward lateral mode crosses the ``order``·X line of the Campbell diagram.

    Sign changes of f_k(Ω) − order·Ω/2π on a grid over the forward modes, refined by bisection. Modes
    damped beyond ``max_damping_ratio`` are not resonances one can run into (the b·K-overdamped FE modes,
    split by gyroscopics, would otherwise register as crossings), so they are left out.
    """
    lo, hi = speed_range_rpm
    grid = np.linspace(lo, hi, n_grid)

    def forward(s: float) -> list[float]:
        return [m.frequency_hz for m in modes(model, s, damped=damped, max_frequency_hz=max_frequency_hz)
                if m.whirl == "forward" and m.damping_ratio < max_damping_ratio]

    table = [forward(s) for s in grid]
    n_fw = min(len(t) for t in table)
    out = []
    for k in range(n_fw):
        g = np.array([t[k] - order * s / 60.0 for t, s in zip(table, grid, strict=True)])
        for i in np.where(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]:
            a, b, ga = grid[i], grid[i + 1], g[i]
            for _ in range(40):
                m = 0.5 * (a + b)
                fm = forward(m)
                gm = (fm[k] if len(fm) > k else np.nan) - order * m / 60.0
                if np.sign(gm) == np.sign(ga):
                    a, ga = m, gm
                else:
                    b = m
                if b - a < 0.01:
                    break
            s = 0.5 * (a + b)
            out.append({"speed_rpm": float(s), "frequency_hz": float(order * s / 60.0), "mode": k + 1,
                        "whirl": "forward", "order": order})
    out.sort(key=lambda d: d["speed_rpm"])
    return out


def unbalance_response(model: RotorModel, speeds_rpm: Sequence[float], nodes: Sequence[int]) -> np.ndarray:
    """Steady 1X response (semi-major axis of the orbit, m) of ``nodes`` to the configured unbalance.

    Linearised supports at each speed; F = m e Ω² (1, −i) e^{iφ} at each disk node (MODEL.md §6.1).
    Returns an array of shape (len(speeds), len(nodes)).
    """
    lat = model.lateral
    ix = np.ix_(lat, lat)
    out = np.zeros((len(speeds_rpm), len(nodes)))
    pos = {g: i for i, g in enumerate(lat)}
    for i, s in enumerate(speeds_rpm):
        w = s * RPM
        Kb, Cb = _support_matrices(model, bearing_states(model, s))
        Z = (model.K + Kb)[ix] - w**2 * model.M[ix] + 1j * w * ((model.C + Cb)[ix] + w * model.G[ix])
        F = np.zeros(len(lat), dtype=complex)
        for u in model.unbalances:
            F[pos[dof(u.node, X)]] += u.moment * w**2 * np.exp(1j * u.phase_rad)
            F[pos[dof(u.node, Y)]] += -1j * u.moment * w**2 * np.exp(1j * u.phase_rad)
        q = np.linalg.solve(Z, F)
        for j, n in enumerate(nodes):
            a, b = q[pos[dof(n, X)]], q[pos[dof(n, Y)]]
            out[i, j] = np.sqrt((abs(a) ** 2 + abs(b) ** 2 + abs(a * a + b * b)) / 2)
    return out
