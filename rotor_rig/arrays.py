"""Read-only array copies: model data handed out by rotor_rig can be shared but never mutated."""

from __future__ import annotations

import numpy as np


def readonly(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` (dtype kept) with the writeable flag cleared."""
    out = np.array(a, copy=True)
    out.flags.writeable = False
    return out
