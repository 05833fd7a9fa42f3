"""The exact modal torsion step against a tightly integrated ODE (scipy DOP853), incl. overdamped modes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotor_rig.solver.kernel import torsion_step


@pytest.mark.parametrize("f_hz, zeta", [(73.2, 0.01), (195.8, 0.02), (4634.0, 0.15), (30000.0, 1.7),
                                        (500.0, 1.0)])
def test_torsion_step_matches_ode(f_hz, zeta):
    w = 2 * np.pi * f_hz
    w2, c, g = np.array([w * w]), np.array([2 * zeta * w]), np.array([0.7])
    theta, dtheta = np.array([1e-5]), np.array([-3e-3])
    h, m0, m1 = 2e-4, 0.4, -0.1

    def f(s, y):
        torque = m0 + (m1 - m0) * s / h
        return [y[1], -w2[0] * y[0] - c[0] * y[1] + g[0] * torque]

    ref = solve_ivp(f, (0, h), [theta[0], dtheta[0]], method="DOP853", rtol=1e-12, atol=1e-18).y[:, -1]
    torsion_step(theta, dtheta, h, m0, m1, w2, c, g)
    assert theta[0] == pytest.approx(ref[0], rel=1e-7, abs=1e-15)
    assert dtheta[0] == pytest.approx(ref[1], rel=1e-7, abs=1e-12)
