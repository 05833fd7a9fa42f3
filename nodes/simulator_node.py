"""SimulatorNode: steps a `Simulator` in chunks paced to wall time and publishes the rig's measurements.

The speed comes from the speed-command node as `SpeedTrajectory` messages: the node starts (and restarts
after /rig/reset) on an initial trajectory (start_s = 0) and splices each later one in at its start_s, or,
when it arrives after the integrator passed start_s, from the first sample instant after the integrator's
time (`Simulator.earliest_change_s`; counted in SimStats.late_trajectories). So the simulated speed
depends on the trajectories alone, not on when they arrive.

Model parameters are ROS parameters named ``section.key`` (e.g. ``rub.clearance``) with the preset's values
as defaults; ``config_file`` and ``overrides`` (``section.key=value`` strings, as ``--set``) apply too, in the
order config_file, parameters, overrides. They are validated at start (exit 2 with the reason) and fixed while
running: /rig/reset rebuilds with new overrides. Only ``real_time_factor`` can be set live.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rotor_rig_msgs.srv import Reset, StepChunks
from std_srvs.srv import Trigger

from nodes import convert, topics
from nodes.spin import run_node
from rotor_rig.config import RigConfig, config_to_dict, load_config, parse_override
from rotor_rig.errors import ConfigError, RotorRigError
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeSetup, Runout, default_probes, keyphasor_times, parse_probe
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM, SpeedProfile
from rotor_rig.speed_command import CommanderStatus

MAX_CHUNKS_PER_TICK = 5  # catch-up limit, so a slow tick never starves the subscriptions
LATE_TOLERANCE = 0.5  # chunk periods a publication may trail its due instant (timer wake-up jitter)
TICKS_PER_CHUNK = 4  # timer wake-ups per chunk period: publication jitter <= a quarter period
MAX_STEP_CHUNKS = 100_000  # /rig/step_chunks limit per call (1000 s of simulation at 10-ms chunks)
START_PARAMS = ("config_file", "overrides", "chunk_s", "lookahead_chunks", "stats_period_s", "probes",
                "await_subscribers", "stop_at_s",
                "probe_noise_m",
                "probe_runout_m", "probe_runout_phase_deg", "gap_voltage", "noise_seed", "start_paused")


class SimulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("rig_simulator")
        self.config_file = self.declare_parameter("config_file", "").value or None
        overrides = self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY).value
        self.base_overrides = list(overrides or [])
        self.rtf = _check_rtf(self.declare_parameter("real_time_factor", 1.0).value)
        self.chunk_s = float(self.declare_parameter("chunk_s", 0.01).value)
        if not (math.isfinite(self.chunk_s) and 1e-4 <= self.chunk_s <= 1.0):
            raise ConfigError("chunk_s", self.chunk_s, "a chunk length in [1e-4, 1] s")
        # Chunks computed ahead of their publication: absorbs solver slow-downs (a rub onset can take several
        # chunk periods to integrate) and pauses of the process. The speed node's lead_s must exceed
        # (lookahead_chunks + 1) chunks, or commands are applied late.
        self.lookahead = int(self.declare_parameter("lookahead_chunks", 10).value)
        if not 1 <= self.lookahead <= 1000:
            raise ConfigError("lookahead_chunks", self.lookahead, "an integer in [1, 1000]")
        stats_period_s = float(self.declare_parameter("stats_period_s", 1.0).value)
        if not (math.isfinite(stats_period_s) and stats_period_s > 0):
            raise ConfigError("stats_period_s", stats_period_s, "a period > 0 s")
        self.model_keys = self._declare_model_parameters()
        self.cfg = self._config([])
        self.setup = self._probe_setup(self.cfg)
        self.reduced = reduce_model(build_model(self.cfg))
        self.paused = bool(self.declare_parameter("start_paused", False).value)
        # Pause by itself once this much simulation time is published (0: run on): a scripted run ends exactly
        # at its profile's end, whatever the pace.
        self.stop_at_s = float(self.declare_parameter("stop_at_s", 0.0).value)
        if not (math.isfinite(self.stop_at_s) and self.stop_at_s >= 0):
            raise ConfigError("stop_at_s", self.stop_at_s, "a simulation time >= 0 s (0: no stop)")
        # Nodes that must get everything from the first sample (a recorder, the diagnostics): nothing goes out
        # before our writers have matched their readers. The graph showing their subscriptions is not
        # enough: a writer matches a discovered reader a little later.
        awaited = self.declare_parameter("await_subscribers", Parameter.Type.STRING_ARRAY).value
        self.awaited = list(awaited or [])
        # After every declaration: the callback also vets declarations, and would refuse the start-only ones.
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.pub = {t.name: self.create_publisher(t.msgtype, t.name, t.qos) for t in
                    (topics.CLOCK, topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.GROUND_TRUTH,
                     topics.STATS)}
        self.create_subscription(topics.SPEED_TRAJECTORY.msgtype, topics.SPEED_TRAJECTORY.name,
                                 self._on_trajectory, topics.SPEED_TRAJECTORY.qos)
        self.create_service(Trigger, "/rig/pause", self._on_pause)
        self.create_service(Trigger, "/rig/resume", self._on_resume)
        self.create_service(StepChunks, "/rig/step_chunks", self._on_step_chunks)
        self.create_service(Reset, "/rig/reset", self._on_reset)

        self.resets = 0  # /rig/reset calls served, reported in SimStats
        self.timer = self.create_timer(_timer_period_ns(self.chunk_s, self.rtf) * 1e-9, self._tick,
                                       autostart=False)
        self._restart()
        self.create_timer(stats_period_s, self._publish_stats)

    # -- the pacing timer ------------------------------------------------------------------------------------
    @property
    def paused(self) -> bool:
        """Paused (/rig/pause, start_paused, stop_at_s reached, or stopped on an error)."""
        return self._paused

    @paused.setter
    def paused(self, value: bool) -> None:
        self._paused = bool(value)
        self._arm()

    def _arm(self) -> None:
        """Run the pacing timer only while there is work: paused, stopped or waiting for the initial
        trajectory, a timer still firing every chunk_s/rtf/4 (at rtf 0 a period of 0: a busy loop) would burn
        a core for nothing."""
        timer = getattr(self, "timer", None)
        if timer is None:
            return  # before the timer exists (the start_paused parameter)
        idle = self._paused or getattr(self, "sim", None) is None
        if idle and not timer.is_canceled():
            timer.cancel()
        elif not idle and timer.is_canceled():
            timer.reset()

    # -- configuration ---------------------------------------------------------------------------------------
    def _declare_model_parameters(self) -> dict[str, object]:
        """Every configuration key as a parameter ``section.key``, default = the config file's or preset's."""
        base = config_to_dict(load_config(self.config_file))
        declared = {}
        for section, values in base.items():
            for key, default in values.items():
                name = f"{section}.{key}"
                desc = ParameterDescriptor(dynamic_typing=True, description=f"rig configuration {name}")
                declared[name] = default
                self.declare_parameter(name, default, desc)
        return declared

    def _config(self, reset_overrides: list[str]) -> RigConfig:
        """The configuration: config_file, then parameters that differ from it, then the override strings."""
        cfg = load_config(self.config_file)
        changed = {}
        for name, default in self.model_keys.items():
            value = self.get_parameter(name).value
            value = list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else value
            if value != default:
                changed[name] = value
        if changed:
            cfg = cfg.with_overrides(changed)
        overrides = [*self.base_overrides, *reset_overrides]
        if overrides:
            cfg = cfg.with_overrides(dict(parse_override(t) for t in overrides))
        return cfg

    def _probe_setup(self, cfg: RigConfig) -> ProbeSetup:
        specs = self.declare_parameter("probes", Parameter.Type.STRING_ARRAY).value
        probes = tuple(parse_probe(s) for s in specs) if specs else default_probes(cfg)
        for p in probes:
            if p.node > cfg.n_nodes:
                raise ConfigError("probes", f"{p.name}:{p.node}", f"a node number in 1..{cfg.n_nodes}")
        noise = float(self.declare_parameter("probe_noise_m", 0.0).value)
        amps = list(self.declare_parameter("probe_runout_m", Parameter.Type.DOUBLE_ARRAY).value or [])
        phases = self.declare_parameter("probe_runout_phase_deg", Parameter.Type.DOUBLE_ARRAY).value
        phases = list(phases or [])
        gap_voltage = bool(self.declare_parameter("gap_voltage", False).value)
        seed = int(self.declare_parameter("noise_seed", 0).value)
        runout = Runout(tuple(amps), tuple(phases)) if amps else None
        if phases and not amps:
            raise ConfigError("probe_runout_phase_deg", phases, "needs probe_runout_m (one amplitude each)")
        return ProbeSetup(probes, noise, runout, gap_voltage, seed)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for p in params:
            if p.name == "real_time_factor":
                try:
                    _check_rtf(p.value)
                except ConfigError as e:
                    return SetParametersResult(successful=False, reason=str(e))
            elif p.name == "use_sim_time":
                if p.value:
                    return SetParametersResult(successful=False,
                                               reason="use_sim_time: the simulator publishes /clock itself")
            elif p.name in self.model_keys:
                reason = (f"{p.name} is fixed while running: call /rig/reset with overrides "
                          f"['{p.name}=<value>'] to rebuild the model")
                return SetParametersResult(successful=False, reason=reason)
            elif p.name in START_PARAMS:
                return SetParametersResult(successful=False, reason=f"{p.name} is read at start only")
        for p in params:
            if p.name == "real_time_factor":
                self._set_rtf(float(p.value))
        return SetParametersResult(successful=True)

    # -- run state -------------------------------------------------------------------------------------------
    def _restart(self) -> None:
        """Back to t = 0, waiting for an initial trajectory; publishes /clock 0 so the speed node restarts."""
        self.sim: Simulator | None = None
        self.chunks = self.computed = self.late = self.late_traj = 0
        self.error = ""  # why the run stopped, reported in SimStats
        # Computed chunks not yet published: (index, messages, simulation time at the chunk's end).
        self._ready: deque[tuple[int, list, float]] = deque()
        self.t_published = 0.0
        self._mode_msg, self._applied_s = None, 0.0  # the trajectory in force and when it took effect
        self._anchor()
        self._arm()
        self.pub[topics.CLOCK.name].publish(convert.clock_msg(0.0))

    def _anchor(self) -> None:
        """Restart the pacing from now: the next chunk to publish is due one chunk period from now."""
        self._wall0 = time.monotonic()
        self._chunk0 = self._ready[0][0] if self._ready else self.computed
        self._stats_mark = (self._wall0, self.t_published)

    def _set_rtf(self, rtf: float) -> None:
        self.rtf = rtf
        self._anchor()
        self.timer.timer_period_ns = _timer_period_ns(self.chunk_s, rtf)
        self.timer.reset()
        self._arm()  # reset() re-armed it: cancel again if idle

    def _on_trajectory(self, msg) -> None:
        if self.sim is None:
            if msg.start_s != 0.0:
                return  # from before a reset: the speed node answers our /clock 0 with a new initial one
            profile = SpeedProfile.from_knots(list(msg.t_s), np.asarray(msg.speed_rpm) * RPM)
            try:
                self.sim = Simulator(self.reduced, profile)
            except RotorRigError as e:
                self.error = f"simulation stopped at t = 0.0000 s: initial trajectory rejected: {e}"
                self.get_logger().error(self.error)
                self._publish_stats()  # at once: a caller waiting on the start (rotor-rig cmd reset-sim)
                return
            self.error = ""
            self._mode_msg, self._applied_s = msg, 0.0
            self._fill()
            self._anchor()
            self._arm()
            self.get_logger().info(f"started on trajectory {msg.sequence} at {msg.speed_rpm[0]:g} rpm")
            return
        # On time when its start is still ahead of the integrator; else from the first instant after it that
        # keeps the run reproducible from the recorded applied time.
        t_int = self.sim.integrator_t_s
        t_apply = msg.start_s if msg.start_s > t_int else self.sim.earliest_change_s
        if t_apply > msg.start_s:
            self.late_traj += 1
            late = t_apply - msg.start_s
            self.get_logger().warning(f"trajectory {msg.sequence} arrived {late:.4f} s after "
                                      f"its start {msg.start_s:.4f} s: applied from {t_apply:.4f} s")
        try:
            self.sim.update_profile(self.sim.profile.spliced(t_apply, list(msg.t_s), list(msg.speed_rpm)))
        except (RotorRigError, ValueError) as e:
            self.get_logger().error(f"trajectory {msg.sequence} rejected: {e}")
            return
        self._mode_msg, self._applied_s = msg, t_apply

    def _tick(self) -> None:
        """Publish each computed chunk when its time has come, and keep ``lookahead`` chunks computed ahead.

        A chunk is published at the wall-clock instant its last sample stands for (as a DAQ delivers a
        block once it is acquired), so the simulator computes ahead and a hiccup shorter than the
        lookahead costs nothing. It is late when published more than LATE_TOLERANCE chunk periods after
        that instant. At real_time_factor 0 each tick computes and publishes one chunk.
        """
        if self.paused or self.sim is None:
            return
        if self.awaited:
            if not self._subscribers_matched():
                return
            self.get_logger().info(f"matched {', '.join(self.awaited)} on every topic: running")
            self.awaited = []
            self._anchor()
        if self.rtf == 0:
            if self._ready or self._compute_or_stop():
                self._publish_next(count_late=False)
            return
        for _ in range(2 * MAX_CHUNKS_PER_TICK):
            now = time.monotonic()
            if self._ready and self._due(self._ready[0][0]) <= now:
                self._publish_next(count_late=True, now=now)
            elif len(self._ready) < self.lookahead and not self._at_stop():
                if not self._compute_or_stop():
                    return
            else:
                if not self._ready:
                    self._compute_or_stop()  # at stop_at_s with everything published: pause
                return

    def _subscribers_matched(self) -> bool:
        """Every awaited node subscribes to some of our topics, and our writers have matched every
        subscription the graph shows (a node announces its endpoints together, in one discovery burst)."""
        seen: set[str] = set()
        for name, pub in self.pub.items():
            infos = self.get_subscriptions_info_by_topic(name)
            seen |= {i.node_name for i in infos}
            if pub.get_subscription_count() < len(infos):
                return False
        return set(self.awaited) <= seen

    def _fill(self) -> None:
        """Compute the lookahead before the pacing starts, so the first chunks (the JIT-compiled solver's
        first calls among them) are not late."""
        while len(self._ready) < self.lookahead and not self.error and self._compute_or_stop():
            pass

    def _due(self, k: int) -> float:
        """Wall time at which chunk k is due: when its last sample's time has come."""
        return self._wall0 + (k - self._chunk0 + 1) * self.chunk_s / self.rtf

    def _publish_next(self, count_late: bool, now: float = 0.0) -> None:
        k, messages, self.t_published = self._ready.popleft()
        for pub, msg in messages:
            pub.publish(msg)
        self.chunks += 1
        if count_late and now - self._due(k) > LATE_TOLERANCE * self.chunk_s / self.rtf:
            self.late += 1

    def _at_stop(self) -> bool:
        """Whether the next chunk would pass stop_at_s (a chunk ending within 1 ns of it is the last)."""
        return self.stop_at_s > 0 and self.sim.t_s >= self.stop_at_s - 1e-9

    def _compute_or_stop(self) -> bool:
        if self._at_stop():
            if not self._ready and not self.paused:
                self.paused = True
                self.get_logger().info(f"reached stop_at_s = {self.stop_at_s:g} s: paused")
            return False
        try:
            messages = self._compute()
            self._ready.append((self.computed, messages, self.sim.t_s))
            self.computed += 1
            return True
        except RotorRigError as e:
            # A diverged or invalid run stops here; the node stays up (paused) so its last outputs and
            # services remain available, and the supervisor sees the error in the log.
            self.error = f"simulation stopped at t = {self.sim.t_s:.4f} s: {e}"
            self.get_logger().error(self.error)
            self.paused = True
            self._publish_stats()  # at once, not at the next stats period: supervisors report it
            return False

    def _compute(self) -> list:
        """Advance one chunk; its messages, in publishing order (/clock last)."""
        sim = self.sim
        chunk = sim.advance(self.chunk_s)
        if len(chunk.t_s) == 0:
            return [(self.pub[topics.CLOCK.name], convert.clock_msg(sim.t_s))]
        out = [(self.pub[topics.PROBES.name], convert.probe_block_msg(self.setup.block(sim, chunk)))]
        out += [(self.pub[topics.KEYPHASOR.name], convert.keyphasor_msg(float(t)))
                for t in keyphasor_times(chunk)]
        t_last = float(chunk.t_s[-1])
        w = chunk.speed_rad_s
        accel = (w[-1] - w[-2]) * chunk.fs_hz if len(w) > 1 else 0.0
        traj = self._mode_msg
        mode = convert.mode_at(traj, t_last, self._applied_s) if traj is not None else "idle"
        status = CommanderStatus(t_last, float(sim.profile.omega(t_last) / RPM), mode, "", 0)
        speed = convert.speed_state_msg(t_last, w[-1], accel, chunk.phase_rad[-1], status)
        speed.trajectory_sequence = traj.sequence if traj is not None else 0
        speed.trajectory_applied_s = self._applied_s
        out.append((self.pub[topics.SPEED.name], speed))
        bxy = [[float(a[-1]) for a in sim.node_xy(chunk, n)] for n in self.cfg.bearing.nodes]
        out.append((self.pub[topics.GROUND_TRUTH.name], convert.ground_truth_msg(
            t_last, self.cfg.rub.node, sim.contact(chunk), tuple(self.cfg.bearing.nodes),
            sim.eccentricity_ratios(chunk), np.asarray(bxy))))
        out.append((self.pub[topics.CLOCK.name], convert.clock_msg(sim.t_s)))
        return out

    # -- services --------------------------------------------------------------------------------------------
    def _on_pause(self, request, response):
        response.success, response.message = True, "paused" if not self.paused else "already paused"
        self.paused = True
        return response

    def _on_resume(self, request, response):
        if self.error:
            response.success, response.message = False, f"{self.error}; call /rig/reset"
            return response
        if self.sim is None:
            self.paused = False
            response.success, response.message = True, "resumed; waiting for the initial speed trajectory"
            return response
        was = self.paused
        self.paused = False
        self._fill()
        self._anchor()
        response.success = True
        response.message = f"resumed at t = {self.t_published:.4f} s" if was else "not paused"
        return response

    def _on_step_chunks(self, request, response):
        n = int(request.count)
        if not self.paused:
            response.success, response.message = False, "not paused: call /rig/pause first"
        elif self.sim is None:
            response.success, response.message = False, "no speed trajectory yet (is the speed node running?)"
        elif not 1 <= n <= MAX_STEP_CHUNKS:
            response.success, response.message = False, f"count = {n}: in 1..{MAX_STEP_CHUNKS}"
        else:
            for i in range(n):  # chunks computed ahead before the pause go first
                if not self._ready and not self._compute_or_stop():
                    response.success = False
                    why = self.error or f"stop_at_s = {self.stop_at_s:g} s reached"
                    response.message = f"stopped after {i} of {n} chunks: {why}"
                    return response
                self._publish_next(count_late=False)
            response.success, response.message = True, f"stepped {n} chunks to t = {self.t_published:.4f} s"
        return response

    def _on_reset(self, request, response):
        try:
            cfg = self._config(list(request.overrides))
            reduced = reduce_model(build_model(cfg))
        except RotorRigError as e:
            response.success, response.message = False, str(e)
            return response
        self.cfg, self.reduced = cfg, reduced
        self.resets += 1
        self._restart()
        self._publish_stats()  # the first report of the new run: SimStats.resets tells callers it is done
        response.success = True
        response.message = f"reset with {list(request.overrides)}; waiting for the initial trajectory"
        self.get_logger().info(response.message)
        return response

    def _publish_stats(self) -> None:
        now, t_sim = time.monotonic(), self.t_published
        wall0, sim0 = self._stats_mark
        self._stats_mark = (now, t_sim)
        rtf = (t_sim - sim0) / (now - wall0) if now > wall0 else 0.0
        # Stamped with the simulation time it reports, like every other rig topic; the wall time is a field.
        msg = convert.sim_stats_msg(convert.time_msg(convert.s_to_ns(t_sim)), rtf, self.rtf, self.chunks,
                                    self.late, t_sim, self.sim.stats.steps if self.sim else 0, self.late_traj,
                                    self.paused or self.sim is None or bool(self.awaited), self.error,
                                    wall_stamp=self.get_clock().now().to_msg(), resets=self.resets)
        self.pub[topics.STATS.name].publish(msg)


def _timer_period_ns(chunk_s: float, rtf: float) -> int:
    return int(chunk_s / rtf / TICKS_PER_CHUNK * 1e9) if rtf > 0 else 0


def _check_rtf(value: object) -> float:
    try:
        rtf = float(value)
    except (TypeError, ValueError):
        rtf = math.nan
    if not (math.isfinite(rtf) and 0 <= rtf <= 1000):
        raise ConfigError("real_time_factor", value, "a pace in [0, 1000] (0: as fast as possible)")
    return rtf


def main(args: list[str] | None = None) -> int:
    return run_node(SimulatorNode, "rig_simulator", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
