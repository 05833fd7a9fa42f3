"""`RigRunner`: the rig's chunk producer, without ROS (the simulator node paces and publishes its chunks).

The run starts on an initial trajectory (start_s = 0) and splices each later one in at its start when that is
still ahead of the integrator, else from the first sample instant after the integrator's time
(`Simulator.earliest_change_s`), counted as late. So the simulated speed depends on the trajectories alone,
not on when they arrive, and a recording reproduces from its recorded applied times. Fault entries
(`rotor_rig.faults`) are added the same way: at their time if still ahead, else from the earliest change,
and the schedule in force, with the applied times, reproduces the run.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from ..config import RigConfig
from ..errors import RotorRigError
from ..faults import FaultEntry, FaultSchedule
from ..probes import ProbeSetup
from ..reduced_model import ReducedModel
from ..solver.simulator import Chunk, Simulator
from ..speed import SpeedProfile
from .outputs import RigOutputs, chunk_outputs
from .trajectory import SpeedTrajectory

STOP_TOLERANCE_S = 1e-9  # a chunk ending this close to stop_at_s is the last one


@dataclass(frozen=True)
class Splice:
    """Where a trajectory takes effect: ``applied_s`` (s), ``late_s`` after its planned start (0: on time);
    ``rejected``: why the spliced profile was refused ("" when it is in force)."""

    applied_s: float
    late_s: float
    rejected: str = ""


@dataclass(frozen=True)
class FaultSplice:
    """Where a live fault entry takes effect: ``entry`` with its applied time, ``late_s`` after the time it
    asked for (0: on time); ``rejected``: why it was refused ("" when it is scheduled)."""

    entry: FaultEntry
    late_s: float
    rejected: str = ""


class RigRunner:
    """Computes the rig's chunks ahead of their publication, in order, from one reduced model.

    Parameters
    ----------
    reduced : ReducedModel
    setup : ProbeSetup
        The instrumentation.
    cfg : RigConfig
        The configuration ``reduced`` was built from.
    chunk_s : float
        Chunk length (s).
    lookahead_chunks : int
        Chunks computed ahead of their publication (absorbs solver slow-downs and pauses of the process).
    stop_at_s : float
        No chunk past this simulation time (s); 0: run on.
    """

    def __init__(self, reduced: ReducedModel, setup: ProbeSetup, cfg: RigConfig, *, chunk_s: float,
                 lookahead_chunks: int = 10, stop_at_s: float = 0.0) -> None:
        self.reduced, self.setup, self.cfg = reduced, setup, cfg
        self.chunk_s, self.lookahead_chunks, self.stop_at_s = chunk_s, lookahead_chunks, stop_at_s
        self.sim: Simulator | None = None
        self.computed = 0  # chunks computed
        self.published = 0  # chunks handed out by `pop`
        self.late_trajectories = 0
        self.t_published_s = 0.0  # simulation time at the end of the last chunk handed out
        self.error = ""  # why the run stopped ("" while it runs)
        self.trajectory: SpeedTrajectory | None = None  # the trajectory in force
        self.applied_s = 0.0  # when it took effect
        self.faults = FaultSchedule.empty()  # the fault schedule in force, entries at their applied times
        self._ready: deque[tuple[int, RigOutputs]] = deque()
        self.last_chunk: Chunk | None = None  # the solver's chunk last computed (for offline ground truth)

    # -- trajectories ----------------------------------------------------------------------------------------
    def start(self, trajectory: SpeedTrajectory, profile: SpeedProfile | None = None,
              faults: FaultSchedule | None = None) -> None:
        """Start at t = 0 on ``trajectory`` (or on ``profile``, the exact profile it was written from), with
        the fault schedule ``faults``.

        Raises
        ------
        RotorRigError
            If the simulator refuses the start or the schedule (``error`` says why).
        """
        faults = FaultSchedule.empty() if faults is None else faults
        try:
            sim = Simulator(self.reduced, profile if profile is not None else trajectory.profile(),
                            params=faults.parameters_at(self.cfg, 0.0))
            faults.apply(sim, self.cfg)
        except RotorRigError as e:
            self.error = f"simulation stopped at t = 0.0000 s: initial trajectory rejected: {e}"
            raise
        self.sim = sim
        self.error = ""
        self.trajectory, self.applied_s = trajectory, 0.0
        self.faults = faults

    def add_fault(self, entry: FaultEntry) -> FaultSplice:
        """Schedule a live fault entry: at its time if the integrator has not reached it, else from
        `Simulator.earliest_change_s` (late). A refused entry (a key that cannot be scheduled, a value out
        of range) leaves the schedule as it was and says why."""
        sim = self._running()
        at = entry.t_s if entry.t_s >= sim.earliest_change_s else sim.earliest_change_s
        applied = FaultEntry(at, entry.key, entry.value, entry.ramp_s)
        late = at - entry.t_s if at > entry.t_s else 0.0
        schedule = self.faults.appended(applied)
        try:
            schedule.check(self.cfg)
            schedule.apply(sim, self.cfg, from_s=at)
        except (RotorRigError, ValueError) as e:
            return FaultSplice(applied, late, str(e))
        self.faults = schedule
        return FaultSplice(applied, late)

    def splice(self, trajectory: SpeedTrajectory) -> Splice:
        """Splice ``trajectory`` into the running profile: at its start if the integrator has not reached it,
        else from `Simulator.earliest_change_s` (late, delayed as a whole; counted in ``late_trajectories``
        even when the splice is then refused). A refused splice leaves the profile in force and says why.
        """
        sim = self._running()
        start = trajectory.start_s
        applied = start if start > sim.integrator_t_s else sim.earliest_change_s
        late = applied - start if applied > start else 0.0
        if late:
            self.late_trajectories += 1
        try:
            profile = sim.profile.spliced(applied, list(trajectory.knots_t_s), trajectory.knots_omega())
            sim.update_profile(profile)
        except (RotorRigError, ValueError) as e:
            return Splice(applied, late, str(e))
        self.trajectory, self.applied_s = trajectory, applied
        return Splice(applied, late)

    # -- chunks ----------------------------------------------------------------------------------------------
    @property
    def started(self) -> bool:
        return self.sim is not None

    @property
    def solver_steps(self) -> int:
        """Integrator steps taken in this run (0 before the start)."""
        return self.sim.stats.steps if self.sim is not None else 0

    @property
    def ready(self) -> int:
        """Chunks computed and not yet handed out."""
        return len(self._ready)

    @property
    def next_index(self) -> int:
        """Index of the next chunk `pop` hands out (0-based since the start)."""
        return self._ready[0][0] if self._ready else self.computed

    def at_stop(self) -> bool:
        """Whether the next chunk would pass ``stop_at_s``."""
        return self.stop_at_s > 0 and self._running().t_s >= self.stop_at_s - STOP_TOLERANCE_S

    def wants_chunk(self) -> bool:
        """Fewer than ``lookahead_chunks`` are ready and ``stop_at_s`` is not reached."""
        return len(self._ready) < self.lookahead_chunks and not self.at_stop()

    def compute(self) -> bool:
        """Compute the next chunk into the ready queue; False (nothing computed) at ``stop_at_s``.

        Raises
        ------
        RotorRigError
            A diverged or invalid run; ``error`` says why and when.
        """
        if self.at_stop():
            return False
        sim = self._running()
        try:
            chunk = sim.advance(self.chunk_s)
        except RotorRigError as e:
            self.error = f"simulation stopped at t = {sim.t_s:.4f} s: {e}"
            raise
        self.last_chunk = chunk
        self._ready.append((self.computed, chunk_outputs(sim, chunk, self.setup, self.cfg, self.trajectory,
                                                         self.applied_s)))
        self.computed += 1
        return True

    def pop(self) -> tuple[int, RigOutputs]:
        """The oldest ready chunk: its index and outputs."""
        k, outputs = self._ready.popleft()
        self.published += 1
        self.t_published_s = outputs.clock_s
        return k, outputs

    def _running(self) -> Simulator:
        if self.sim is None:
            raise RuntimeError("no run: call start() with the initial trajectory first")
        return self.sim
