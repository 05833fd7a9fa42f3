"""The swept parameters of a bifurcation sweep, in one frozen table (MODEL.md §12).

Each `SweepKind` says what is swept, its unit, how its values are labelled and written, and how a value is
applied: the run speed for ``speed``; otherwise the config keys it sets, which are force parameters
(`rotor_rig.forces.parameters.ForceParameters`), so every value of a sweep runs on the same reduced model.
`rotor_rig.sweeps`, `rotor_rig.sweep_plots`, `rotor_rig.reproduce` and ``rotor-rig sweep`` read this
table instead of switching on the kind's name.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from .config import RigConfig
from .forces.parameters import ForceParameters


def _rpm(value: float) -> str:
    return f"{value:.0f} rpm"


def _mm(symbol: str) -> Callable[[float], str]:
    return lambda value: f"{symbol} = {value * 1e3:.4g} mm"


def _rub_stiffness(value: float) -> str:
    mant, exp = f"{value:.2e}".split("e")
    return f"k_r = {float(mant):g}e{int(exp)}"


@dataclass(frozen=True)
class SweepKind:
    """One swept parameter.

    Attributes
    ----------
    name : str
        The ``rotor-rig sweep`` argument and the key of `SWEEP_KINDS`.
    unit : str
        Unit of the values (rpm, m, N/m^1.5).
    config_keys : tuple of str
        Config keys a value sets (force parameters); empty for ``speed``, which sets the run speed.
    axis_label : str
        Plot axis label, in the display unit.
    display_factor : float
        Value in the unit × factor = value in the display unit (m → mm).
    display_unit : str
        Unit of steps and axis as displayed.
    log_axis : bool
        Whether plots use a logarithmic axis for it.
    describe : callable
        A value as the paper writes it (``5200 rpm``, ``e = 0.875 mm``, ``k_r = 1.5e7``).
    """

    name: str
    unit: str
    config_keys: tuple[str, ...]
    axis_label: str
    display_factor: float
    display_unit: str
    log_axis: bool
    describe: Callable[[float], str]

    @property
    def is_speed(self) -> bool:
        """Whether a value is the run speed rather than a force parameter."""
        return not self.config_keys

    def run_speed_rpm(self, value: float, speed_rpm: float) -> float:
        """The run speed of a value: the value itself for ``speed``, else the sweep's ``speed_rpm``."""
        return value if self.is_speed else speed_rpm

    def config_for(self, cfg: RigConfig, value: float) -> RigConfig:
        """The configuration of one value (validated as ``--set`` is); ``cfg`` itself for ``speed``."""
        return cfg.with_overrides({k: value for k in self.config_keys}) if self.config_keys else cfg

    def parameters(self, cfg: RigConfig, value: float) -> ForceParameters:
        """The force parameters of one value: applying a value sets a force parameter, never the model."""
        return ForceParameters.from_config(self.config_for(cfg, value))

    def format_value(self, value: float) -> str:
        return self.describe(value)

    def file_tag(self, value: float) -> str:
        """A value in a file name: ``5200rpm``, ``0.875mm``, ``1.5e07``."""
        if self.display_unit in ("rpm", "mm"):
            return f"{value * self.display_factor:{'.0f' if self.is_speed else '.4g'}}{self.display_unit}"
        return f"{value:.3g}".replace("+", "")

    def format_step(self, step: float) -> str:
        """A step in the display unit: ``20 rpm``, ``0.05 mm``, ``1e+06 N/m^1.5``."""
        if self.display_unit in ("rpm", "mm"):
            return f"{step * self.display_factor:g} {self.display_unit}"
        return f"{step:.3g} {self.display_unit}"


SWEEP_KINDS: Mapping[str, SweepKind] = MappingProxyType({k.name: k for k in (
    SweepKind("speed", "rpm", (), "speed [rpm]", 1.0, "rpm", False, _rpm),
    SweepKind("eccentricity", "m", ("disk1.eccentricity", "disk2.eccentricity"), "eccentricity e [mm]", 1e3,
              "mm", False, _mm("e")),
    SweepKind("gap", "m", ("rub.clearance",), "rub clearance δ [mm]", 1e3, "mm", False, _mm("δ")),
    SweepKind("stiffness", "N/m^1.5", ("rub.stiffness",), "rub stiffness k_r [N/m^1.5]", 1.0, "N/m^1.5", True,
              _rub_stiffness),
)})

__all__ = ["SWEEP_KINDS", "SweepKind"]
