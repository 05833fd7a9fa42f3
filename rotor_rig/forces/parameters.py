"""`ForceParameters`: the force-law parameters a run may change, kept apart from the built model.

The reduced model (`rotor_rig.reduced_model.ReducedModel`) depends only on the structure: shaft, disks'
mass and inertia, Rayleigh damping, gravity, torsion and the attachment nodes of bearings and rub (the
Craig–Bampton basis keeps those nodes physical; no bearing stiffness is assembled into K). The laws acting
on those nodes — oil film or linear support, rub contact, unbalance — take their numbers from a
`ForceParameters`, as MuJoCo keeps mjData out of mjModel: one reduced model then serves a whole
eccentricity, gap or stiffness sweep, and `Simulator.set_parameters` can change a law between chunks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import BearingConfig, RigConfig, RubConfig


@dataclass(frozen=True, slots=True)
class Unbalance:
    """One unbalance: ``moment`` = m e (kg m) at ``node``, angular position ``phase_rad`` at φ = 0."""

    node: int
    moment: float
    phase_rad: float


@dataclass(frozen=True)
class ForceParameters:
    """Parameters of the bearing, rub and unbalance force laws (MODEL.md §6.1, §8, §9).

    Attributes
    ----------
    bearing : BearingConfig
        Oil-film or linear-support parameters; ``bearing.nodes`` must be the model's.
    rub : RubConfig
        Rub contact parameters; ``rub.node`` must be the model's.
    unbalances : tuple of Unbalance
        One per disk: moment m e (kg m) and phase.
    ramp_term : bool
        Whether the Ω̇ term of the unbalance acts on speed ramps.
    rub_radius_m : float
        Friction-torque arm at the rub node (m): the radius of the disk there, else the shaft's.
    """

    bearing: BearingConfig
    rub: RubConfig
    unbalances: tuple[Unbalance, ...]
    ramp_term: bool
    rub_radius_m: float

    @classmethod
    def from_config(cls, cfg: RigConfig) -> ForceParameters:
        """The force parameters of a validated configuration."""
        unbalances = []
        for disk in (cfg.disk1, cfg.disk2):
            mass = disk.mass if cfg.unbalance.law == "disk_mass" else disk.unbalance_mass
            unbalances.append(Unbalance(disk.node, mass * disk.eccentricity, np.deg2rad(disk.phase_deg)))
        r = cfg.rub
        rub_disk = cfg.disk2 if cfg.disk2.node == r.node else cfg.disk1 if cfg.disk1.node == r.node else None
        rub_radius = rub_disk.radius if rub_disk is not None else cfg.shaft.diameter / 2
        return cls(bearing=cfg.bearing, rub=r, unbalances=tuple(unbalances),
                   ramp_term=bool(cfg.unbalance.ramp_term), rub_radius_m=float(rub_radius))


__all__ = ["ForceParameters", "Unbalance"]
