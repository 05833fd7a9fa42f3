"""The machine's design data, as a monitoring system has it: bearing clearance and nodes, the nominal rub gap
and the speeds where a lightly damped lateral mode meets 1X or 2X, from the linear model of the design.

The design is the configuration with every fault parameter at its preset value (no preload, no crack, a
centred rigid stator, `design_config`): the monitor is given the machine as built, never the faults that
a run injects. The critical speeds come from `rotor_rig.linear.modes` on the oil-film coefficients
linearised at each speed (MODEL.md §9.6) and are computed on first use only (a few mode solutions), then
kept for every monitor of the same design in the process.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

__all__ = ["DesignData", "design_config", "mode_crossing_rpm"]

FAULT_KEYS_RESET = ("stator.offset_x", "stator.offset_y", "stator.stiffness", "bearing1.preload_n",
                    "bearing2.preload_n", "crack.element", "crack.stiffness_loss")
"""Fault parameters set back to the preset's values in the design (MODEL.md §16)."""
MAX_DAMPING_RATIO = 0.1
"""Modes damped more than this are no resonance a run-up shows as a peak (the film-dominated modes of this
rotor have 0.2–0.7)."""


def design_config(cfg: Any) -> Any:
    """``cfg`` with the fault parameters of `FAULT_KEYS_RESET` at the preset's values."""
    from ..config import load_config

    preset = load_config()
    values = {}
    for key in FAULT_KEYS_RESET:
        section, name = key.split(".")
        values[key] = getattr(getattr(preset, section), name)
    return cfg.with_overrides(values)


@functools.lru_cache(maxsize=8)
def _crossing(design_key: str, order: float, lo_rpm: float, hi_rpm: float) -> float | None:
    import tomllib

    from ..config import config_from_dict

    return mode_crossing_rpm(config_from_dict(tomllib.loads(design_key)), order, (lo_rpm, hi_rpm))


def mode_crossing_rpm(cfg: Any, order: float, speed_range_rpm: tuple[float, float], *, max_iter: int = 8
                      ) -> float | None:
    """The speed where the lowest lateral mode damped less than `MAX_DAMPING_RATIO` (any whirl: the
    anisotropic film makes backward modes respond too) has the frequency ``order`` × the speed, or None
    when it lies outside ``speed_range_rpm``.

    A fixed point of s = 60 f(s) / order, from the mode at the middle of the range: the light modes of a
    rotor on oil films move little with speed, so it takes a few mode solutions (to 0.2 %).
    """
    from ..linear import modes
    from ..model import build_model

    model = build_model(cfg)
    lo, hi = speed_range_rpm

    def lowest_light(s: float) -> float | None:
        for m in modes(model, s, max_frequency_hz=4.0 * order * hi / 60.0):
            if m.whirl != "torsional" and m.damping_ratio < MAX_DAMPING_RATIO:
                return m.frequency_hz
        return None

    s = 0.5 * (lo + hi)
    for _ in range(max_iter):
        f = lowest_light(s)
        if f is None:
            return None
        s_new = 60.0 * f / order
        if not lo <= s_new <= hi:
            return None
        if abs(s_new - s) < 2e-3 * s:
            return float(s_new)
        s = s_new
    return float(s)


@dataclass(frozen=True)
class DesignData:
    """What the monitor knows of the machine besides its measurements.

    Attributes
    ----------
    bearing_clearance_m : float
        Radial clearance of the journal bearings (m).
    bearing_nodes : tuple of int
        FE nodes of the bearings: the probes there measure the journals.
    rub_gap_m : float or None
        Nominal radial gap at the rub plane (m), None without a rub plane.
    element_length_m : float
        Length of the shaft's finite elements (m): node n sits at (n − 1) × it along the shaft.
    config_text : str
        The design configuration (`design_config`) as TOML, from which the critical speeds are computed
        (empty: no model, no critical speeds).
    """

    bearing_clearance_m: float
    bearing_nodes: tuple[int, ...]
    rub_gap_m: float | None = None
    element_length_m: float = 0.05
    config_text: str = ""

    @staticmethod
    def from_config(cfg: Any) -> DesignData:
        from ..config import config_to_toml

        design = design_config(cfg)
        return DesignData(bearing_clearance_m=float(design.bearing.clearance),
                          bearing_nodes=tuple(int(n) for n in design.bearing.nodes),
                          rub_gap_m=float(design.rub.clearance) if design.rub.enabled else None,
                          element_length_m=float(design.shaft.element_length),
                          config_text=config_to_toml(design))

    def axial_m(self, node: int) -> float:
        """Position of FE node ``node`` (1-based) along the shaft (m)."""
        return (int(node) - 1) * self.element_length_m

    def critical_2x_rpm(self, speed_range_rpm: tuple[float, float] = (300.0, 6000.0)) -> float | None:
        """The lowest speed where twice the running speed meets a lightly damped lateral mode (rpm): half
        the first critical, where a crack's 2X peaks on a run-up (MODEL.md §16.6); None without a model."""
        if not self.config_text:
            return None
        return _crossing(self.config_text, 2.0, *speed_range_rpm)
