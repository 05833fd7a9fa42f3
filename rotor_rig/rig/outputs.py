"""What the rig puts out for one chunk, as library objects: `chunk_outputs` is the one place it is computed.

Per chunk the simulator node publishes a probe block, the keyphasor instants, the speed state at the chunk's
last sample, the ground truth (rub maxima over the chunk, bearings at its end) and the clock at the chunk's
end; the scenario writer writes the same into a bag. `nodes/convert.py` maps these objects to and from
messages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import RigConfig
from ..probes import ProbeBlock, ProbeSetup, keyphasor_times
from ..solver.simulator import Chunk, Simulator
from .trajectory import SpeedTrajectory


@dataclass(frozen=True)
class SpeedState:
    """The shaft's speed at one instant, and the trajectory in force (/rig/speed).

    Attributes
    ----------
    t_s : float
        Time of the state (s): the chunk's last sample.
    speed_rad_s, accel_rad_s2 : float
        Shaft speed (rad/s) and its rate of change over the last sample period (rad/s²).
    phase_rad : float
        Shaft angle (rad), unwrapped.
    setpoint_rad_s : float
        The speed profile's value at ``t_s`` (rad/s).
    mode : str
        Drive mode of the trajectory in force (``"idle"`` before the first or after its end).
    trajectory_sequence : int
        Sequence number of that trajectory (0: none).
    trajectory_applied_s : float
        When it took effect (s): its start, or later when it arrived late.
    """

    t_s: float
    speed_rad_s: float
    accel_rad_s2: float
    phase_rad: float
    setpoint_rad_s: float
    mode: str
    trajectory_sequence: int = 0
    trajectory_applied_s: float = 0.0


@dataclass(frozen=True)
class RubContact:
    """Rub contact over one chunk at FE node ``node``: maxima over the chunk's samples (N, m, N m)."""

    node: int
    in_contact: bool
    normal_force_n: float
    penetration_m: float
    friction_torque_nm: float


@dataclass(frozen=True)
class BearingState:
    """A journal at the chunk's end: eccentricity ratio e/C and centre displacement x, y (m)."""

    node: int
    eccentricity_ratio: float
    x_m: float
    y_m: float


@dataclass(frozen=True)
class GroundTruth:
    """What only the simulation knows, per chunk (/rig/ground_truth), stamped ``t_s`` (s)."""

    t_s: float
    rub: RubContact | None
    bearings: tuple[BearingState, ...]


@dataclass(frozen=True)
class RigOutputs:
    """Everything the rig puts out for one chunk.

    Attributes
    ----------
    clock_s : float
        Simulation time at the chunk's end (s): the /clock value, sent last.
    block : ProbeBlock or None
        The probes' samples; None (and every field below empty) for a chunk without a sample.
    keyphasor_s : numpy.ndarray
        Keyphasor instants in the chunk (s), read-only.
    speed : SpeedState or None
    truth : GroundTruth or None
    """

    clock_s: float
    block: ProbeBlock | None
    keyphasor_s: np.ndarray
    speed: SpeedState | None
    truth: GroundTruth | None


def chunk_outputs(sim: Simulator, chunk: Chunk, setup: ProbeSetup, cfg: RigConfig,
                  trajectory: SpeedTrajectory | None, applied_s: float = 0.0) -> RigOutputs:
    """The rig's outputs for ``chunk``, just computed by ``sim``.

    Parameters
    ----------
    sim : Simulator
        The simulator that produced ``chunk`` (its profile gives the setpoint).
    chunk : Chunk
    setup : ProbeSetup
        The instrumentation (probes, noise, runout).
    cfg : RigConfig
        The configuration ``sim``'s model was built from (rub and bearing nodes).
    trajectory : SpeedTrajectory or None
        The trajectory in force (its mode and sequence go into the speed state); None: none yet.
    applied_s : float
        When ``trajectory`` took effect (s).
    """
    if len(chunk.t_s) == 0:
        return RigOutputs(float(sim.t_s), None, keyphasor_times(chunk), None, None)
    t_last = float(chunk.t_s[-1])
    w = chunk.speed_rad_s
    accel = float((w[-1] - w[-2]) * chunk.fs_hz) if len(w) > 1 else 0.0
    mode = trajectory.mode_at(t_last, applied_s) if trajectory is not None else "idle"
    speed = SpeedState(t_last, float(w[-1]), accel, float(chunk.phase_rad[-1]),
                       float(sim.profile.omega(t_last)), mode,
                       trajectory.sequence if trajectory is not None else 0, float(applied_s))
    rub = sim.contact(chunk)
    ecc = sim.eccentricity_ratios(chunk)
    bearings = []
    for i, node in enumerate(cfg.bearing.nodes):
        x, y = sim.node_xy(chunk, node)
        bearings.append(BearingState(int(node), float(ecc[-1, i]), float(x[-1]), float(y[-1])))
    contact = RubContact(int(cfg.rub.node), bool(np.any(rub.in_contact)), float(np.max(rub.normal_force_n)),
                         float(np.max(rub.penetration_m)), float(np.max(np.abs(rub.friction_torque_nm))))
    truth = GroundTruth(t_last, contact, tuple(bearings))
    return RigOutputs(float(sim.t_s), setup.block(sim, chunk), keyphasor_times(chunk), speed, truth)
