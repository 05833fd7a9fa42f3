"""Force laws acting on the rotor: oil-film bearings, linear supports and rub-impact (MODEL.md §8, §9)."""

from rotor_rig.forces.capone import (
    StaticEquilibrium,
    bushing_contact_force,
    capone_force,
    capone_static_equilibrium,
    force_scale,
    linearized_coefficients,
)
from rotor_rig.forces.linear_bearing import linear_bearing_force
from rotor_rig.forces.rub import rub_force

__all__ = [
    "StaticEquilibrium",
    "bushing_contact_force",
    "capone_force",
    "capone_static_equilibrium",
    "force_scale",
    "linear_bearing_force",
    "linearized_coefficients",
    "rub_force",
]
