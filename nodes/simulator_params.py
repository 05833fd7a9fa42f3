"""The simulator node's ROS parameters: declared with their defaults, checked, and vetted when set live.

Model parameters are ROS parameters named ``section.key`` (e.g. ``rub.clearance``) with the config file's or
preset's values as defaults; ``config_file`` and ``overrides`` (``section.key=value`` strings, as ``--set``)
apply too, in the order config_file, parameters, overrides. They are validated at start (exit 2 with the
reason) and fixed while running: /rig/reset rebuilds with new overrides. The start-only ones (chunk length,
lookahead, probes, the start fault schedule ``faults`` or ``faults_file`` ...) are read once; only
``real_time_factor`` can be set live (`vet`). Faults change live by /rig/fault_command instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from rotor_rig.config import RigConfig
from rotor_rig.errors import ConfigError
from rotor_rig.faults import FaultSchedule, parse_faults
from rotor_rig.probes import ProbeSetup
from rotor_rig.rig.machine import config_parameters, probe_setup, rig_config

START_PARAMS = ("config_file", "overrides", "chunk_s", "lookahead_chunks", "stats_period_s", "probes",
                "await_subscribers", "stop_at_s", "probe_noise_m", "probe_runout_m", "probe_runout_phase_deg",
                "gap_voltage", "noise_seed", "start_paused", "faults", "faults_file", "fault_lead_s")
STRINGS, DOUBLES = Parameter.Type.STRING_ARRAY, Parameter.Type.DOUBLE_ARRAY


@dataclass(frozen=True)
class SimulatorSettings:
    """What the node reads at start: run parameters, the model parameters' defaults, the probe setup."""

    config_file: str | None
    base_overrides: tuple[str, ...]
    real_time_factor: float
    chunk_s: float
    lookahead_chunks: int
    stats_period_s: float
    model_keys: dict[str, object]  # ``section.key`` -> its value in the config file (the parameter's default)
    start_paused: bool
    stop_at_s: float
    await_subscribers: tuple[str, ...]
    faults: FaultSchedule  # the schedule every run (and every run after /rig/reset) starts with
    fault_lead_s: float  # how far ahead of the published time a live fault "as soon as possible" acts

    def config(self, node: Node, reset_overrides: list[str]) -> RigConfig:
        """The configuration: config_file, then parameters that differ from it, then the override strings."""
        return _config(node, self.config_file, self.model_keys, [*self.base_overrides, *reset_overrides])


def declare(node: Node) -> tuple[SimulatorSettings, RigConfig, ProbeSetup]:
    """Declare every parameter of ``node``; the settings, the configuration and the probe setup.

    Raises
    ------
    ConfigError
        The first bad parameter, with what is allowed (the node exits 2 with it).
    """
    param = node.declare_parameter
    config_file = param("config_file", "").value or None
    base_overrides = tuple(param("overrides", STRINGS).value or [])
    rtf = check_rtf(param("real_time_factor", 1.0).value)
    chunk_s = _checked("chunk_s", float(param("chunk_s", 0.01).value), lambda v: 1e-4 <= v <= 1.0,
                       "a chunk length in [1e-4, 1] s")
    # Chunks computed ahead of their publication: absorbs solver slow-downs (a rub onset can take several
    # chunk periods to integrate) and pauses of the process. The speed node's lead_s must exceed
    # (lookahead_chunks + 1) chunks, or commands are applied late.
    lookahead = int(param("lookahead_chunks", 10).value)
    if not 1 <= lookahead <= 1000:
        raise ConfigError("lookahead_chunks", lookahead, "an integer in [1, 1000]")
    stats_period_s = _checked("stats_period_s", float(param("stats_period_s", 1.0).value),
                              lambda v: v > 0, "a period > 0 s")
    model_keys = config_parameters(config_file)
    for name, default in model_keys.items():
        desc = ParameterDescriptor(dynamic_typing=True, description=f"rig configuration {name}")
        param(name, default, desc)
    cfg = _config(node, config_file, model_keys, list(base_overrides))
    setup = probe_setup(cfg, param("probes", STRINGS).value or [], float(param("probe_noise_m", 0.0).value),
                        list(param("probe_runout_m", DOUBLES).value or []),
                        list(param("probe_runout_phase_deg", DOUBLES).value or []),
                        bool(param("gap_voltage", False).value), int(param("noise_seed", 0).value))
    start_paused = bool(param("start_paused", False).value)
    # Pause by itself once this much simulation time is published (0: run on): a scripted run ends exactly at
    # its profile's end, whatever the pace.
    stop_at_s = _checked("stop_at_s", float(param("stop_at_s", 0.0).value), lambda v: v >= 0,
                         "a simulation time >= 0 s (0: no stop)")
    # Nodes that must get everything from the first sample (a recorder, the diagnostics): nothing goes out
    # before our writers have matched their readers. The graph showing their subscriptions is not enough: a
    # writer matches a discovered reader a little later.
    awaited = tuple(param("await_subscribers", STRINGS).value or [])
    faults = start_faults(str(param("faults", "").value), str(param("faults_file", "").value))
    faults.check(cfg)
    # Like the speed node's lead_s: more than the lookahead, or live faults act late.
    lead = _checked("fault_lead_s", float(param("fault_lead_s", 0.25).value), lambda v: 0 <= v <= 10,
                    "a lead time in [0, 10] s")
    settings = SimulatorSettings(config_file, base_overrides, rtf, chunk_s, lookahead, stats_period_s,
                                 model_keys, start_paused, stop_at_s, awaited, faults, lead)
    return settings, cfg, setup


