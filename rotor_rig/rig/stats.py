"""`RigStats`: the simulator's periodic report on its run (/rig/stats) as a library object."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RigStats:
    """How the run goes, at simulation time ``sim_t_s`` (s).

    Attributes
    ----------
    sim_t_s : float
        Simulation time published so far (s).
    real_time_factor : float
        Simulated seconds per wall-clock second over the last report period.
    target_real_time_factor : float
        The pace asked for (0: as fast as possible).
    chunks, late_chunks : int
        Chunks published, and those published after their wall-clock deadline.
    solver_steps : int
        Integrator steps taken.
    late_trajectories : int
        Trajectories received after their start, applied from the next sample instant.
    paused : bool
        Paused, or waiting for the initial trajectory or for the awaited subscribers.
    error : str
        Why the simulation stopped, with the simulation time; ``""`` while it runs.
    resets : int
        /rig/reset calls served since the node started.
    """

    sim_t_s: float
    real_time_factor: float
    target_real_time_factor: float
    chunks: int
    late_chunks: int
    solver_steps: int
    late_trajectories: int = 0
    paused: bool = False
    error: str = ""
    resets: int = 0
