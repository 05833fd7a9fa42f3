"""Alert and danger levels on the overall peak-to-peak shaft displacement of a measurement plane.

Two sources, combined as the lower of those that apply (pass your own `Levels` to change any of it):

* ISO 20816-2:2017 (formerly ISO 7919-2:2009), shaft vibration relative to the bearing of large land-based
  steam turbines and generators: zone boundaries for the peak-to-peak displacement S_(p-p) with n in rpm,
  A/B = 4800/√n µm, B/C = 9000/√n µm, C/D = 13200/√n µm. With ``iso=True`` alert is the B/C boundary and
  danger C/D (zone C: "not suitable for long-term operation"; zone D: "severe enough to cause damage"). The
  formula is stated for the range of those machines; below 1000 rpm it is evaluated at 1000 rpm.
* Clearance: API 670 (Machinery Protection Systems, 5th ed., 2014) leaves the radial-vibration setpoints to
  the purchaser and the machine's clearances, and common practice sets them as fractions of the diametral
  clearance at the probe, which the peak-to-peak orbit can never exceed.

This rig (`rotor_rig.config.load_config()`) is no 50 MW turbine: its journals run at up to ~87 % of the
diametral bearing clearance in normal operation (2 × 0.11 mm; 191 µm pp at 3000 rpm), where ISO's zone C/D
at 5200 rpm is 183 µm. So `default_levels` uses the clearances only: at the bearings alert 90 % and danger
95 % of 2 × 0.11 mm (198 / 209 µm); at the rub plane (Disk 2) alert 75 % and danger 95 % of the 2 × 0.45 mm
stator gap (675 / 855 µm); Disk 1 (mid-span, no clearance in the model) has no default level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["ISO_AB_UM", "ISO_BC_UM", "ISO_CD_UM", "Levels", "default_levels", "iso_20816_2_pp"]

ISO_AB_UM = 4800.0
ISO_BC_UM = 9000.0
ISO_CD_UM = 13200.0


@dataclass(frozen=True)
class Levels:
    """Peak-to-peak levels of one plane; each level is the lowest of the sources given.

    Attributes
    ----------
    alert_m, danger_m : float or None
        Fixed levels (m).
    clearance_m : float or None
        Radial clearance at the plane (m): levels at ``alert_fraction`` and ``danger_fraction`` of 2× it.
    alert_fraction, danger_fraction : float
        Fractions of the diametral clearance.
    iso : bool
        Also the ISO 20816-2 B/C (alert) and C/D (danger) boundaries at the running speed. ``Levels()`` with
        no source at all means ISO.
    hysteresis : float
        A level clears when the value falls below ``(1 − hysteresis)`` times it.
    """

    alert_m: float | None = None
    danger_m: float | None = None
    clearance_m: float | None = None
    alert_fraction: float = 0.9
    danger_fraction: float = 0.95
    iso: bool = False
    hysteresis: float = 0.1

    def at(self, speed_rpm: float) -> tuple[float, float]:
        """(alert, danger) in m at ``speed_rpm``; ``inf`` where no source applies."""
        alert, danger = [], []
        if self.alert_m is not None:
            alert.append(self.alert_m)
        if self.danger_m is not None:
            danger.append(self.danger_m)
        if self.clearance_m is not None:
            alert.append(self.alert_fraction * 2 * self.clearance_m)
            danger.append(self.danger_fraction * 2 * self.clearance_m)
        if self.iso or (self.alert_m is None and self.danger_m is None and self.clearance_m is None):
            alert.append(iso_20816_2_pp(speed_rpm, ISO_BC_UM))
            danger.append(iso_20816_2_pp(speed_rpm, ISO_CD_UM))
        return min(alert, default=math.inf), min(danger, default=math.inf)


def iso_20816_2_pp(speed_rpm: float, coefficient_um: float) -> float:
    """ISO 20816-2 zone boundary ``coefficient / √n`` µm, returned in m (n clamped to >= 1000 rpm).

    >>> round(iso_20816_2_pp(3600.0, ISO_BC_UM) * 1e6, 1)
    150.0
    """
    return coefficient_um / math.sqrt(max(float(speed_rpm), 1000.0)) * 1e-6


def default_levels(cfg: Any = None) -> dict[str, Levels]:
    """Levels per default plane (brg1, brg2, disk1, disk2) of a `RigConfig` (default: the shipped preset)."""
    if cfg is None:
        from ..config import load_config

        cfg = load_config()
    brg = Levels(clearance_m=float(cfg.bearing.clearance), alert_fraction=0.9, danger_fraction=0.95)
    none = Levels(alert_m=math.inf, danger_m=math.inf)
    out = {"brg1": brg, "brg2": brg, "disk1": none, "disk2": none}
    if cfg.rub.enabled:
        rub_plane = "disk2" if cfg.rub.node == cfg.disk2.node else "disk1"
        out[rub_plane] = Levels(clearance_m=float(cfg.rub.clearance), alert_fraction=0.75,
                                danger_fraction=0.95)
    return out
