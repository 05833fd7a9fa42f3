"""A rig recording converted to a Rerun ``.rrd`` (`convert_recording`, what ``rotor-rig view`` writes): the
bag streamed message by message (`rotor_rig.recording.stream_recording`, constant memory) into the
`RigViewLogger` the live viewer node feeds, with the rig's blueprint for the probes the bag holds."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from rotor_rig.config import RigConfig
from rotor_rig.errors import ConfigError, RotorRigError
from rotor_rig.recording import recording_span_s, stream_recording, topics

from .blueprint import make_blueprint
from .feed import feed
from .logger import RigViewLogger, ViewSettings

__all__ = ["LONG_RECORDING_S", "MIN_POINTS_PER_S", "WAVEFORM_BUDGET", "convert_recording"]

WAVEFORM_BUDGET = 50_000  # display points per probe over a whole recording (min/max pairs)
FLUSH_PERIOD_S = 10.0  # data time per batch of columns when converting (fewer, larger chunks)
MIN_POINTS_PER_S = 300.0
LONG_RECORDING_S = 60.0  # beyond it, orbits are drawn at most every ORBIT_PERIOD_S
ORBIT_PERIOD_S = 0.1
LONG_CASCADE_PERIOD_S = 30.0  # the cascade image of a long recording, every 30 s of data
_MONITORED = (topics.PROBES, topics.KEYPHASOR, topics.SPEED)


def convert_recording(bag: Path, rrd: Path, cfg: RigConfig | None, *, diagnose: bool = False,
                      waveform_points_per_s: float | None = None) -> dict[str, Any]:
    """Write the recording in ``bag`` as ``rrd`` (through ``rrd.part``, renamed when complete).

    Parameters
    ----------
    bag : Path
        A bag directory or ``.mcap`` file (`rotor_rig.bag.reader.resolve_bag`).
    rrd : Path
        The ``.rrd`` to write.
    cfg : RigConfig or None
        The design data (clearances, probe rate); None: the preset.
    diagnose : bool
        Run the condition monitor over the recording and log its events in place of the recorded ones.
    waveform_points_per_s : float, optional
        Timebase display points per second per probe (default: `WAVEFORM_BUDGET` over the recording).

    Returns
    -------
    dict
        ``bag_dir``, ``rrd``, ``messages``, ``revolutions``, ``samples_per_channel``, ``waveform_points``,
        ``orbits``, ``wall_s``, ``rrd_bytes``.

    Raises
    ------
    ConfigError
        ``waveform_points_per_s`` not > 0 (named as ``--waveform-points-per-s``).
    RotorRigError
        A bag that does not read (nothing is left behind), or one with no rig message.
    """
    import rerun as rr

    t0 = time.perf_counter()
    span = recording_span_s(bag)
    kw: dict = {"flush_period_s": FLUSH_PERIOD_S}
    fs = float(cfg.solver.probe_rate_hz) if cfg is not None else 25_600.0
    if waveform_points_per_s is not None:
        if not waveform_points_per_s > 0:
            raise ConfigError("--waveform-points-per-s", waveform_points_per_s, "a rate > 0 (points/s)")
        kw["waveform_points_per_s"] = float(waveform_points_per_s)
    elif span is not None and span > 0:
        kw["waveform_points_per_s"] = min(max(WAVEFORM_BUDGET / span, MIN_POINTS_PER_S), fs / 4)
    if span is None or span > LONG_RECORDING_S:
        kw.update(orbit_period_s=ORBIT_PERIOD_S, cascade_period_s=LONG_CASCADE_PERIOD_S)
    settings = ViewSettings.from_config(cfg, **kw)
    rrd.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("rotor_rig", recording_id=f"rotor_rig:{bag.resolve()}")
    monitor = None
    if diagnose:
        from rotor_rig.diagnostics import Monitor, MonitorConfig

        monitor = Monitor(MonitorConfig.from_rig(cfg))
    n_msgs = 0
    blueprint_sent = False
    tmp = rrd.with_name(rrd.name + ".part")
    rec.save(tmp)
    logger = RigViewLogger(rec, cfg, settings)
    try:
        for topic, item in stream_recording(bag):
            n_msgs += 1
            if diagnose and topic == topics.EVENTS:
                continue  # the monitor's own events replace the recorded ones
            feed(logger, topic, item)
            if not blueprint_sent and logger.layout is not None:
                planes = logger.layout.planes
                names = {p.name: (logger.layout.names[p.ix], logger.layout.names[p.iy]) for p in planes}
                rec.send_blueprint(make_blueprint([p.name for p in planes], names), make_active=True)
                blueprint_sent = True
            if monitor is not None and topic in _MONITORED:
                if topic == topics.PROBES:
                    monitor.feed_block(item)
                elif topic == topics.KEYPHASOR:
                    monitor.feed_keyphasor(item)
                else:
                    monitor.feed_speed(item.t_s, item.speed_rpm)
                for e, active in monitor.take_changes():
                    logger.feed_event(e, active)
        if not blueprint_sent:
            rec.send_blueprint(make_blueprint([]), make_active=True)
        logger.flush()
        rec.flush()
    except BaseException:  # a bag that stops reading, Ctrl-C: no partial output left behind
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    rec.disconnect()
    if n_msgs == 0:
        tmp.unlink(missing_ok=True)
        raise RotorRigError(f"no rig messages in {bag}")
    tmp.replace(rrd)
    return {"bag_dir": str(bag), "rrd": str(rrd), "messages": n_msgs, "revolutions": logger.n_revolutions,
            "samples_per_channel": logger.n_samples, "waveform_points": logger.n_waveform_points,
            "orbits": logger.n_orbits, "wall_s": time.perf_counter() - t0,
            "rrd_bytes": rrd.stat().st_size}
