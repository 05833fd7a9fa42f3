"""Errors raised by rotor_rig, all under one base class.

Each error carries the data a user needs to act on it, and its ``str`` is a single line fit to print
to a terminal (the CLI prints it and exits with code 2 for configuration errors).
"""

from __future__ import annotations

import numpy as np


class RotorRigError(Exception):
    """Base class of every error rotor_rig raises on purpose."""


class ConfigError(RotorRigError, ValueError):
    """A configuration key has a value outside its valid range, a wrong type, or is unknown.

    Parameters
    ----------
    key : str
        Dotted key, e.g. ``"bearing.clearance"``.
    value : object
        The offending value (``None`` when the key itself is the problem).
    valid : str
        Human-readable description of what is allowed, e.g. ``"a number > 0 (m)"``.
    """

    def __init__(self, key: str, value: object, valid: str) -> None:
        self.key = key
        self.value = value
        self.valid = valid
        super().__init__(f"{key} = {value!r}: {valid}")


class DivergenceError(RotorRigError, FloatingPointError):
    """The integration left the physically meaningful region (NaN, or eccentricity beyond the guard).

    Parameters
    ----------
    t_s : float
        Simulation time at which the divergence was detected (s).
    state : numpy.ndarray
        Copy of the last finite state before (or at) the divergence.
    reason : str
        What was detected.
    """

    def __init__(self, t_s: float, state: np.ndarray, reason: str) -> None:
        self.t_s = float(t_s)
        self.state = np.array(state, copy=True)
        self.reason = reason
        super().__init__(f"simulation diverged at t = {self.t_s:.6f} s: {reason}")


class ClusterError(RotorRigError):
    """A Dask cluster could not run a sweep.

    The scheduler is unreachable or has no workers, or a task failed there for a reason outside rotor_rig
    (a worker that cannot import it, a lost worker).
    """


class BagError(RotorRigError):
    """A bag could not be written or recovered.

    The message names what is wrong: an unknown topic or message type, a bad time, a write after close, a
    path that is already in use, or a file that is not an MCAP bag.
    """
