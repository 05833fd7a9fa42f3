"""Which probes form an X/Y plane, each plane's clearance, and the conversion of readings to micrometres.

A plane is a pair of channels named ``<plane>_x`` and ``<plane>_y`` (`rotor_rig.probes.probe_planes`).
The orbit is drawn in the rig frame (x horizontal, y up, µm) from the pair's readings by the 2×2 solve of
`rotor_rig.diagnostics.centerline` (`rotor_rig.diagnostics.spectra.pair_to_xy`, the matrix of the monitor's
orbits); Rerun's 2-D views point y down, so drawn points are ``(x, -y)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotor_rig.diagnostics.spectra import pair_to_xy
from rotor_rig.probes import ProbeBlock, probe_planes, reading_m

__all__ = ["Plane", "ViewLayout", "UM"]

UM = 1e6  # micrometres per metre: every displayed displacement is in µm


@dataclass(frozen=True)
class Plane:
    """One measurement plane.

    Attributes
    ----------
    name : str
        ``"brg1"``, ``"disk2"``, ...
    ix, iy : int
        Channel indices of the X and Y probe in the block.
    to_xy : numpy.ndarray
        Shape (2, 2): rig (x, y) = ``to_xy @ (d_x, d_y)`` from the two readings.
    clearance_m : float or None
        Radius of the clearance circle drawn on the orbit: the bearing's radial clearance at a bearing, the
        rub gap at the rub disk, None elsewhere.
    """

    name: str
    ix: int
    iy: int
    to_xy: np.ndarray
    clearance_m: float | None

    def xy(self, data: np.ndarray) -> np.ndarray:
        """Rig-frame positions (m), shape (2, n), from channel data of shape (n_channels, n)."""
        return self.to_xy @ np.stack([data[self.ix], data[self.iy]])


@dataclass(frozen=True)
class ViewLayout:
    """The probes of a recording and their planes.

    Attributes
    ----------
    names : tuple of str
        Channel names, in block order.
    planes : tuple of Plane
    units : str
        ``"m"`` or ``"V"`` (gap voltage, converted back to metres for display).
    """

    names: tuple[str, ...]
    planes: tuple[Plane, ...]
    units: str

    @staticmethod
    def from_block(block: ProbeBlock, bearing_clearance_m: float | None = None,
                   rub_clearance_m: float | None = None, rub_plane: str = "disk2") -> ViewLayout:
        """Planes from the channel names of ``block``; the bearing clearance goes to planes named
        ``brg*``, the rub gap to ``rub_plane``."""
        planes = []
        for base, i, j in probe_planes(block.names):
            try:
                to_xy = pair_to_xy(block.angles_deg[i], block.angles_deg[j])
            except ValueError:  # parallel probes: no orbit
                continue
            clearance = (bearing_clearance_m if base.startswith("brg")
                         else rub_clearance_m if base == rub_plane else None)
            planes.append(Plane(base, i, j, to_xy, clearance))
        return ViewLayout(tuple(block.names), tuple(planes), block.units)

    @staticmethod
    def from_config(block: ProbeBlock, cfg) -> ViewLayout:
        """`from_block` with the clearances of a `rotor_rig.config.RigConfig` (None: no circles)."""
        if cfg is None:
            return ViewLayout.from_block(block)
        return ViewLayout.from_block(block, float(cfg.bearing.clearance), float(cfg.rub.clearance))

    def metres(self, data: np.ndarray) -> np.ndarray:
        """Readings as displacement towards the probe (m) whatever the unit."""
        return reading_m(data, self.units)
