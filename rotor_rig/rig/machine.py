"""The simulated machine from the simulator node's settings: configuration and instrumentation, without ROS.

The node exposes every configuration key as a parameter ``section.key``; `rig_config` applies, over the config
file (or the preset), the parameters that differ from it and then the ``--set``-style override strings.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..config import RigConfig, config_to_dict, load_config, parse_override
from ..errors import ConfigError
from ..probes import ProbeSetup, Runout, default_probes, parse_probe


def config_parameters(config_file: str | None) -> dict[str, object]:
    """Every configuration key as ``section.key`` with its value in ``config_file`` (None: the preset)."""
    return {f"{section}.{key}": value for section, values in config_to_dict(load_config(config_file)).items()
            for key, value in values.items()}


def rig_config(config_file: str | None, defaults: Mapping[str, object], parameters: Mapping[str, object],
               overrides: Sequence[str]) -> RigConfig:
    """The configuration: ``config_file``, then the ``parameters`` that differ from their ``defaults``
    (`config_parameters`), then the ``section.key=value`` strings of ``overrides``.

    Raises
    ------
    ConfigError
        Naming the first bad key, value and what is allowed.
    """
    cfg = load_config(config_file)
    changed = {}
    for name, default in defaults.items():
        value = parameters[name]
        value = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else value
        if value != default:
            changed[name] = value
    if changed:
        cfg = cfg.with_overrides(changed)
    if overrides:
        cfg = cfg.with_overrides(dict(parse_override(t) for t in overrides))
    return cfg


def probe_setup(cfg: RigConfig, specs: Sequence[str], noise_m: float, runout_m: Sequence[float],
                runout_phase_deg: Sequence[float], gap_voltage: bool, seed: int) -> ProbeSetup:
    """The instrumentation: ``NAME:NODE:ANGLE_DEG`` probe specs (none: `default_probes`), white noise (m),
    runout amplitudes (m) and phases (deg) per harmonic, gap volts instead of metres, the noise seed.

    Raises
    ------
    ConfigError
        A probe on a node the model lacks, or runout phases without amplitudes.
    """
    probes = tuple(parse_probe(s) for s in specs) if specs else default_probes(cfg)
    for p in probes:
        if p.node > cfg.n_nodes:
            raise ConfigError("probes", f"{p.name}:{p.node}", f"a node number in 1..{cfg.n_nodes}")
    runout = Runout(tuple(runout_m), tuple(runout_phase_deg)) if runout_m else None
    if runout_phase_deg and not runout_m:
        raise ConfigError("probe_runout_phase_deg", list(runout_phase_deg),
                          "needs probe_runout_m (one amplitude each)")
    return ProbeSetup(probes, float(noise_m), runout, bool(gap_voltage), int(seed))
