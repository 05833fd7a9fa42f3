"""`RotorModel`: the constant description of the rotor (the analogue of MuJoCo's mjModel).

`build_model(cfg)` turns a validated `RigConfig` into read-only matrices of the full FE model
(MODEL.md §5): 5 DOF per node, no bearing stiffness in K (the oil film carries the shaft), Rayleigh C,
gravity and the attachment nodes of bearings and rub: the structure only. The force laws' numbers (bearing,
rub, unbalance) are a separate `rotor_rig.forces.parameters.ForceParameters`, and everything that changes
in time lives in the solver's state, never here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arrays import readonly
from .config import RigConfig
from .fe.assembly import (
    add_disk,
    assemble_shaft,
    dof,
    gravity_load,
    lateral_dofs,
    rayleigh_damping,
    torsional_dofs,
)
from .fe.shaft import shaft_element_matrices, shear_coefficient
from .forces.parameters import ForceParameters, Unbalance


@dataclass(frozen=True)
class RotorModel:
    """Full finite-element model of the dual-disk rotor.

    Attributes
    ----------
    config : RigConfig
        The configuration it was built from.
    M, K, G, C : numpy.ndarray
        Global mass, stiffness, gyroscopic and damping matrices (n_dof × n_dof, read-only). The equation
        of motion is M q̈ + (C + Ω G) q̇ + K q = F (MODEL.md §10).
    f_gravity : numpy.ndarray
        Consistent gravity load (N, N m).
    z : numpy.ndarray
        Axial node positions (m).
    bearing_nodes : tuple of int
    rub_node : int
    """

    config: RigConfig
    M: np.ndarray
    K: np.ndarray
    G: np.ndarray
    C: np.ndarray
    f_gravity: np.ndarray
    z: np.ndarray
    bearing_nodes: tuple[int, ...]
    rub_node: int

    @property
    def unbalances(self) -> tuple[Unbalance, ...]:
        """The configured unbalance (a force parameter of ``config``, for the linear analyses)."""
        return ForceParameters.from_config(self.config).unbalances

    @property
    def n_nodes(self) -> int:
        return len(self.z)

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def lateral(self) -> np.ndarray:
        """Indices of the lateral DOFs."""
        return lateral_dofs(self.n_nodes)

    @property
    def torsional(self) -> np.ndarray:
        """Indices of the θz DOFs that are free (θz at node 1 is dropped for an ideal speed drive)."""
        t = torsional_dofs(self.n_nodes)
        return t[1:] if self.config.torsion.drive == "ideal" else t

    def torsion_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M, K, C restricted to the free torsional DOFs, with the drive coupling spring if configured."""
        t = self.torsional
        Mt = self.M[np.ix_(t, t)].copy()
        Kt = self.K[np.ix_(t, t)].copy()
        if self.config.torsion.drive == "coupling":
            Kt[0, 0] += self.config.torsion.coupling_stiffness
        d = self.config.damping
        return Mt, Kt, d.rayleigh_a * Mt + d.rayleigh_b * Kt

    def total_mass(self) -> float:
        """Rotor mass from M (kg): rigid translation along x."""
        r = np.zeros(self.n_dof)
        r[0::5] = 1.0
        return float(r @ self.M @ r)

    def static_bearing_loads(self) -> np.ndarray:
        """Vertical loads (N, positive = weight carried) at the bearing nodes, from statics.

        Statically determinate: two supports, force and moment balance of the gravity load.
        """
        (n1, n2) = self.bearing_nodes
        fy = self.f_gravity[1::5]
        mom_x = self.f_gravity[2::5]  # consistent nodal moments about x
        z1, z2 = self.z[n1 - 1], self.z[n2 - 1]
        W = -fy.sum()
        # Virtual rigid rotation y = α (z − z1), θx = −α about the first bearing: Σ F_y (z − z1) − Σ M_x.
        moment = (fy * (self.z - z1)).sum() - mom_x.sum()
        r2 = -moment / (z2 - z1)
        return np.array([W - r2, r2])


def build_model(cfg: RigConfig) -> RotorModel:
    """Assemble the full FE rotor model from a configuration.

    Parameters
    ----------
    cfg : RigConfig
        Validated configuration (see `rotor_rig.config.load_config`).

    Returns
    -------
    RotorModel
        Read-only model; bearings and rub are attached by node, not assembled into K.
    """
    s = cfg.shaft
    shear_modulus, kappa = _shear(cfg)
    M, K, G = assemble_shaft(s.n_elements, s.element_length, s.youngs_modulus, shear_modulus, s.density,
                             s.diameter, kappa)
    for disk in (cfg.disk1, cfg.disk2):
        M, G = add_disk(M, G, disk.node, disk.mass, disk.polar_inertia, disk.diametral_inertia)
    C = rayleigh_damping(M, K, cfg.damping.rayleigh_a, cfg.damping.rayleigh_b)
    z = s.element_length * np.arange(s.n_elements + 1)
    return RotorModel(
        config=cfg,
        M=readonly(M),
        K=readonly(K),
        G=readonly(G),
        C=readonly(C),
        f_gravity=readonly(gravity_load(M, cfg.gravity.g)),
        z=readonly(z),
        bearing_nodes=tuple(cfg.bearing.nodes),
        rub_node=cfg.rub.node,
    )


def _shear(cfg: RigConfig) -> tuple[float, float]:
    """Shear modulus G (Pa) of the isotropic shaft material and the section's shear coefficient κ."""
    s = cfg.shaft
    return s.youngs_modulus / (2.0 * (1.0 + s.poisson)), shear_coefficient(s.poisson, s.shear_formula)


def shaft_element_stiffness(cfg: RigConfig) -> np.ndarray:
    """The 10×10 stiffness of one shaft element (the shaft is uniform: every element's is this one)."""
    s = cfg.shaft
    shear_modulus, kappa = _shear(cfg)
    return shaft_element_matrices(s.youngs_modulus, shear_modulus, s.density, s.diameter, s.element_length,
                                  kappa)[1]


__all__ = ["RotorModel", "Unbalance", "build_model", "dof", "shaft_element_stiffness"]
