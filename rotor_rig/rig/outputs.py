"""What the rig puts out for one chunk, as library objects: `chunk_outputs` is the one place it is computed.

Per chunk the simulator node publishes a probe block, the keyphasor instants, the speed state at the chunk's
last sample, the ground truth (rub maxima over the chunk, bearings, the fault parameters in force and the
stator's position at its end) and the clock at the chunk's end; the scenario writer writes the same into a
bag. `nodes/convert.py` maps these objects to and from messages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import RigConfig
from ..forces.parameters import Unbalance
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
class FaultState:
    """The fault parameters in force at a chunk's last sample (MODEL.md §16: what a fault schedule changes),
    and where the stator is then.

    Attributes
    ----------
    stator_xy_m : tuple of float
        Stator centre (x, y) (m): its rest offset, or where a flexible stator has moved to.
    stator_offset_m : tuple of float
        The stator's rest offset in force, ``stator.offset_x``, ``stator.offset_y`` (m).
    rub_clearance_m, rub_stiffness, rub_friction : float
        ``rub.clearance`` (m), ``rub.stiffness`` (N/m^1.5, Hertz contact) and ``rub.friction`` (-) in force.
    unbalances : tuple of rotor_rig.forces.parameters.Unbalance
        Each disk's unbalance in force: node, moment m e (kg m), angle at shaft phase 0 (rad).
    preloads_n : tuple of (float, float)
        Static force (Fx, Fy) on each journal in force (N), in the order of ``bearing.nodes``.
    crack_element : int
        The cracked element (1-based; 0: no crack), fixed for the model.
    crack_loss : float
        ``crack.stiffness_loss`` in force (-); acts only with a crack.
    """

    stator_xy_m: tuple[float, float]
    stator_offset_m: tuple[float, float]
    rub_clearance_m: float
    rub_stiffness: float
    rub_friction: float
    unbalances: tuple[Unbalance, ...]
    preloads_n: tuple[tuple[float, float], ...]
    crack_element: int
    crack_loss: float


@dataclass(frozen=True)
class GroundTruth:
    """What only the simulation knows, per chunk (/rig/ground_truth), stamped ``t_s`` (s); ``faults``: the
    fault parameters and the stator's position at the chunk's end (None where not known)."""

    t_s: float
    rub: RubContact | None
    bearings: tuple[BearingState, ...]
    faults: FaultState | None = None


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
    truth = GroundTruth(t_last, contact, tuple(bearings), fault_state(sim, chunk, cfg))
    return RigOutputs(float(sim.t_s), setup.block(sim, chunk), keyphasor_times(chunk), speed, truth)


def fault_state(sim: Simulator, chunk: Chunk, cfg: RigConfig) -> FaultState:
    """The fault parameters in force at the last sample of ``chunk`` (not empty), and the stator's centre
    there."""
    p = sim.parameters_at_end(chunk)
    sx, sy = sim.stator_xy(chunk)
    return FaultState(stator_xy_m=(float(sx[-1]), float(sy[-1])),
                      stator_offset_m=(float(p.stator_offset_m[0]), float(p.stator_offset_m[1])),
                      rub_clearance_m=float(p.rub.clearance), rub_stiffness=float(p.rub.stiffness),
                      rub_friction=float(p.rub.friction), unbalances=tuple(p.unbalances),
                      preloads_n=tuple((float(fx), float(fy)) for fx, fy in p.preloads_n),
                      crack_element=int(cfg.crack.element), crack_loss=float(p.crack_loss))
