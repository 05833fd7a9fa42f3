"""Configuration of the virtual rig: frozen dataclasses, TOML presets, dotted overrides and validation.

The shipped preset ``presets/nan2025.toml`` is the single source of the default values (the paper's
parameters and every DECISION of MODEL.md); the dataclasses below carry no defaults so that the two can never
disagree. A user TOML file may be partial: it is merged key by key over the preset. Command-line style
overrides ``"section.key=value"`` are applied last, their value parsed as a TOML value.

Every problem is reported as :class:`rotor_rig.errors.ConfigError` with the dotted key, the offending value
and a one-line description of what is valid, so that a CLI can print it and exit.

Examples
--------
>>> cfg = load_config(overrides=["rub.stiffness=2e7", "bearing.model=linear"])
>>> cfg.rub.stiffness, cfg.bearing.model, cfg.n_nodes
(20000000.0, 'linear', 15)
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from rotor_rig.errors import ConfigError

__all__ = [
    "BearingConfig",
    "CrackConfig",
    "PreloadConfig",
    "StatorConfig",
    "DampingConfig",
    "DiskConfig",
    "GravityConfig",
    "ReductionConfig",
    "RigConfig",
    "RubConfig",
    "ShaftConfig",
    "SolverConfig",
    "TorsionConfig",
    "UnbalanceConfig",
    "config_from_dict",
    "config_to_dict",
    "config_to_toml",
    "list_presets",
    "load_config",
    "parse_override",
    "preset_path",
    "PROBE_RATE_RANGE_HZ",
    "SPEED_USES",
    "speed_range_rpm",
    "validate_speed_rpm",
]

DEFAULT_PRESET = "nan2025"

# Upper bounds that depend on the mesh are given by name, resolved against shaft.n_elements when validating.
_N_NODES = "n_nodes"
_N_ELEMENTS = "n_elements"

# Probe sampling rates a data-acquisition system offers [Hz]: from 100 Hz (below it even the 1X line of a
# slow run aliases) to 1 MHz (fast DAQ cards); solver.probe_rate_hz and every fs_hz argument share it.
PROBE_RATE_RANGE_HZ = (100.0, 1.0e6)
# Beyond T_rev / 4096 the step limit stops mattering for accuracy (rtol 1e-6 needs about 900 steps per
# revolution) and only multiplies the work: 4096 steps per revolution at 12000 rpm is a 1.2-µs step.
MAX_STEPS_PER_REV = 4096
# Gravity [m/s^2]: 0 (off) up to 10 g, beyond any test stand (a centrifuge rig is not this model).
MAX_GRAVITY = 100.0
# Rub stiffness k_r [N/m^1.5]: a steel-on-steel Hertz contact of this size is about 1e10; stiffer contacts
# only shrink the solver's step until the run cannot finish.
MAX_RUB_STIFFNESS = 1.0e12
# Stator offset [m]: ten times the default rub gap; beyond it the stator sits inside the disk.
MAX_STATOR_OFFSET = 5.0e-3
# Flexible stator: a ring of up to 100 kg on supports up to 1e10 N/m (a casing far stiffer than the 1e6-1e7
# N/m shaft; stiffer is the rigid stator, stiffness 0) and damping up to 1e5 N s/m (overdamped at 1e10).
MAX_STATOR_MASS = 100.0
MAX_STATOR_STIFFNESS = 1.0e10
MAX_STATOR_DAMPING = 1.0e5
# Radial preload [N]: up to about 20 times the rotor's 55-N weight, past which the short-bearing film is at
# its wall at the rig's speeds.
MAX_PRELOAD = 1000.0
# A crack's stiffness loss beta: Papadopoulos-Dimarogonas put 0.5 near a depth of half the diameter, beyond
# which the shaft is broken rather than cracked (MODEL.md §16.6).
MAX_CRACK_LOSS = 0.5


# ----------------------------------------------------------------------------------------------------------
# Field rules, attached to each dataclass field as metadata so that fields and checks cannot drift apart.


@dataclass(frozen=True, slots=True)
class _Rule:
    """What one configuration field accepts.

    Parameters
    ----------
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"enum"``, ``"node"`` or ``"nodes"``.
    lo, hi : float or str or None
        Bounds; ``None`` for unbounded, a string (``"n_nodes"``/``"n_elements"``) for a mesh-dependent bound.
    lo_closed, hi_closed : bool
        Whether the bound itself is allowed (integers always use closed bounds).
    choices : tuple of str
        Allowed strings of an ``"enum"`` field.
    unit : str
        SI unit shown in the error text.
    """

    kind: str
    lo: float | str | None = None
    hi: float | str | None = None
    lo_closed: bool = False
    hi_closed: bool = False
    choices: tuple[str, ...] = ()
    unit: str = ""


def _field(rule: _Rule) -> Any:
    # Typed as Any so that ``x: float = _num(...)`` type-checks; the dataclass fields have no default.
    return field(metadata={"rule": rule})


def _num(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_closed: bool = False,
    hi_closed: bool = False,
    unit: str = "",
) -> Any:
    return _field(_Rule("float", lo, hi, lo_closed, hi_closed, unit=unit))


def _pos(unit: str = "") -> Any:
    return _num(0.0, unit=unit)


def _nonneg(unit: str = "") -> Any:
    return _num(0.0, lo_closed=True, unit=unit)


def _int(lo: int, hi: int | str | None = None) -> Any:
    return _field(_Rule("int", lo, hi, True, True))


def _bool() -> Any:
    return _field(_Rule("bool"))


def _enum(*choices: str) -> Any:
    return _field(_Rule("enum", choices=choices))


def _node() -> Any:
    return _field(_Rule("node", 1, _N_NODES, True, True))


def _nodes() -> Any:
    return _field(_Rule("nodes", 1, _N_NODES, True, True))


# ----------------------------------------------------------------------------------------------------------
# Section dataclasses. Field names are the TOML keys: a contract shared with the CLI, the ROS nodes and tests.


@dataclass(frozen=True, slots=True)
class ShaftConfig:
    """Timoshenko shaft (MODEL.md §1.1, §3).

    Attributes
    ----------
    youngs_modulus : float
        E [Pa].
    density : float
        rho [kg/m^3], shaft and disks, in (0, 1e5] (osmium, the densest element, is 22.6e3).
    poisson : float
        nu, in (0, 0.5).
    diameter : float
        Solid section diameter [m].
    n_elements : int
        Number of equal elements; the mesh has ``n_elements + 1`` nodes.
    element_length : float
        Le [m].
    shear_formula : str
        Shear coefficient formula: ``"cowper"`` (default), ``"hutchinson"`` or ``"paper"`` (MODEL.md §3.2).
    """

    youngs_modulus: float = _pos("Pa")
    density: float = _num(0.0, 1e5, hi_closed=True, unit="kg/m^3")
    poisson: float = _num(0.0, 0.5)
    diameter: float = _pos("m")
    n_elements: int = _int(1, 200)
    element_length: float = _pos("m")
    shear_formula: str = _enum("cowper", "hutchinson", "paper")


@dataclass(frozen=True, slots=True)
class DiskConfig:
    """Rigid disk with its unbalance (MODEL.md §1.1, §4, §6.1).

    Attributes
    ----------
    node : int
        1-based node number.
    mass : float
        m_a [kg], in (0, 1e4].
    radius : float
        Outer radius [m] (the rub friction-torque arm for Disk 2).
    polar_inertia, diametral_inertia : float
        Jp, Jd [kg m^2].
    eccentricity : float
        e [m], >= 0 (0 switches the unbalance off).
    unbalance_mass : float
        Mb [kg], used only by the ``"unbalance_mass"`` law.
    phase_deg : float
        Angular position of the unbalance at phi = 0 [deg].
    """

    node: int = _node()
    mass: float = _num(0.0, 1e4, hi_closed=True, unit="kg")
    radius: float = _pos("m")
    polar_inertia: float = _pos("kg m^2")
    diametral_inertia: float = _pos("kg m^2")
    eccentricity: float = _nonneg("m")
    unbalance_mass: float = _pos("kg")
    phase_deg: float = _num(unit="deg")


@dataclass(frozen=True, slots=True)
class UnbalanceConfig:
    """Unbalance force law (MODEL.md §6.1).

    Attributes
    ----------
    law : str
        ``"disk_mass"`` (F = m_a e Omega^2, default) or ``"unbalance_mass"`` (F = Mb e Omega^2).
    ramp_term : bool
        Include the Omega-dot term on speed ramps.
    """

    law: str = _enum("disk_mass", "unbalance_mass")
    ramp_term: bool = _bool()


@dataclass(frozen=True, slots=True)
class BearingConfig:
    """Oil-film bearings (MODEL.md §9) or a linear spring-damper replacement.

    Attributes
    ----------
    model : str
        ``"capone"`` (nonlinear short bearing) or ``"linear"``.
    nodes : tuple of int
        The two (distinct, 1-based) bearing nodes.
    clearance, radius, length : float
        C in [1e-6, 1e-2], R and L_b in (0, 1] [m]. These, the viscosity, the weight (masses, density,
        gravity) and the speed set the film's static solution (forces/capone.py), hence their ranges.
    viscosity : float
        mu [Pa s], in (0, 10] (water 1e-3, heavy gear oil about 1).
    eps_max : float
        Eccentricity guard of the force evaluation, in (0, 1).
    linear_stiffness, linear_damping : float
        Isotropic support stiffness [N/m] and damping [N s/m] of the ``"linear"`` model.
    bushing : bool
        Enable the penalty bushing contact (MODEL.md §9.5).
    bushing_onset : float
        eps_c, in (0, 1).
    bushing_stiffness, bushing_damping : float
        k_c [N/m] and its damping [N s/m].
    """

    model: str = _enum("capone", "linear")
    nodes: tuple[int, int] = _nodes()
    clearance: float = _num(1e-6, 1e-2, lo_closed=True, hi_closed=True, unit="m")
    radius: float = _num(0.0, 1.0, hi_closed=True, unit="m")
    length: float = _num(0.0, 1.0, hi_closed=True, unit="m")
    viscosity: float = _num(0.0, 10.0, hi_closed=True, unit="Pa s")
    eps_max: float = _num(0.0, 1.0)
    linear_stiffness: float = _pos("N/m")
    linear_damping: float = _nonneg("N s/m")
    bushing: bool = _bool()
    bushing_onset: float = _num(0.0, 1.0)
    bushing_stiffness: float = _pos("N/m")
    bushing_damping: float = _nonneg("N s/m")


@dataclass(frozen=True, slots=True)
class RubConfig:
    """Rub-impact against a rigid stator ring (MODEL.md §8).

    Attributes
    ----------
    enabled : bool
        Whether the rub force is applied.
    node : int
        1-based rub node.
    clearance : float
        delta [m].
    stiffness : float
        k_r [N/m^1.5], in (0, 1e12].
    friction : float
        Coulomb coefficient f, >= 0.
    dissipation : float
        Hunt-Crossley alpha_r [s/m], >= 0.
    friction_velocity : float
        v_eps [m/s] of the tanh sign regularisation.
    """

    enabled: bool = _bool()
    node: int = _node()
    clearance: float = _pos("m")
    stiffness: float = _num(0.0, MAX_RUB_STIFFNESS, hi_closed=True, unit="N/m^1.5")
    friction: float = _nonneg()
    dissipation: float = _nonneg("s/m")
    friction_velocity: float = _pos("m/s")


@dataclass(frozen=True, slots=True)
class StatorConfig:
    """The stator ring the rub node rubs against (MODEL.md §16.1, §16.2).

    Attributes
    ----------
    offset_x, offset_y : float
        Rest position of the stator centre in the rub plane [m], in [-5e-3, 5e-3]; (0, 0) is centred on the
        bearing axis (MODEL.md §8.1). A run-time key: it may be scheduled.
    mass : float
        Ring mass m_s [kg], in (0, 100]; used only when ``stiffness`` > 0. Build-time.
    stiffness : float
        Isotropic support stiffness k_s [N/m], in [0, 1e10]; 0 is the rigid stator (no states). Build-time.
    damping : float
        Support damping c_s [N s/m], in [0, 1e5]. Build-time.
    """

    offset_x: float = _num(-MAX_STATOR_OFFSET, MAX_STATOR_OFFSET, lo_closed=True, hi_closed=True, unit="m")
    offset_y: float = _num(-MAX_STATOR_OFFSET, MAX_STATOR_OFFSET, lo_closed=True, hi_closed=True, unit="m")
    mass: float = _num(0.0, MAX_STATOR_MASS, hi_closed=True, unit="kg")
    stiffness: float = _num(0.0, MAX_STATOR_STIFFNESS, lo_closed=True, hi_closed=True, unit="N/m")
    damping: float = _num(0.0, MAX_STATOR_DAMPING, lo_closed=True, hi_closed=True, unit="N s/m")


@dataclass(frozen=True, slots=True)
class PreloadConfig:
    """A static radial force on one journal (MODEL.md §16.5): misalignment through the bearings.

    Attributes
    ----------
    preload_n : float
        Magnitude [N], in [0, 1000] (0: none). A run-time key.
    preload_angle_deg : float
        Direction of the force on the journal [deg], from +x towards +y (-90 pushes down, with gravity).
        A run-time key.
    """

    preload_n: float = _num(0.0, MAX_PRELOAD, lo_closed=True, hi_closed=True, unit="N")
    preload_angle_deg: float = _num(unit="deg")


@dataclass(frozen=True, slots=True)
class CrackConfig:
    """A breathing transverse crack (MODEL.md §16.6, Mayes & Davies 1984).

    Attributes
    ----------
    element : int
        1-based shaft element, 0..``shaft.n_elements`` (0: no crack). Build-time: its DOFs become boundary
        DOFs of the reduction.
    stiffness_loss : float
        beta, the fraction of the element's bending stiffness lost across the open crack, in [0, 0.5].
        A run-time key (crack growth).
    angle_deg : float
        gamma, the crack's normal from the keyphasor mark, in the shaft's direction of rotation [deg].
        Build-time.
    """

    element: int = _int(0, _N_ELEMENTS)
    stiffness_loss: float = _num(0.0, MAX_CRACK_LOSS, lo_closed=True, hi_closed=True)
    angle_deg: float = _num(unit="deg")


@dataclass(frozen=True, slots=True)
class DampingConfig:
    """Rayleigh damping C = a M + b K (MODEL.md §7).

    Attributes
    ----------
    rayleigh_a : float
        a [1/s], >= 0.
    rayleigh_b : float
        b [s], >= 0.
    """

    rayleigh_a: float = _nonneg("1/s")
    rayleigh_b: float = _nonneg("s")


@dataclass(frozen=True, slots=True)
class TorsionConfig:
    """Torsional drive and reduction (MODEL.md §6.4).

    Attributes
    ----------
    drive : str
        ``"ideal"`` (theta_z at node 1 prescribed) or ``"coupling"`` (spring to the motor).
    coupling_stiffness : float
        k_t [N m/rad] of the ``"coupling"`` drive.
    modes : int
        Torsional modes kept, 0 to ``shaft.n_elements`` (0 drops torsion).
    """

    drive: str = _enum("ideal", "coupling")
    coupling_stiffness: float = _pos("N m/rad")
    modes: int = _int(0, _N_ELEMENTS)


@dataclass(frozen=True, slots=True)
class GravityConfig:
    """Gravity along -y (MODEL.md §6.2).

    Attributes
    ----------
    g : float
        Acceleration [m/s^2], in [0, 100] (0 switches gravity off; 100 is about 10 g).
    """

    g: float = _num(0.0, MAX_GRAVITY, lo_closed=True, hi_closed=True, unit="m/s^2")


@dataclass(frozen=True, slots=True)
class ReductionConfig:
    """Craig-Bampton reduction of the lateral model (MODEL.md §11.2).

    Attributes
    ----------
    cutoff_hz : float
        Fixed-interface modes below this frequency are kept [Hz].
    """

    cutoff_hz: float = _pos("Hz")


@dataclass(frozen=True, slots=True)
class SolverConfig:
    """Time integration (MODEL.md §11.3, §9.5).

    Attributes
    ----------
    method : str
        ``"rodas3"`` or ``"rodas4"``.
    rtol : float
        Relative tolerance, in (0, 0.1].
    steps_per_rev_min : int
        h_max = T_rev / steps_per_rev_min, in 8..4096.
    probe_rate_hz : float
        Fixed probe sampling rate [Hz], in [100, 1e6] (what a data-acquisition system offers).
    min_speed_rpm, max_speed_rpm : float
        Integration speed range [rpm], 0 <= min < max.
    divergence_eps : float
        Journal eccentricity ratio beyond which the run is declared diverged.
    """

    method: str = _enum("rodas3", "rodas4")
    rtol: float = _num(0.0, 0.1, hi_closed=True)
    steps_per_rev_min: int = _int(8, MAX_STEPS_PER_REV)
    probe_rate_hz: float = _num(*PROBE_RATE_RANGE_HZ, lo_closed=True, hi_closed=True, unit="Hz")
    min_speed_rpm: float = _nonneg("rpm")
    max_speed_rpm: float = _pos("rpm")
    divergence_eps: float = _pos()


_SECTIONS: dict[str, type] = {
    "shaft": ShaftConfig,
    "disk1": DiskConfig,
    "disk2": DiskConfig,
    "unbalance": UnbalanceConfig,
    "bearing": BearingConfig,
    "bearing1": PreloadConfig,
    "bearing2": PreloadConfig,
    "rub": RubConfig,
    "stator": StatorConfig,
    "crack": CrackConfig,
    "damping": DampingConfig,
    "torsion": TorsionConfig,
    "gravity": GravityConfig,
    "reduction": ReductionConfig,
    "solver": SolverConfig,
}


@dataclass(frozen=True, slots=True)
class RigConfig:
    """The complete, validated rig configuration; construct it with :func:`load_config`.

    Construction validates every field (types, ranges, node numbers against the mesh), so a ``RigConfig`` that
    exists is valid.

    Attributes
    ----------
    shaft, disk1, disk2, unbalance, bearing, bearing1, bearing2, rub, stator, crack, damping, torsion,
    gravity, reduction, solver
        One frozen dataclass per TOML section (``bearing1``, ``bearing2``: each journal's preload).
    """

    shaft: ShaftConfig
    disk1: DiskConfig
    disk2: DiskConfig
    unbalance: UnbalanceConfig
    bearing: BearingConfig
    bearing1: PreloadConfig
    bearing2: PreloadConfig
    rub: RubConfig
    stator: StatorConfig
    crack: CrackConfig
    damping: DampingConfig
    torsion: TorsionConfig
    gravity: GravityConfig
    reduction: ReductionConfig
    solver: SolverConfig

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def n_nodes(self) -> int:
        """Number of shaft nodes, ``shaft.n_elements + 1``."""
        return self.shaft.n_elements + 1

    def with_overrides(self, overrides: Mapping[str, object]) -> RigConfig:
        """Return a copy with dotted keys replaced, re-validated.

        Parameters
        ----------
        overrides : Mapping[str, object]
            ``{"section.key": value}``; values are Python objects (not parsed from text), e.g.
            ``{"rub.stiffness": 2e7, "bearing.nodes": (2, 13)}``.

        Returns
        -------
        RigConfig
            The new configuration.

        Raises
        ------
        ConfigError
            On an unknown section or key, or an invalid value.
        """
        changed: dict[str, dict[str, object]] = {}
        for dotted, value in overrides.items():
            name, key = _split_dotted(dotted, value)
            changed.setdefault(name, {})[key] = value
        if "shaft" in changed:  # node numbers are checked against the mesh: everything again
            data = config_to_dict(self)
            for name, values in changed.items():
                data[name].update(values)
            return _build(data)
        # Only the keys that change are checked: every other value is this configuration's, valid already.
        # (A fault ramp makes a configuration per millisecond of ramp, so a full rebuild each time would cost
        # more than the simulation.)
        n_el = self.shaft.n_elements
        sections = {name: getattr(self, name) for name in _SECTIONS}
        for name, values in changed.items():
            rules = {f.name: f.metadata["rule"] for f in dataclasses.fields(sections[name])}
            checked = {}
            for key, value in values.items():
                dotted = f"{name}.{key}"
                checked[key] = _coerce(dotted, value, rules[key], n_el)
                _check_range(dotted, checked[key], rules[key], n_el)
            sections[name] = dataclasses.replace(sections[name], **checked)
        out = object.__new__(RigConfig)  # not __post_init__: each value above is checked
        for name, section in sections.items():
            object.__setattr__(out, name, section)
        _check_across_sections(out)
        return out


# ----------------------------------------------------------------------------------------------------------
# Validation


def _bound(b: float | str | None, n_elements: int | None) -> float | None:
    if isinstance(b, str):
        if n_elements is None:
            return None
        return float(n_elements + 1 if b == _N_NODES else n_elements)
    return b


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e6 else f"{x:g}"


def _describe(rule: _Rule, n_elements: int | None) -> str:
    """One-line text of what ``rule`` accepts (the ``valid`` part of a ConfigError)."""
    unit = f" ({rule.unit})" if rule.unit else ""
    lo, hi = _bound(rule.lo, n_elements), _bound(rule.hi, n_elements)
    hi_text = _fmt(hi) if hi is not None else str(rule.hi)
    if rule.kind == "bool":
        return "true or false"
    if rule.kind == "enum":
        return "one of " + ", ".join(repr(c) for c in rule.choices)
    if rule.kind == "node":
        return f"an integer node number in 1..{hi_text} (shaft.n_elements + 1 nodes)"
    if rule.kind == "nodes":
        return f"a list of 2 distinct integer node numbers in 1..{hi_text} (shaft.n_elements + 1 nodes)"
    if rule.kind == "int":
        if rule.hi is None:
            return f"an integer >= {_fmt(lo)}"
        note = " (shaft.n_elements)" if rule.hi == _N_ELEMENTS else ""
        return f"an integer in {_fmt(lo)}..{hi_text}{note}"
    # float
    if lo is not None and hi is not None:
        left, right = "[" if rule.lo_closed else "(", "]" if rule.hi_closed else ")"
        return f"a finite number in {left}{_fmt(lo)}, {_fmt(hi)}{right}{unit}"
    if lo is not None:
        return f"a finite number {'>=' if rule.lo_closed else '>'} {_fmt(lo)}{unit}"
    if hi is not None:
        return f"a finite number {'<=' if rule.hi_closed else '<'} {_fmt(hi)}{unit}"
    return f"a finite number{unit}"


def _is_int(v: object) -> bool:
    # bool is a subclass of int, but `true` for a node number is a mistake, not 1.
    return isinstance(v, int) and not isinstance(v, bool)


def _coerce(key: str, value: object, rule: _Rule, n_elements: int | None) -> object:
    """Check the type of ``value``; return it in the field's canonical type (int -> float, list -> tuple)."""
    ok: bool
    out: object = value
    if rule.kind == "float":
        ok = (_is_int(value) or isinstance(value, float)) and math.isfinite(value)  # type: ignore[arg-type]
        if ok:
            out = float(value)  # type: ignore[arg-type]
    elif rule.kind in ("int", "node"):
        ok = _is_int(value)
    elif rule.kind == "bool":
        ok = isinstance(value, bool)
    elif rule.kind == "enum":
        ok = isinstance(value, str)
    else:  # nodes
        ok = isinstance(value, list | tuple) and len(value) == 2 and all(_is_int(v) for v in value)
        if ok:
            out = tuple(value)  # type: ignore[arg-type]
    if not ok:
        raise ConfigError(key, value, _describe(rule, n_elements))
    return out


def _in_range(x: float, rule: _Rule, n_elements: int | None) -> bool:
    lo, hi = _bound(rule.lo, n_elements), _bound(rule.hi, n_elements)
    if lo is not None and (x < lo or (x == lo and not rule.lo_closed)):
        return False
    return not (hi is not None and (x > hi or (x == hi and not rule.hi_closed)))


def _check_range(key: str, value: object, rule: _Rule, n_elements: int | None) -> None:
    if rule.kind == "bool":
        return
    if rule.kind == "enum":
        ok = value in rule.choices
    elif rule.kind == "nodes":
        a, b = value  # type: ignore[misc]
        ok = a != b and _in_range(a, rule, n_elements) and _in_range(b, rule, n_elements)
    else:
        ok = _in_range(value, rule, n_elements)  # type: ignore[arg-type]
    if not ok:
        raise ConfigError(key, value, _describe(rule, n_elements))


def _check_section(name: str, section: object, n_elements: int | None) -> None:
    cls = _SECTIONS[name]
    if not isinstance(section, cls):
        raise ConfigError(name, section, f"a {cls.__name__}")
    for f in dataclasses.fields(section):
        rule: _Rule = f.metadata["rule"]
        key = f"{name}.{f.name}"
        value = _coerce(key, getattr(section, f.name), rule, n_elements)
        _check_range(key, value, rule, n_elements)


def _validate(cfg: RigConfig) -> None:
    """Validate every field of ``cfg``; the shaft first, since node bounds depend on its mesh."""
    _check_section("shaft", cfg.shaft, None)
    n_el = cfg.shaft.n_elements
    for name in _SECTIONS:
        if name != "shaft":
            _check_section(name, getattr(cfg, name), n_el)
    _check_across_sections(cfg)


def _check_across_sections(cfg: RigConfig) -> None:
    """The rules that tie values of different keys together."""
    s = cfg.solver
    if not s.min_speed_rpm < s.max_speed_rpm:
        raise ConfigError(
            "solver.max_speed_rpm",
            s.max_speed_rpm,
            f"a finite number > solver.min_speed_rpm = {_fmt(s.min_speed_rpm)} (rpm)",
        )


SPEED_USES = ("any", "linearise", "integrate")


def speed_range_rpm(cfg: RigConfig, use: str = "any") -> tuple[float, bool, float, str]:
    """The speeds a command accepts, and the text that says so.

    Parameters
    ----------
    cfg : RigConfig
        Supplies the bearing model and ``solver.min_speed_rpm``, ``solver.max_speed_rpm``.
    use : str
        What the speed is for, one of :data:`SPEED_USES`. On oil-film (``"capone"``) bearings it sets the
        lower bound: ``"any"`` [0, max], ``"linearise"`` (modes, critical speeds: the film linearised,
        which needs rotation) (0, max], ``"integrate"`` (a simulation, which never runs below
        ``solver.min_speed_rpm``, MODEL.md §9.5) [min, max]. Linear bearings accept [0, max] for every use.

    Returns
    -------
    tuple
        ``(lo, lo_closed, hi, valid)``: the bounds [rpm], whether ``lo`` itself is accepted, and the
        ``valid`` text of the ConfigError for a speed outside.
    """
    if use not in SPEED_USES:
        raise ValueError(f"use = {use!r}: one of {SPEED_USES}")
    s = cfg.solver
    top = _fmt(s.max_speed_rpm)
    film = cfg.bearing.model == "capone"
    if film and use == "linearise":
        return 0.0, False, s.max_speed_rpm, (f"a finite speed in (0, {top}] (rpm; solver.max_speed_rpm; "
                                             "the oil film needs rotation)")
    if film and use == "integrate":
        return s.min_speed_rpm, True, s.max_speed_rpm, (
            f"a finite speed in [{_fmt(s.min_speed_rpm)}, {top}] (rpm; solver.min_speed_rpm.."
            "solver.max_speed_rpm: the oil film needs rotation)")
    return 0.0, True, s.max_speed_rpm, f"a finite speed in [0, {top}] (rpm; solver.max_speed_rpm)"


def validate_speed_rpm(speed_rpm: float, cfg: RigConfig, key: str = "--speed-rpm", *, use: str = "any"
                       ) -> float:
    """Check a requested shaft speed against the rig's range for what it is used for.

    Parameters
    ----------
    speed_rpm : float
        Requested speed [rpm].
    cfg : RigConfig
        Supplies the range (see :func:`speed_range_rpm`).
    key : str
        Name reported in the error (the CLI flag or ROS parameter).
    use : str
        ``"any"``, ``"linearise"`` or ``"integrate"`` (:func:`speed_range_rpm`); the error states the one
        range that applies, whichever side the speed misses.

    Returns
    -------
    float
        ``speed_rpm`` as a float.

    Raises
    ------
    ConfigError
        If the speed is not a finite number in that range. Negative speeds are always invalid: the bearing
        force assumes rotation from +x towards +y (MODEL.md §9.2).
    """
    lo, lo_closed, hi, valid = speed_range_rpm(cfg, use)
    if isinstance(speed_rpm, bool) or not isinstance(speed_rpm, int | float):
        raise ConfigError(key, speed_rpm, valid)
    x = float(speed_rpm)
    if not (math.isfinite(x) and (lo <= x if lo_closed else lo < x) and x <= hi):
        raise ConfigError(key, speed_rpm, valid)
    return x


# ----------------------------------------------------------------------------------------------------------
# Dict handling, merging and overrides


def _known_keys(name: str) -> list[str]:
    return [f.name for f in dataclasses.fields(_SECTIONS[name])]


def _check_section_name(name: str) -> None:
    if name not in _SECTIONS:
        raise ConfigError(name, None, "an unknown section; known sections: " + ", ".join(_SECTIONS))


def _check_key(name: str, key: str) -> None:
    _check_section_name(name)
    if key not in _known_keys(name):
        raise ConfigError(
            f"{name}.{key}", None, f"an unknown key; known keys of [{name}]: " + ", ".join(_known_keys(name))
        )


def _merge(base: dict[str, dict[str, object]], update: Mapping[str, object]) -> dict[str, dict[str, object]]:
    """Merge a (possibly partial) nested mapping over ``base``, checking section and key names."""
    out = {name: dict(sec) for name, sec in base.items()}
    for name, sec in update.items():
        _check_section_name(name)
        if not isinstance(sec, Mapping):
            raise ConfigError(name, sec, f"a table [{name}] with keys: " + ", ".join(_known_keys(name)))
        for key, value in sec.items():
            _check_key(name, key)
            out.setdefault(name, {})[key] = value
    return out


def _set_dotted(data: dict[str, dict[str, object]], dotted: str, value: object) -> None:
    name, key = _split_dotted(dotted, value)
    data.setdefault(name, {})[key] = value


def _split_dotted(dotted: str, value: object) -> tuple[str, str]:
    """(section, key) of a known ``section.key``; a `ConfigError` naming it otherwise."""
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise ConfigError(dotted, value, "a dotted key 'section.key'; sections: " + ", ".join(_SECTIONS))
    name, key = parts
    _check_key(name, key)
    return name, key


def _build(data: Mapping[str, Mapping[str, object]]) -> RigConfig:
    """Build and validate a RigConfig from a complete nested mapping."""
    sections: dict[str, object] = {}
    n_el: int | None = None
    for name, cls in _SECTIONS.items():
        raw = data.get(name)
        if raw is None:
            raise ConfigError(name, None, "a required section (missing from the preset)")
        kwargs = {}
        for f in dataclasses.fields(cls):
            key = f"{name}.{f.name}"
            if f.name not in raw:
                raise ConfigError(key, None, "a required key (missing from the preset)")
            kwargs[f.name] = _coerce(key, raw[f.name], f.metadata["rule"], n_el)
        sections[name] = cls(**kwargs)
        if name == "shaft":
            # Range-check the mesh before node numbers are checked against it.
            _check_section("shaft", sections[name], None)
            n_el = sections[name].n_elements  # type: ignore[attr-defined]
    return RigConfig(**sections)  # type: ignore[arg-type]


def config_to_dict(cfg: RigConfig) -> dict[str, dict[str, object]]:
    """Nested plain dict of ``cfg`` (tuples as lists), for JSON provenance and :func:`config_from_dict`."""
    out: dict[str, dict[str, object]] = {}
    for name in _SECTIONS:
        sec = getattr(cfg, name)
        values = {f.name: getattr(sec, f.name) for f in dataclasses.fields(sec)}
        out[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
    return out


def config_from_dict(data: Mapping[str, Mapping[str, object]]) -> RigConfig:
    """Build a configuration from a nested mapping, merged over the shipped preset (so it may be partial).

    Parameters
    ----------
    data : Mapping
        ``{"section": {"key": value}}``, e.g. the output of :func:`config_to_dict` or a parsed JSON record.

    Returns
    -------
    RigConfig
        The validated configuration.
    """
    return _build(_merge(_read_preset(DEFAULT_PRESET), data))


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)  # repr of a finite float is a valid TOML float and round-trips exactly
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # JSON string escapes are valid TOML basic-string escapes
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def config_to_toml(cfg: RigConfig) -> str:
    """TOML text of ``cfg``; ``load_config`` of this text gives back an equal configuration."""
    lines = ["# rotor_rig configuration (written by rotor_rig.config.config_to_toml)"]
    for name, sec in config_to_dict(cfg).items():
        lines.append("")
        lines.append(f"[{name}]")
        lines.extend(f"{key} = {_toml_value(value)}" for key, value in sec.items())
    return "\n".join(lines) + "\n"


def _parse_value(text: str) -> object:
    """Parse an override value as TOML; text that is not a TOML value is taken as a bare string."""
    try:
        parsed = tomllib.loads(f"v = {text}\n")
    except tomllib.TOMLDecodeError:
        return text
    # Text such as "1\nw = 2" parses to more than one key; treat it as a string, never as extra settings.
    return parsed["v"] if list(parsed) == ["v"] else text


def parse_override(text: str) -> tuple[str, object]:
    """Split ``"section.key=value"`` into the dotted key and the value parsed as TOML.

    Parameters
    ----------
    text : str
        E.g. ``"rub.stiffness=2e7"``, ``"bearing.model=linear"`` (a bare word is a string),
        ``"bearing.nodes=[2,13]"``, ``"rub.enabled=false"``.

    Returns
    -------
    tuple of (str, object)
        The dotted key and the parsed value (not yet validated).

    Raises
    ------
    ConfigError
        If the text has no ``=`` or an empty key.
    """
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError("override", text, "a 'section.key=value' string, e.g. 'rub.stiffness=2e7'")
    return key.strip(), _parse_value(raw.strip())


# ----------------------------------------------------------------------------------------------------------
# Files and presets


def _presets_dir() -> Any:
    # importlib.resources finds the data wherever the package is installed (site-packages or editable source).
    return resources.files("rotor_rig").joinpath("presets")


def list_presets() -> list[str]:
    """Names of the shipped presets (file stems of ``rotor_rig/presets/*.toml``), sorted."""
    return sorted(p.name[: -len(".toml")] for p in _presets_dir().iterdir() if p.name.endswith(".toml"))


def preset_path(name: str = DEFAULT_PRESET) -> Path:
    """Filesystem path of a shipped preset.

    Raises
    ------
    ConfigError
        If no preset of that name is shipped.
    """
    if name not in list_presets():
        raise ConfigError("preset", name, "one of " + ", ".join(repr(p) for p in list_presets()))
    return Path(str(_presets_dir().joinpath(f"{name}.toml")))


def _read_preset(name: str) -> dict[str, dict[str, object]]:
    if name not in list_presets():
        raise ConfigError("preset", name, "one of " + ", ".join(repr(p) for p in list_presets()))
    text = _presets_dir().joinpath(f"{name}.toml").read_text(encoding="utf-8")
    # Merging into nothing applies the same name checks to the shipped file as to a user's.
    return _merge({}, tomllib.loads(text))


def _read_toml_file(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ConfigError("--config", str(path), "an existing TOML file")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        reason = " ".join(str(exc).split())  # keep the error on one line
        raise ConfigError("--config", str(path), f"a readable, valid TOML file ({reason})") from exc


def load_config(path: str | Path | None = None, overrides: Sequence[str] = ()) -> RigConfig:
    """Load the rig configuration: the shipped preset, a user file merged over it, then overrides.

    Parameters
    ----------
    path : str or Path or None
        A TOML file; it may be partial (missing keys keep the preset's values). ``None`` loads the
        ``nan2025`` preset alone.
    overrides : Sequence[str]
        ``"section.key=value"`` strings applied in order after the file, the value parsed as a TOML value
        (a bare word is taken as a string).

    Returns
    -------
    RigConfig
        The validated configuration.

    Raises
    ------
    ConfigError
        For a missing or unparseable file (key ``"--config"``), a malformed override, an unknown section or
        key, a wrong type or a value out of range.
    """
    data = _read_preset(DEFAULT_PRESET)
    if path is not None:
        data = _merge(data, _read_toml_file(Path(path)))
    if isinstance(overrides, str):
        # A lone string is a Sequence of characters; it can only mean one override.
        overrides = [overrides]
    for text in overrides:
        key, value = parse_override(text)
        _set_dotted(data, key, value)
    return _build(data)
