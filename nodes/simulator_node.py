"""SimulatorNode: publishes the chunks of a `rotor_rig.rig.RigRunner`, paced to wall time.

The speed comes from the speed-command node as `SpeedTrajectory` messages: the runner starts (and restarts
after /rig/reset) on an initial trajectory (start_s = 0) and splices each later one in at its start_s, or,
when it arrives after the integrator passed start_s, from the first sample instant after the integrator's
time (counted in SimStats.late_trajectories). So the simulated speed depends on the trajectories alone, not
on when they arrive. The node owns what is ROS or wall time: services, the pacing timer, publishing; its
parameters are in `nodes.simulator_params` (model parameters fixed while running: /rig/reset rebuilds).

Faults: each run starts on the start schedule (parameter ``faults`` or ``faults_file``); a /rig/fault_command
is checked and timed by `rotor_rig.rig.live_faults.request_fault` (``fault_lead_s`` ahead of the published
time when it asks for no time), answered on the latched /rig/fault_status, and the schedule in force, with
the applied times, goes out on the latched /rig/fault_schedule at each start and each accepted command.
"""

from __future__ import annotations

import sys
import time

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rotor_rig_msgs.srv import Reset, StepChunks
from std_srvs.srv import Trigger

from nodes import convert, simulator_params, topics
from nodes.matching import READER_SETTLE_S, writers_matched
from nodes.spin import run_node
from rotor_rig.errors import RotorRigError
from rotor_rig.faults import FaultEntry
from rotor_rig.model import build_model
from rotor_rig.reduced_model import reduce_model
from rotor_rig.rig import RigRunner, RigStats
from rotor_rig.rig.live_faults import FaultAnswer, request_fault
from rotor_rig.rig.pacing import Pacer

MAX_CHUNKS_PER_TICK = 5  # catch-up limit, so a slow tick never starves the subscriptions
MAX_STEP_CHUNKS = 100_000  # /rig/step_chunks limit per call (1000 s of simulation at 10-ms chunks)


class SimulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("rig_simulator")
        self.settings, self.cfg, self.setup = simulator_params.declare(self)
        self.pacer = Pacer(self.settings.chunk_s, self.settings.real_time_factor)
        self.awaited = list(self.settings.await_subscribers)
        self.matched_at: float | None = None
        self.reduced = reduce_model(build_model(self.cfg))
        self._paused = self.settings.start_paused  # the pacing timer does not exist yet: _restart arms it
        # After every declaration: the callback also vets declarations, and would refuse the start-only ones.
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.pub = {t.name: self.create_publisher(t.msgtype, t.name, t.qos) for t in
                    (topics.CLOCK, topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.GROUND_TRUTH,
                     topics.STATS, topics.FAULT_STATUS, topics.FAULT_SCHEDULE)}
        self.create_subscription(topics.SPEED_TRAJECTORY.msgtype, topics.SPEED_TRAJECTORY.name,
                                 self._on_trajectory, topics.SPEED_TRAJECTORY.qos)
        self.create_subscription(topics.FAULT_COMMAND.msgtype, topics.FAULT_COMMAND.name,
                                 self._on_fault_command, topics.FAULT_COMMAND.qos)
        self.create_service(Trigger, "/rig/pause", self._on_pause)
        self.create_service(Trigger, "/rig/resume", self._on_resume)
        self.create_service(StepChunks, "/rig/step_chunks", self._on_step_chunks)
        self.create_service(Reset, "/rig/reset", self._on_reset)
        self.resets = 0  # /rig/reset calls served, reported in SimStats
        self.timer = self.create_timer(self.pacer.timer_period_ns() * 1e-9, self._tick, autostart=False)
        self._restart()
        self.create_timer(self.settings.stats_period_s, self._publish_stats)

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
        """Run the pacing timer only while there is work: idle, one firing every chunk_s/rtf/4 (at rtf 0 a
        period of 0: a busy loop) would burn a core for nothing."""
        idle = self._paused or not self.runner.started
        if idle and not self.timer.is_canceled():
            self.timer.cancel()
        elif not idle and self.timer.is_canceled():
            self.timer.reset()

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Only real_time_factor may change while running (`simulator_params.vet`); the pace restarts now."""
        result = simulator_params.vet(params, self.settings.model_keys)
        for p in params if result.successful else ():
            if p.name == "real_time_factor":
                self.pacer.rtf = float(p.value)
                self._anchor()
                self.timer.timer_period_ns = self.pacer.timer_period_ns()
                self.timer.reset()
                self._arm()  # reset() re-armed it: cancel again if idle
        return result

    # -- run state -------------------------------------------------------------------------------------------
    def _restart(self) -> None:
        """Back to t = 0, waiting for an initial trajectory; publishes /clock 0 so the speed node restarts."""
        st = self.settings
        self.runner = RigRunner(self.reduced, self.setup, self.cfg, chunk_s=st.chunk_s,
                                lookahead_chunks=st.lookahead_chunks, stop_at_s=st.stop_at_s)
        self.late = 0  # chunks published late
        self.fault_sequence = 0  # /rig/fault_schedule messages of this run
        self._anchor()
        self._arm()
        # A status to match on: `rotor-rig cmd fault` waits for the latched one before it sends.
        ready = FaultAnswer(0, True, "", _NO_ENTRY, 0.0)
        self.pub[topics.FAULT_STATUS.name].publish(convert.fault_status_to_msg(ready, 0.0))
        self.pub[topics.CLOCK.name].publish(convert.clock_to_msg(0.0))

    def _anchor(self) -> None:
        """Restart the pacing from now: the next chunk to publish is due one chunk period from now."""
        self.pacer.anchor(time.monotonic(), self.runner.next_index, self.runner.t_published_s)

    def _on_trajectory(self, msg) -> None:
        traj, log = convert.speed_trajectory_from_msg(msg), self.get_logger()
        if not self.runner.started:
            if traj.start_s != 0.0:
                return  # from before a reset: the speed node answers our /clock 0 with a new initial one
            try:
                self.runner.start(traj, faults=self.settings.faults)
            except RotorRigError:
                log.error(self.runner.error)
                self._publish_stats()  # at once: a caller waiting on the start (rotor-rig cmd reset-sim)
                return
            self._publish_fault_schedule()
            self._fill()
            log.info(f"started on trajectory {traj.sequence} at {traj.knots_rpm[0]:g} rpm")
            return
        splice = self.runner.splice(traj)
        if splice.late_s:
            log.warning(f"trajectory {traj.sequence} arrived {splice.late_s:.4f} s after "
                        f"its start {traj.start_s:.4f} s: applied from {splice.applied_s:.4f} s")
        if splice.rejected:
            log.error(f"trajectory {traj.sequence} rejected: {splice.rejected}")

    def _on_fault_command(self, msg) -> None:
        answer = request_fault(self.runner, convert.fault_command_from_msg(msg), self.settings.fault_lead_s)
        e, log = answer.entry, self.get_logger()
        if not answer.accepted:
            log.error(f"fault command {msg.id} rejected: {answer.reason}")
        else:
            log.info(f"fault command {msg.id}: {e.key} = {e.value!r}"
                     + (f" over {e.ramp_s:g} s" if e.ramp_s > 0 else "") + f" from t = {e.t_s:.4f} s"
                     + (f" ({answer.late_s:.4f} s late)" if answer.late_s else ""))
        t = self.runner.t_published_s
        self.pub[topics.FAULT_STATUS.name].publish(convert.fault_status_to_msg(answer, t))
        if answer.accepted:
            self._publish_fault_schedule()

    def _publish_fault_schedule(self) -> None:
        self.fault_sequence += 1
        msg = convert.fault_schedule_to_msg(self.runner.faults, self.runner.t_published_s,
                                            self.fault_sequence, self.resets)
        self.pub[topics.FAULT_SCHEDULE.name].publish(msg)

    def _tick(self) -> None:
        """Publish each computed chunk when it is due (`Pacer`), keep ``lookahead`` chunks computed ahead (a
        hiccup shorter than that costs nothing); at real_time_factor 0 compute and publish one chunk."""
        runner = self.runner
        if self.paused or not runner.started:
            return
        if self.awaited:
            if not writers_matched(self, self.pub, self.awaited):
                self.matched_at = None
                return
            now = time.monotonic()
            self.matched_at = self.matched_at or now
            if now - self.matched_at < READER_SETTLE_S:  # their readers' side of the match
                return
            self.get_logger().info(f"matched {', '.join(self.awaited)} on every topic: running")
            self.awaited = []
            self._anchor()
        if self.pacer.rtf == 0:
            if runner.ready or self._compute_or_stop():
                self._publish_next(count_late=False)
            return
        for _ in range(2 * MAX_CHUNKS_PER_TICK):
            now = time.monotonic()
            if runner.ready and self.pacer.due_s(runner.next_index) <= now:
                self._publish_next(count_late=True, now=now)
            elif runner.wants_chunk():
                if not self._compute_or_stop():
                    return
            else:
                if not runner.ready:
                    self._compute_or_stop()  # at stop_at_s with everything published: pause
                return

    def _fill(self) -> None:
        """Compute the lookahead, then start the pacing from now: the first chunks (the JIT-compiled solver's
        first calls among them) are not late."""
        runner = self.runner
        while runner.ready < runner.lookahead_chunks and not runner.error and self._compute_or_stop():
            pass
        self._anchor()
        self._arm()

    def _publish_next(self, count_late: bool, now: float = 0.0) -> None:
        k, outputs = self.runner.pop()
        for topic, msg in convert.rig_outputs_to_msgs(outputs):
            self.pub[topic.name].publish(msg)
        if count_late and self.pacer.is_late(k, now):
            self.late += 1

    def _compute_or_stop(self) -> bool:
        try:
            if self.runner.compute():
                return True
        except RotorRigError:
            # A diverged run stops here, the node stays up (paused): its outputs and services remain.
            self.get_logger().error(self.runner.error)
            self.paused = True
            self._publish_stats()  # at once, not at the next stats period: supervisors report it
            return False
        if not self.runner.ready and not self.paused:  # at stop_at_s with everything published
            self.paused = True
            self.get_logger().info(f"reached stop_at_s = {self.runner.stop_at_s:g} s: paused")
        return False

    # -- services --------------------------------------------------------------------------------------------
    def _on_pause(self, request, response):
        was, self.paused = self.paused, True
        return _answer(response, True, "already paused" if was else "paused")

    def _on_resume(self, request, response):
        if self.runner.error:
            return _answer(response, False, f"{self.runner.error}; call /rig/reset")
        was, self.paused = self.paused, False
        if not self.runner.started:
            return _answer(response, True, "resumed; waiting for the initial speed trajectory")
        self._fill()
        t = self.runner.t_published_s
        return _answer(response, True, f"resumed at t = {t:.4f} s" if was else "not paused")

    def _on_step_chunks(self, request, response):
        n = int(request.count)
        if not self.paused:
            return _answer(response, False, "not paused: call /rig/pause first")
        if not self.runner.started:
            return _answer(response, False, "no speed trajectory yet (is the speed node running?)")
        if not 1 <= n <= MAX_STEP_CHUNKS:
            return _answer(response, False, f"count = {n}: in 1..{MAX_STEP_CHUNKS}")
        for i in range(n):  # chunks computed ahead before the pause go first
            if not self.runner.ready and not self._compute_or_stop():
                why = self.runner.error or f"stop_at_s = {self.runner.stop_at_s:g} s reached"
                return _answer(response, False, f"stopped after {i} of {n} chunks: {why}")
            self._publish_next(count_late=False)
        return _answer(response, True, f"stepped {n} chunks to t = {self.runner.t_published_s:.4f} s")

    def _on_reset(self, request, response):
        try:
            cfg = self.settings.config(self, list(request.overrides))
            self.settings.faults.check(cfg)  # the start schedule must hold on the new machine too
            reduced = reduce_model(build_model(cfg))
        except RotorRigError as e:
            return _answer(response, False, str(e))
        self.cfg, self.reduced, self.resets = cfg, reduced, self.resets + 1
        self._restart()
        self._publish_stats()  # the first report of the new run: SimStats.resets tells callers it is done
        text = f"reset with {list(request.overrides)}; waiting for the initial trajectory"
        self.get_logger().info(text)
        return _answer(response, True, text)

    def _publish_stats(self) -> None:
        """SimStats stamped with the simulation time it reports, as every rig topic; wall time a field."""
        runner, t_sim = self.runner, self.runner.t_published_s
        stats = RigStats(t_sim, self.pacer.measured_rtf(time.monotonic(), t_sim), self.pacer.rtf,
                         runner.published, self.late, runner.solver_steps, runner.late_trajectories,
                         self.paused or not runner.started or bool(self.awaited), runner.error, self.resets)
        wall = self.get_clock().now().to_msg()
        self.pub[topics.STATS.name].publish(convert.sim_stats_to_msg(stats, wall_stamp=wall))


_NO_ENTRY = FaultEntry(0.0, "", 0.0)  # the entry of a status that answers no command


def _answer(response, success: bool, message: str):
    """A service response with its outcome and one line saying what happened."""
    response.success, response.message = success, message
    return response


def main(args: list[str] | None = None) -> int:
    return run_node(SimulatorNode, "rig_simulator", args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
