"""Read-only array copies: model data handed out by rotor_rig can be shared but never mutated."""

from __future__ import annotations

import numpy as np


def readonly(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` (dtype kept) with the writeable flag cleared."""
    out = np.array(a, copy=True)
    out.flags.writeable = False
    return out


def frozen(a: np.ndarray) -> np.ndarray:
    """``a`` itself made read-only when nothing else can write its data (it owns it, or it is a view of a
    read-only array), else a read-only copy (`readonly`): for fresh results, which need no copy."""
    base = a.base
    if base is None or (isinstance(base, np.ndarray) and not base.flags.writeable):
        a.flags.writeable = False
        return a
    return readonly(a)
