"""The kernel's factored crack terms against the expanded model data (MODEL.md §16.6).

`kernel.crack_force` applies β f Lᵀ Kb L to the element's coordinates as three small products, and
`kernel.crack_stiffness_rows` gives β f Kb L for the Jacobian. Both are checked against the 8 × 8 form the
reduced model stores, β f (K0 + cos 2θ Kc + sin 2θ Ks) (`ReducedModel.crack_stiffness`), and the phase rate
against a central difference of that form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.model import build_model
from rotor_rig.reduced_model import crack_bending_block, reduce_model
from rotor_rig.solver import kernel as kn


@pytest.fixture(scope="module")
def cracked():
    return reduce_model(build_model(load_config(overrides=["crack.element=8", "crack.stiffness_loss=0.3",
                                                           "crack.angle_deg=35"])))


def _params(beta: float, gamma: float, open_angle: float) -> np.ndarray:
    fp = np.zeros(kn.FP_SIZE)
    fp[kn.FP_CRACK_ON], fp[kn.FP_CRACK_LOSS] = 1.0, beta
    kn.set_crack_angles(fp, gamma, open_angle)
    return fp


def _dense(red, fp: np.ndarray, phi: float) -> np.ndarray:
    theta = phi + fp[kn.FP_CRACK_GAMMA]
    f = 0.5 * (1.0 + math.cos(theta - fp[kn.FP_CRACK_OPEN]))
    K0, Kc, Ks = red.crack_stiffness
    return fp[kn.FP_CRACK_LOSS] * f * (K0 + math.cos(2 * theta) * Kc + math.sin(2 * theta) * Ks)


def _plane_map(theta: float) -> np.ndarray:
    """L(θ) (4 × 8): the element's (x, y, θx, θy) at both nodes to (u, u') in the crack normal's plane."""
    c, s = math.cos(theta), math.sin(theta)
    L = np.zeros((4, 8))
    for node in range(2):
        o = 4 * node
        L[2 * node, o], L[2 * node, o + 1] = c, s  # u = cos θ x + sin θ y
        L[2 * node + 1, o + 3], L[2 * node + 1, o + 2] = c, -s  # u' = cos θ θy − sin θ θx
    return L


@pytest.mark.parametrize("phi", [0.0, 0.4, 1.9, 3.3, 5.7])
def test_factored_crack_force_and_rate_equal_the_expanded_matrix(cracked, phi: float) -> None:
    red = cracked
    fp = _params(0.3, math.radians(35.0), red.crack_open_angle_rad)
    KB = crack_bending_block(red.crack_stiffness)
    cidx = np.array(red.crack_index, dtype=np.int64)
    z = np.random.default_rng(3).standard_normal(2 * red.n_lateral) * 1e-4
    q = z[cidx]
    out, dout = np.empty(8), np.empty(8)
    kn.crack_force(math.cos(phi), math.sin(phi), KB, fp, z, cidx, out, dout, True)
    expect = _dense(red, fp, phi) @ q
    scale = np.abs(expect).max()
    assert scale > 0
    np.testing.assert_allclose(out, expect, rtol=0, atol=1e-12 * scale)
    d = 1e-5
    rate = (_dense(red, fp, phi + d) - _dense(red, fp, phi - d)) @ q / (2 * d)
    np.testing.assert_allclose(dout, rate, rtol=0, atol=1e-7 * np.abs(rate).max())

    # The Jacobian's factor: Lᵀ (β f Kb L) is the stiffness itself.
    M = np.empty((4, 8))
    kn.crack_stiffness_rows(math.cos(phi), math.sin(phi), KB, fp, M)
    L = _plane_map(phi + fp[kn.FP_CRACK_GAMMA])
    dense = _dense(red, fp, phi)
    np.testing.assert_allclose(L.T @ M, dense, rtol=0, atol=1e-12 * np.abs(dense).max())


def test_bending_block_is_the_element_block_the_model_expands(cracked) -> None:
    """Kb recovered from [K0, Kc, Ks] rebuilds them: the kernel applies the same stiffness."""
    K0, Kc, Ks = cracked.crack_stiffness
    Kb = crack_bending_block(cracked.crack_stiffness)
    assert Kb.shape == (4, 4) and Kb.flags.c_contiguous and Kb.flags.writeable
    np.testing.assert_allclose(Kb, Kb.T, rtol=1e-12)
    assert np.all(np.linalg.eigvalsh(Kb) > -1e-6 * np.abs(Kb).max())  # a free beam element: semi-definite
    theta = 0.7
    L = _plane_map(theta)
    np.testing.assert_allclose(L.T @ Kb @ L, K0 + math.cos(2 * theta) * Kc + math.sin(2 * theta) * Ks,
                               rtol=0, atol=1e-12 * np.abs(Kb).max())
