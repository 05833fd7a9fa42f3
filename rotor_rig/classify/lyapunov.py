"""Largest Lyapunov exponent of a map by the two-trajectory method (Benettin et al. 1980; MODEL.md §12.5 2c).

A reference trajectory and a neighbour d0 away are iterated side by side; every ``renorm_every``
iterations their separation d is measured, log(d / d0) is accumulated, and the neighbour is pulled back to
distance d0 along the current separation. The separation vector thereby aligns with the most expanding
direction, and the mean log growth per iteration converges to λ1.

The map is any ``step(x) -> x_next`` over a state vector: the logistic or Hénon map, a stroboscopic map
of a forced oscillator, or a once-per-revolution map of the rotor built from ``Simulator.snapshot`` /
``restore`` (a wrapper that sets the lateral state, advances one revolution and returns the new state).

References
----------
G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, "Lyapunov characteristic exponents for smooth
dynamical systems and for Hamiltonian systems; a method for computing all of them", Meccanica 15 (1980)
9–20 (Part 1: theory) and 21–30 (Part 2: numerical application).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["largest_lyapunov"]


def _checked(x: np.ndarray, shape: tuple[int, ...], k: int, which: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape != shape:
        raise ValueError(f"step returned shape {x.shape} for the {which} trajectory, expected {shape}")
    if not np.all(np.isfinite(x)):
        raise FloatingPointError(f"step returned a non-finite state for the {which} trajectory at "
                                 f"iteration {k}; the orbit left the map's domain (reduce d0?)")
    return x


def _perturbed(x: np.ndarray, delta: np.ndarray, d0: float) -> np.ndarray:
    y = x + delta
    if np.array_equal(y, x):
        raise ValueError(f"d0 = {d0:g} is lost to rounding at |x| = {np.max(np.abs(x)):.3g}: raise d0 or "
                         "pass a scale of the size of the state")
    return y


def largest_lyapunov(step: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, n_iter: int,
                     d0: float = 1e-9, renorm_every: int = 1, *, n_transient: int = 0,
                     scale: np.ndarray | None = None) -> float:
    """Largest Lyapunov exponent λ1 of the map ``step``, per iteration.

    Parameters
    ----------
    step : callable
        ``step(x) -> x_next``, x a 1-D float array of n state variables. It must be a pure function of x
        (the two trajectories are advanced by alternate calls). A scalar map takes and returns shape (1,).
    x0 : numpy.ndarray
        Initial state, shape (n,) (a scalar is taken as shape (1,)). Start on or near the attractor, or
        set ``n_transient``.
    n_iter : int
        Iterations over which λ1 is averaged; the statistical error falls like 1/√n_iter.
    d0 : float
        Separation of the neighbour, measured in the scaled norm ‖(y − x) / scale‖. Small enough to stay
        linear, large enough to stay clear of rounding in ``step`` (1e-9 with a state of order 1).
    renorm_every : int
        Iterations between renormalisations; 1 is right for a map (the rig renormalises every revolution).
    n_transient : int
        Iterations of the reference alone before measuring, to settle on the attractor.
    scale : numpy.ndarray, optional
        Positive per-variable scale, shape (n,), so that variables of different units weigh alike, e.g.
        the orbit size of each displacement and of each velocity for the rotor: then ``d0`` is relative.
        Default: all ones.

    Returns
    -------
    float
        λ1 per iteration (nats): Σ log(d_k / d0) / n_iter. Positive means chaos; MODEL.md §12.5 counts
        λ1 > 0.01 per revolution as chaotic. For the logistic map at r = 4, λ1 = ln 2.

    Raises
    ------
    ValueError
        If an argument is out of range, ``step`` returns the wrong shape, or the perturbation d0 is below
        the rounding of the state (the trajectory ran off to very large values).
    FloatingPointError
        If ``step`` returns NaN or infinity.

    Notes
    -----
    When both trajectories land on the same floating-point state (a superstable orbit contracts a
    separation of 1e-9 below rounding in one step), the separation is taken at the rounding floor,
    min(eps·(1 + ‖x / scale‖), d0), and the neighbour is re-seeded along the initial direction. Exponents
    below about log(eps / d0) per iteration are therefore not resolved: such an orbit reads as strongly
    negative rather than −∞.
    """
    for name, v, lo in (("n_iter", n_iter, 1), ("renorm_every", renorm_every, 1),
                        ("n_transient", n_transient, 0)):
        if int(v) != v or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    if not (np.isfinite(d0) and d0 > 0.0):
        raise ValueError(f"d0 must be a finite number > 0, got {d0!r}")
    x = np.atleast_1d(np.asarray(x0, dtype=float)).copy()
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be a finite 1-D state vector, got {np.shape(x0)}")
    w = np.ones_like(x) if scale is None else np.asarray(scale, dtype=float)
    if w.shape != x.shape or not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError(f"scale must be positive and finite with shape {x.shape}, got {np.shape(scale)}")

    shape = x.shape
    for k in range(int(n_transient)):
        x = _checked(step(x), shape, k, "reference")
    # A fixed direction (all variables alike in the scaled norm) keeps the estimate deterministic; it aligns
    # with the most expanding direction within a few iterations.
    u = np.full(shape, 1.0 / np.sqrt(x.size))
    y = _perturbed(x, d0 * w * u, d0)
    eps = np.finfo(float).eps
    total = 0.0
    n_iter = int(n_iter)
    for k in range(1, n_iter + 1):
        x = _checked(step(x), shape, k, "reference")
        y = _checked(step(y), shape, k, "neighbour")
        if k % renorm_every and k != n_iter:
            continue
        sep = (y - x) / w
        d = float(np.linalg.norm(sep))
        if d == 0.0:
            # Collapsed below rounding: count the contraction at the rounding floor, never as a growth.
            d = min(eps * (1.0 + float(np.linalg.norm(x / w))), d0)
            sep = d * u
        total += np.log(d / d0)
        y = _perturbed(x, (d0 / d) * sep * w, d0)
    return total / n_iter

