"""Objective motion classifier for Poincaré sections (MODEL.md §12.5): period-n, quasi-periodic or chaotic.

One module per test, each a pure function over arrays:

* :mod:`.period`: period-n test and single-linkage cluster count (step 1);
* :mod:`.zero_one`: Gottwald–Melbourne 0–1 test (step 2a);
* :mod:`.geometry`: Grassberger–Procaccia correlation dimension and closed-ring test (step 2b);
* :mod:`.lyapunov`: Benettin two-trajectory largest Lyapunov exponent of a map (step 2c);
* :mod:`.spectrum_floor`: broadband floor between spectral lines (step 2d);
* :mod:`.decision`: :func:`classify`, the two-of-three vote, and the rub flag (step 3).

Examples
--------
>>> classify([[1.0, 0.0], [-1.0, 0.0]] * 100).motion
'period-2'
"""

from .decision import Classification, classify
from .geometry import correlation_dimension, poincare_geometry
from .lyapunov import largest_lyapunov
from .period import cluster_count, orbit_size, period_n
from .spectrum_floor import broadband_floor_db
from .zero_one import zero_one_test

__all__ = [
    "Classification",
    "broadband_floor_db",
    "classify",
    "cluster_count",
    "correlation_dimension",
    "largest_lyapunov",
    "orbit_size",
    "period_n",
    "poincare_geometry",
    "zero_one_test",
]
