"""Which configuration keys a fault schedule may change during a run (MODEL.md §16).

Run-time keys are parameters of the force laws (`rotor_rig.forces.parameters.ForceParameters`): one reduced
model serves every value, so they can step or ramp between integrator steps. Build-time keys shape the
reduced model itself (a flexible stator's ring adds coordinates, a crack's element becomes boundary DOFs of
the reduction): they are set before a run (``--set``) and never scheduled.
"""

from __future__ import annotations

from ..errors import ConfigError

# Keys a schedule may change, each a float of the configuration (its range and unit are the config's).
RUNTIME_FAULT_KEYS: tuple[str, ...] = (
    "stator.offset_x",
    "stator.offset_y",
    "rub.clearance",
    "rub.stiffness",
    "rub.friction",
    "disk1.eccentricity",
    "disk1.phase_deg",
    "disk2.eccentricity",
    "disk2.phase_deg",
    "bearing1.preload_n",
    "bearing1.preload_angle_deg",
    "bearing2.preload_n",
    "bearing2.preload_angle_deg",
    "crack.stiffness_loss",
)

# Fault keys that only --set can give, with the reason a schedule refuses them.
BUILD_TIME_KEYS: dict[str, str] = {
    "stator.mass": "a flexible stator's mass is part of the reduced model",
    "stator.stiffness": "a flexible stator's support adds coordinates to the reduced model",
    "stator.damping": "a flexible stator's damping is part of the reduced model",
    "crack.element": "the cracked element's DOFs are boundary DOFs of the reduction",
    "crack.angle_deg": "the crack's position on the shaft is part of the model",
}


def check_schedulable(key: str, value: object = None) -> None:
    """Raise `ConfigError` naming ``key`` unless a fault schedule may change it."""
    if key in RUNTIME_FAULT_KEYS:
        return
    if key in BUILD_TIME_KEYS:
        raise ConfigError(key, value, f"not schedulable: a build-time key ({BUILD_TIME_KEYS[key]}); set it "
                                      "with --set")
    raise ConfigError(key, value, "not a key a fault schedule can change; those are: "
                                  + ", ".join(RUNTIME_FAULT_KEYS))


__all__ = ["BUILD_TIME_KEYS", "RUNTIME_FAULT_KEYS", "check_schedulable"]
