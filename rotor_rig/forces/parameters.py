"""`ForceParameters`: the force-law parameters a run may change, kept apart from the built model.

The reduced model (`rotor_rig.reduced_model.ReducedModel`) depends only on the structure: shaft, disks'
mass and inertia, Rayleigh damping, gravity, torsion, the attachment nodes of bearings and rub (the
Craig–Bampton basis keeps those nodes physical; no bearing stiffness is assembled into K), a flexible
stator's ring and a crack's element. The laws acting on those nodes — oil film or linear support, journal
preload, rub contact against a possibly offset stator, unbalance, the crack's stiffness loss (MODEL.md §16)
— take their numbers from a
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
    stator_offset_m : tuple of float
        Rest position (x, y) of the stator centre in the rub plane (m), MODEL.md §16.1.
    preloads_n : tuple of (float, float)
        Static force (Fx, Fy) on each journal (N), bearing 1 then bearing 2, MODEL.md §16.5.
    crack_loss : float
        The crack's stiffness loss β when open (MODEL.md §16.6); acts only on a model built with a crack.
    """

    bearing: BearingConfig
    rub: RubConfig
    unbalances: tuple[Unbalance, ...]
    ramp_term: bool
    rub_radius_m: float
    stator_offset_m: tuple[float, float] = (0.0, 0.0)
    preloads_n: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    crack_loss: float = 0.0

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
        journals = (cfg.bearing1, cfg.bearing2)
        preloads = tuple(preload_vector(j.preload_n, j.preload_angle_deg) for j in journals)
        return cls(bearing=cfg.bearing, rub=r, unbalances=tuple(unbalances),
                   ramp_term=bool(cfg.unbalance.ramp_term), rub_radius_m=float(rub_radius),
                   stator_offset_m=(cfg.stator.offset_x, cfg.stator.offset_y),
                   preloads_n=preloads,  # type: ignore[arg-type]
                   crack_loss=cfg.crack.stiffness_loss)


def preload_vector(magnitude_n: float, angle_deg: float) -> tuple[float, float]:
    """(Fx, Fy) of a radial force of ``magnitude_n`` at ``angle_deg`` from +x towards +y."""
    a = np.deg2rad(angle_deg)
    return float(magnitude_n * np.cos(a)), float(magnitude_n * np.sin(a))


__all__ = ["ForceParameters", "Unbalance", "preload_vector"]