def start_faults(text: str, file: str) -> FaultSchedule:
    """The start schedule: parameter ``faults`` (entries ``T:KEY=VALUE[/RAMP_S],...``) or ``faults_file``
    (a file of them, as `rotor-rig run` / `up` write ``<run dir>/faults.txt``), not both; empty: none."""
    if text and file:
        raise ConfigError("faults_file", file, "either faults or faults_file, not both")
    if file:
        return parse_faults(Path(file), "faults_file")
    return parse_faults(text, "faults") if text.strip() else FaultSchedule.empty()


def vet(params: list[Parameter], model_keys: dict[str, object]) -> SetParametersResult:
    """Whether ``params`` may be set while running (only real_time_factor may), with the reason if not."""
    for p in params:
        if p.name == "real_time_factor":
            try:
                check_rtf(p.value)
            except ConfigError as e:
                return SetParametersResult(successful=False, reason=str(e))
        elif p.name == "use_sim_time":
            if p.value:
                return SetParametersResult(successful=False,
                                           reason="use_sim_time: the simulator publishes /clock itself")
        elif p.name in model_keys:
            reason = (f"{p.name} is fixed while running: call /rig/reset with overrides "
                      f"['{p.name}=<value>'] to rebuild the model")
            return SetParametersResult(successful=False, reason=reason)
        elif p.name in START_PARAMS:
            return SetParametersResult(successful=False, reason=f"{p.name} is read at start only")
    return SetParametersResult(successful=True)


def check_rtf(value: object) -> float:
    """``value`` as a real-time factor in [0, 1000] (0: as fast as possible), else a ConfigError."""
    try:
        rtf = float(value)
    except (TypeError, ValueError):
        rtf = math.nan
    if not (math.isfinite(rtf) and 0 <= rtf <= 1000):
        raise ConfigError("real_time_factor", value, "a pace in [0, 1000] (0: as fast as possible)")
    return rtf


def _config(node: Node, config_file: str | None, model_keys: dict[str, object],
            overrides: list[str]) -> RigConfig:
    values = {name: node.get_parameter(name).value for name in model_keys}
    return rig_config(config_file, model_keys, values, overrides)


def _checked(name: str, value: float, ok: Callable[[float], bool], valid: str) -> float:
    """``value`` if finite and ``ok(value)``; else a ConfigError naming ``name`` and what is ``valid``."""
    if not (math.isfinite(value) and ok(value)):
        raise ConfigError(name, value, valid)
    return value
