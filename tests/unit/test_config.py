"""Tests of rotor_rig.config: the preset, overrides, validation errors, round trip and immutability."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from rotor_rig.config import (  # _SECTIONS, _bound, _describe: the field rules, for their texts
    _SECTIONS,
    SPEED_USES,
    BearingConfig,
    DiskConfig,
    RigConfig,
    _bound,
    _describe,
    config_from_dict,
    config_to_dict,
    config_to_toml,
    list_presets,
    load_config,
    parse_override,
    preset_path,
    speed_range_rpm,
    validate_speed_rpm,
)
from rotor_rig.errors import ConfigError, RotorRigError

SECTIONS = (
    "shaft",
    "disk1",
    "disk2",
    "unbalance",
    "bearing",
    "bearing1",
    "bearing2",
    "rub",
    "stator",
    "crack",
    "damping",
    "torsion",
    "gravity",
    "reduction",
    "solver",
)


@pytest.fixture(scope="module")
def cfg() -> RigConfig:
    return load_config()


@contextmanager
def _raises(key: str, *fragments: str) -> Iterator[None]:
    """Expect a ConfigError for ``key``: one line naming the key, its valid range and each fragment."""
    with pytest.raises(ConfigError) as info:
        yield
    err = info.value
    msg = str(err)
    assert err.key == key, msg
    assert key in msg
    assert "\n" not in msg
    assert err.valid and err.valid in msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"


# ----------------------------------------------------------------------------------------------------------
# The preset


def test_preset_lists_and_path() -> None:
    assert "nan2025" in list_presets()
    p = preset_path()
    assert p.is_file() and p.name == "nan2025.toml"
    assert preset_path("nan2025") == p


def test_unknown_preset() -> None:
    with _raises("preset", "nan2025"):
        preset_path("nope")


def test_preset_matches_model_md(cfg: RigConfig) -> None:
    # MODEL.md §1.1 (paper) and the DECISIONs of §1.2, §3.2, §5.3, §6.1, §6.4, §7, §8.4, §9.5.
    s = cfg.shaft
    assert (s.youngs_modulus, s.density, s.poisson, s.diameter) == (2.11e11, 7850.0, 0.3, 0.02)
    assert (s.n_elements, s.element_length, s.shear_formula) == (14, 0.05, "cowper")
    assert cfg.n_nodes == 15
    assert cfg.disk1 == DiskConfig(8, 2.45, 0.10, 1.23e-2, 6.15e-3, 0.5e-3, 2e-3, 0.0)
    assert cfg.disk2 == DiskConfig(14, 1.385, 0.075, 3.9e-3, 1.95e-3, 0.5e-3, 1e-3, 0.0)
    assert (cfg.unbalance.law, cfg.unbalance.ramp_term) == ("disk_mass", True)
    assert cfg.bearing == BearingConfig(
        model="capone",
        nodes=(2, 13),
        clearance=1.1e-4,
        radius=0.025,
        length=0.012,
        viscosity=0.018,
        eps_max=0.995,
        linear_stiffness=5e6,
        linear_damping=1e3,
        bushing=True,
        bushing_onset=0.98,
        bushing_stiffness=1e8,
        bushing_damping=1e3,
    )
    r = cfg.rub
    assert (r.enabled, r.node, r.clearance, r.stiffness) == (True, 14, 0.45e-3, 1.5e7)
    assert (r.friction, r.dissipation, r.friction_velocity) == (0.1, 0.16, 1e-3)
    assert (cfg.damping.rayleigh_a, cfg.damping.rayleigh_b) == (6.102, 1.0462e-5)
    assert (cfg.torsion.drive, cfg.torsion.coupling_stiffness, cfg.torsion.modes) == ("ideal", 1e4, 2)
    assert cfg.gravity.g == 9.81
    assert cfg.reduction.cutoff_hz == 2000.0
    v = cfg.solver
    assert (v.method, v.rtol, v.steps_per_rev_min, v.probe_rate_hz) == ("rodas4", 1e-2, 32, 25600.0)
    assert (v.min_speed_rpm, v.max_speed_rpm, v.divergence_eps) == (100.0, 12000.0, 1.2)


def test_preset_types(cfg: RigConfig) -> None:
    # Integers written in the TOML for float keys come back as floats; node numbers stay ints.
    assert isinstance(cfg.bearing.nodes, tuple)
    assert all(type(n) is int for n in cfg.bearing.nodes)
    assert type(cfg.disk1.node) is int
    assert type(cfg.shaft.density) is float


def test_preset_has_a_comment_citing_model_md_on_every_key() -> None:
    for line in preset_path().read_text(encoding="utf-8").splitlines():
        if "=" in line and not line.lstrip().startswith("#"):
            assert "MODEL.md §" in line, line


def test_load_config_explicit_preset_path_equals_default(cfg: RigConfig) -> None:
    assert load_config(preset_path()) == cfg
    assert load_config(str(preset_path())) == cfg


# ----------------------------------------------------------------------------------------------------------
# Overrides and partial files


@pytest.mark.parametrize(
    ("text", "section", "name", "expected"),
    [
        ("disk1.node=7", "disk1", "node", 7),
        ("bearing.model=linear", "bearing", "model", "linear"),
        ('bearing.model="linear"', "bearing", "model", "linear"),
        ("rub.stiffness=2e7", "rub", "stiffness", 2e7),
        ("rub.stiffness=20000000", "rub", "stiffness", 2e7),
        ("bearing.nodes=[3,12]", "bearing", "nodes", (3, 12)),
        (" bearing.nodes = [ 2, 13 ] ", "bearing", "nodes", (2, 13)),
        ("rub.enabled=false", "rub", "enabled", False),
        ("shaft.shear_formula=hutchinson", "shaft", "shear_formula", "hutchinson"),
        ("solver.steps_per_rev_min=128", "solver", "steps_per_rev_min", 128),
    ],
)
def test_overrides_each_type(text: str, section: str, name: str, expected: object) -> None:
    value = getattr(getattr(load_config(overrides=[text]), section), name)
    assert value == expected
    assert type(value) is type(expected)


def test_overrides_apply_in_order_after_file(tmp_path: Path) -> None:
    f = tmp_path / "user.toml"
    f.write_text("[rub]\nstiffness = 3e7\nclearance = 0.3e-3\n", encoding="utf-8")
    cfg = load_config(f, ["rub.stiffness=4e7", "rub.stiffness=5e7"])
    assert cfg.rub.stiffness == 5e7
    assert cfg.rub.clearance == 0.3e-3
    assert cfg.rub.friction == 0.1  # untouched keys keep the preset's value


def test_partial_file_merges_over_preset(tmp_path: Path, cfg: RigConfig) -> None:
    f = tmp_path / "partial.toml"
    f.write_text("[disk1]\nnode = 7\n\n[solver]\nmethod = 'rodas3'\n", encoding="utf-8")
    got = load_config(f)
    assert got.disk1.node == 7 and got.solver.method == "rodas3"
    assert got.disk1.mass == cfg.disk1.mass
    assert got.bearing == cfg.bearing


def test_single_string_override_is_one_override() -> None:
    assert load_config(overrides="rub.enabled=false").rub.enabled is False  # type: ignore[arg-type]


def test_parse_override() -> None:
    assert parse_override("rub.stiffness=2e7") == ("rub.stiffness", 2e7)
    assert parse_override("bearing.model=linear") == ("bearing.model", "linear")
    assert parse_override("bearing.nodes=[2,13]") == ("bearing.nodes", [2, 13])
    # Text that would parse to extra keys stays one string value.
    assert parse_override("rub.stiffness=1\nrub = 2") == ("rub.stiffness", "1\nrub = 2")


def test_with_overrides(cfg: RigConfig) -> None:
    new = cfg.with_overrides({"rub.stiffness": 2e7, "bearing.nodes": [3, 12], "disk2.node": 15})
    assert new.rub.stiffness == 2e7 and new.bearing.nodes == (3, 12) and new.disk2.node == 15
    assert cfg.rub.stiffness == 1.5e7  # the original is unchanged
    with _raises("rub.clearance", "> 0"):
        cfg.with_overrides({"rub.clearance": 0.0})
    with _raises("rub.stiff", "stiffness"):
        cfg.with_overrides({"rub.stiff": 1.0})


@pytest.mark.parametrize("overrides", [
    {"rub.clearance": 0.3e-3}, {"disk2.eccentricity": 1e-3, "disk2.phase_deg": 30},
    {"bearing.nodes": [2, 13]}, {"stator.offset_x": 1e-4, "bearing1.preload_n": 100},
    {"solver.method": "rodas3"}, {"shaft.n_elements": 20, "disk2.node": 21, "rub.node": 21},
    {"solver.max_speed_rpm": 50.0}, {"rub.clearance": -1.0}, {"crack.stiffness_loss": 0.7},
    {"bearing.nodes": [2, 99]}, {"shaft.n_elements": 10}, {"disk1.node": 99}, {"solver.method": "x"},
    {"gravity.enabled": 1}, {"disk1.eccentricity": float("nan")},
])
def test_with_overrides_is_a_full_rebuild(cfg: RigConfig, overrides: dict) -> None:
    """Only the changed keys are checked (a ramp makes a configuration per millisecond): the result, or
    the error, must be the one a configuration built and validated from scratch gives."""
    data = config_to_dict(cfg)
    for dotted, value in overrides.items():
        name, key = dotted.split(".")
        data[name][key] = value
    try:
        expected: object = config_from_dict(data)
    except ConfigError as e:
        expected = str(e)
    try:
        got: object = cfg.with_overrides(overrides)
    except ConfigError as e:
        got = str(e)
    assert got == expected
    if isinstance(got, RigConfig):
        assert got.with_overrides({}) == got


def test_n_nodes_follows_mesh() -> None:
    cfg = load_config(overrides=["shaft.n_elements=20", "disk2.node=21", "rub.node=21"])
    assert cfg.n_nodes == 21
    with _raises("disk2.node", "1..11"):
        load_config(overrides=["shaft.n_elements=10"])


# ----------------------------------------------------------------------------------------------------------
# Errors: each names the key and the valid range on one line


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        ("bearing.clearance=0", "bearing.clearance", "[1e-06, 0.01] (m)"),
        ("bearing.clearance=-1e-4", "bearing.clearance", "[1e-06, 0.01] (m)"),
        ("bearing.clearance=1e-300", "bearing.clearance", "[1e-06, 0.01] (m)"),
        ("bearing.clearance=1e300", "bearing.clearance", "[1e-06, 0.01] (m)"),
        ("bearing.radius=2", "bearing.radius", "(0, 1] (m)"),
        ("bearing.length=2", "bearing.length", "(0, 1] (m)"),
        ("bearing.viscosity=1e300", "bearing.viscosity", "(0, 10] (Pa s)"),
        ("shaft.density=1e308", "shaft.density", "(0, 100000] (kg/m^3)"),
        ("disk1.mass=1e308", "disk1.mass", "(0, 10000] (kg)"),
        ("gravity.g=1e300", "gravity.g", "[0, 100] (m/s^2)"),
        ("gravity.g=-1", "gravity.g", "[0, 100] (m/s^2)"),
        ("rub.stiffness=1e15", "rub.stiffness", "(0, 1e+12] (N/m^1.5)"),
        ("rub.clearance=0.0", "rub.clearance", "> 0 (m)"),
        ("disk1.node=0", "disk1.node", "1..15"),
        ("disk1.node=16", "disk1.node", "1..15"),
        ("rub.node=16", "rub.node", "1..15"),
        ("bearing.nodes=[2,16]", "bearing.nodes", "1..15"),
        ("bearing.nodes=[2,2]", "bearing.nodes", "2 distinct"),
        ("bearing.nodes=[2,3,13]", "bearing.nodes", "2 distinct"),
        ("shaft.poisson=0.5", "shaft.poisson", "(0, 0.5)"),
        ("shaft.n_elements=0", "shaft.n_elements", "1..200"),
        ("shaft.n_elements=201", "shaft.n_elements", "1..200"),
        ("disk1.eccentricity=-1e-3", "disk1.eccentricity", ">= 0"),
        ("disk2.mass=0", "disk2.mass", "(0, 10000] (kg)"),
        ("bearing.eps_max=1.0", "bearing.eps_max", "(0, 1)"),
        ("bearing.bushing_onset=0", "bearing.bushing_onset", "(0, 1)"),
        ("damping.rayleigh_a=-1", "damping.rayleigh_a", ">= 0"),
        ("rub.friction=-0.1", "rub.friction", ">= 0"),
        ("rub.dissipation=-0.1", "rub.dissipation", ">= 0"),
        ("solver.rtol=0.2", "solver.rtol", "(0, 0.1]"),
        ("solver.rtol=0", "solver.rtol", "(0, 0.1]"),
        ("solver.steps_per_rev_min=7", "solver.steps_per_rev_min", "8..4096"),
        ("solver.steps_per_rev_min=100000000", "solver.steps_per_rev_min", "8..4096"),
        ("solver.probe_rate_hz=0", "solver.probe_rate_hz", "[100, 1e+06] (Hz)"),
        ("solver.probe_rate_hz=99", "solver.probe_rate_hz", "[100, 1e+06] (Hz)"),
        ("solver.probe_rate_hz=1e9", "solver.probe_rate_hz", "[100, 1e+06] (Hz)"),
        ("solver.min_speed_rpm=-1", "solver.min_speed_rpm", ">= 0"),
        ("solver.max_speed_rpm=50", "solver.max_speed_rpm", "min_speed_rpm"),
        ("torsion.modes=15", "torsion.modes", "0..14"),
        ("torsion.modes=-1", "torsion.modes", "0..14"),
        ("bearing.viscosity=nan", "bearing.viscosity", "finite"),
        ("shaft.youngs_modulus=inf", "shaft.youngs_modulus", "finite"),
    ],
)
def test_range_errors(override: str, key: str, fragment: str) -> None:
    with _raises(key, fragment):
        load_config(overrides=[override])


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        ("rub.stiffness=true", "rub.stiffness", "a finite number in (0, 1e+12]"),  # bool is not a number
        ("rub.stiffness=stiff", "rub.stiffness", "a finite number in (0, 1e+12]"),  # a string is not a number
        ('rub.stiffness="2e7"', "rub.stiffness", "a finite number in (0, 1e+12]"),
        ("disk1.node=8.0", "disk1.node", "integer"),  # a float is not a node number
        ("disk1.node=true", "disk1.node", "integer"),
        ("rub.enabled=1", "rub.enabled", "true or false"),
        ("rub.enabled=yes", "rub.enabled", "true or false"),
        ("bearing.nodes=2", "bearing.nodes", "a list of 2"),
        ("bearing.model=3", "bearing.model", "'capone', 'linear'"),
    ],
)
def test_type_errors(override: str, key: str, fragment: str) -> None:
    with _raises(key, fragment):
        load_config(overrides=[override])


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        ("bearing.model=ocvirk", "bearing.model", "'capone', 'linear'"),
        ("shaft.shear_formula=timoshenko", "shaft.shear_formula", "'cowper', 'hutchinson', 'paper'"),
        ("unbalance.law=mb", "unbalance.law", "'disk_mass', 'unbalance_mass'"),
        ("torsion.drive=motor", "torsion.drive", "'ideal', 'coupling'"),
        ("solver.method=rk45", "solver.method", "'rodas3', 'rodas4'"),
    ],
)
def test_bad_enum(override: str, key: str, fragment: str) -> None:
    with _raises(key, fragment):
        load_config(overrides=[override])


def test_unknown_key_lists_known_keys() -> None:
    with _raises("rub.stifness", "stiffness", "clearance"):
        load_config(overrides=["rub.stifness=2e7"])


def test_unknown_section_lists_sections() -> None:
    with _raises("rotor", *SECTIONS):
        load_config(overrides=["rotor.speed=3000"])


def test_unknown_section_and_key_in_file(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text("[casing]\nmodulus = 2.08e9\n", encoding="utf-8")
    with _raises("casing", "shaft"):
        load_config(f)
    f.write_text("[shaft]\nlength = 0.7\n", encoding="utf-8")
    with _raises("shaft.length", "element_length"):
        load_config(f)
    f.write_text("shaft = 3\n", encoding="utf-8")
    with _raises("shaft", "table"):
        load_config(f)


@pytest.mark.parametrize("text", ["rub.stiffness", "rub.stiffness 2e7", "=3", ""])
def test_malformed_override(text: str) -> None:
    with _raises("override", "section.key=value"):
        load_config(overrides=[text])
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[text])
    assert repr(text) in str(info.value)


@pytest.mark.parametrize("text", ["stiffness=2e7", "a.b.c=1", ".x=1"])
def test_override_key_not_dotted(text: str) -> None:
    key = text.partition("=")[0]
    with _raises(key, "section.key"):
        load_config(overrides=[text])


def test_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.toml"
    with _raises("--config", "TOML file", str(missing)):
        load_config(missing)


def test_unparseable_file(tmp_path: Path) -> None:
    f = tmp_path / "broken.toml"
    f.write_text("[rub\nstiffness = \n", encoding="utf-8")
    with _raises("--config", "valid TOML"):
        load_config(f)


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    with _raises("--config", "TOML file"):
        load_config(tmp_path)


def test_config_error_is_rotor_rig_error_and_value_error() -> None:
    with pytest.raises(ConfigError) as info:
        load_config(overrides=["rub.clearance=0"])
    assert isinstance(info.value, RotorRigError) and isinstance(info.value, ValueError)
    assert info.value.value == 0


def test_direct_construction_is_validated(cfg: RigConfig) -> None:
    with _raises("rub.clearance", "> 0"):
        dataclasses.replace(cfg, rub=dataclasses.replace(cfg.rub, clearance=-1.0))
    with _raises("disk1.node", "1..15"):
        dataclasses.replace(cfg, disk1=dataclasses.replace(cfg.disk1, node=99))


# ----------------------------------------------------------------------------------------------------------
# Speed validation


@pytest.mark.parametrize("speed", [0, 0.0, 100, 5200.0, 12000.0])
def test_valid_speed(cfg: RigConfig, speed: float) -> None:
    assert validate_speed_rpm(speed, cfg) == float(speed)


@pytest.mark.parametrize("speed", [-1.0, -0.001, 12000.5, float("nan"), float("inf"), True, "5200"])
def test_invalid_speed(cfg: RigConfig, speed: float) -> None:
    with _raises("--speed-rpm", "[0, 12000]", "rpm"):
        validate_speed_rpm(speed, cfg)


def test_speed_key_is_reported(cfg: RigConfig) -> None:
    with _raises("speed_rpm", "[0, 12000]"):
        validate_speed_rpm(-5.0, cfg, key="speed_rpm")


@pytest.mark.parametrize(("use", "valid", "lo", "hi"), [
    ("any", "[0, 12000]", 0.0, 12000.0),
    ("linearise", "(0, 12000]", 1e-9, 12000.0),
    ("integrate", "[100, 12000]", 100.0, 12000.0),
])
def test_speed_range_is_one_range_for_both_sides(cfg: RigConfig, use: str, valid: str, lo: float,
                                                 hi: float) -> None:
    """Issue 10 item 15: the range stated for a speed below it is the range stated for one above it, and
    is what is accepted (``modes`` once said [0, 12000] for -100 and (0, 12000] for 0)."""
    assert validate_speed_rpm(lo, cfg, use=use) == lo
    assert validate_speed_rpm(hi, cfg, use=use) == hi
    for bad in (-100.0, 0.0 if lo > 0 else -1e-9, 50.0 if lo == 100.0 else -50.0, 12000.5, float("nan")):
        with _raises("--speed-rpm", valid, "rpm"):
            validate_speed_rpm(bad, cfg, use=use)


@pytest.mark.parametrize("use", SPEED_USES)
def test_linear_bearings_accept_standstill_for_every_use(use: str) -> None:
    cfg = load_config(overrides=["bearing.model=linear"])
    assert speed_range_rpm(cfg, use)[:3] == (0.0, True, 12000.0)
    assert validate_speed_rpm(0, cfg, use=use) == 0.0
    with _raises("--speed-rpm", "[0, 12000]"):
        validate_speed_rpm(-1.0, cfg, use=use)


def test_stated_ranges_match_what_is_accepted() -> None:
    """Every numeric key: a value at each stated bound is accepted exactly when the text says the bound is
    included, and refused with that text otherwise (issue 10 item 15: no message may state another range)."""
    n_el = load_config().shaft.n_elements
    for name, cls in _SECTIONS.items():
        for f in dataclasses.fields(cls):
            rule = f.metadata["rule"]
            if rule.kind not in ("float", "int"):
                continue
            key, text = f"{name}.{f.name}", _describe(rule, n_el)
            for bound, closed in ((rule.lo, rule.lo_closed), (rule.hi, rule.hi_closed)):
                b = _bound(bound, n_el)
                if b is None:
                    continue
                value = int(b) if rule.kind == "int" else float(b)
                try:
                    load_config(overrides=[f"{key}={value!r}"])
                    own_verdict = True
                except ConfigError as exc:
                    # Another key's check (a disk node beyond a shorter mesh) says nothing about this one.
                    own_verdict = exc.key != key
                    if not own_verdict:
                        assert exc.valid == text, (key, value)
                assert own_verdict == (closed or rule.kind == "int"), (key, value, text)


# ----------------------------------------------------------------------------------------------------------
# Round trip and immutability


def test_round_trip_toml(tmp_path: Path) -> None:
    overrides = ["bearing.model=linear", "rub.stiffness=2.345678901234e7", "bearing.nodes=[3,12]"]
    cfg = load_config(overrides=overrides)
    f = tmp_path / "rt.toml"
    f.write_text(config_to_toml(cfg), encoding="utf-8")
    assert load_config(f) == cfg


def test_round_trip_dict_and_json(cfg: RigConfig) -> None:
    d = config_to_dict(cfg)
    assert list(d) == list(SECTIONS)
    assert d["bearing"]["nodes"] == [2, 13]
    assert config_from_dict(json.loads(json.dumps(d))) == cfg
    assert config_from_dict({"rub": {"enabled": False}}).rub.enabled is False


def test_fields_named_like_sections(cfg: RigConfig) -> None:
    assert tuple(f.name for f in dataclasses.fields(RigConfig)) == SECTIONS


def test_frozen(cfg: RigConfig) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.rub.stiffness = 2e7  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.rub = cfg.rub  # type: ignore[misc]
    with pytest.raises((dataclasses.FrozenInstanceError, AttributeError, TypeError)):
        cfg.extra = 1  # type: ignore[attr-defined]


def test_hashable_and_equal(cfg: RigConfig) -> None:
    assert load_config() == cfg
    assert hash(load_config()) == hash(cfg)
