"""Rerun conversion benchmark: ``rotor-rig view`` on a 10-minute rig bag (8 probes at 25.6 kHz).

The bag is written offline as the recorder writes a rig bag (`write_rig_bag`: `rotor_rig.bag.BagWriter`,
the rig's topics, QoS and message types, CDR by rclpy, log time = the chunk's end): 10-ms probe blocks of
the 8 default probes, keyphasor pulses, /rig/speed per chunk, /rig/stats once a second and two condition
events. The probe signals follow the library's conventions (`rotor_rig.probes`: a probe at angle a reads
x cos a + y sin a) for a synthetic rotor: per plane a static sag, the forward 1X response of a mode at
3000 rpm (damping ratio 0.08) on the speed profile's exact phase (`rotor_rig.speed.SpeedProfile`), a 2X
line and 0.5 µm of white noise. The profile (600 s): 1000 rpm for 20 s, up to 6000 rpm at 20 rpm/s, 60 s
there, down to 1000 rpm at 20 rpm/s, 20 s there: about 35 000 revolutions.

Figures: the conversion's wall time (requirement < 30 s), the ``.rrd`` size over the bag size (< 10 %),
and the conversion's wall time over a baseline measured in the same process on the same bag: one pass that
only reads and decodes every message the converter reads (`rotor_rig.recording.stream_recording`).

Run: ``python -m bench view`` (``--quick``: 70 s of data; ``--keep DIR`` keeps the bag and the .rrd).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

PROFILE = "hold:1000:20,ramp:6000:20,hold:6000:60,ramp:1000:20,hold:1000:20"
QUICK_PROFILE = "hold:1000:5,ramp:4000:100,hold:4000:10,ramp:2000:100,hold:2000:5"
MAX_WALL_S = 30.0
MAX_SIZE_RATIO = 0.10
CRITICAL_RPM, ZETA = 3000.0, 0.08
# Per plane: 1X unbalance response scale (m), sag (x, y) (m), 2X amplitude (m).
PLANES = {"brg1": (15e-6, (0.0, -30e-6), 2e-6), "brg2": (12e-6, (0.0, -28e-6), 2e-6),
          "disk1": (60e-6, (0.0, -90e-6), 4e-6), "disk2": (45e-6, (0.0, -70e-6), 3e-6)}


def write_rig_bag(bag_dir: str | Path, profile: str = PROFILE, *, fs_hz: float = 25_600.0,
                  chunk_s: float = 0.01, noise_m: float = 0.5e-6, seed: int = 1) -> dict:
    """Write a rig bag of the synthetic rotor (see the module docstring); returns counts."""
    from rclpy.serialization import serialize_message

    from nodes import convert, topics
    from rotor_rig.bag import BagWriter
    from rotor_rig.config import load_config
    from rotor_rig.diagnostics import Event
    from rotor_rig.probes import ProbeBlock, default_probes
    from rotor_rig.rig import RigStats
    from rotor_rig.speed import RPM, SpeedProfile

    cfg = load_config()
    probes = default_probes(cfg)
    prof = SpeedProfile.parse(profile)
    n_chunk = int(round(chunk_s * fs_hz))
    n_chunks = int(round(prof.duration_s / chunk_s))
    rng = np.random.default_rng(seed)
    angles = np.radians([p.angle_deg for p in probes])
    plane_of = [PLANES[p.name.rsplit("_", 1)[0]] for p in probes]
    wrote = dict.fromkeys(("blocks", "keyphasor", "events"), 0)
    open_event: Event | None = None
    done = False
    with BagWriter(bag_dir) as bag:
        ch = {t.name: bag.add_topic(t.name, t.type_name, t.bag_qos())
              for t in (topics.CLOCK, topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.STATS,
                        topics.EVENTS)}

        def put(topic, t_s: float, msg) -> None:
            bag.write(ch[topic.name], convert.s_to_ns(t_s), serialize_message(msg))

        next_kp = 1
        for c in range(n_chunks):
            k0 = c * n_chunk
            t = (k0 + np.arange(n_chunk + 1)) / fs_hz  # one sample past the chunk for the keyphasor search
            w = prof.omega(t)
            phi = prof.phase(t)
            r = w / (CRITICAL_RPM * RPM)
            h = r * r / (1 - r * r + 2j * ZETA * r)
            data = np.empty((len(probes), n_chunk))
            for i, (amp, sag, amp2) in enumerate(plane_of):
                z = amp * h[:-1] * np.exp(1j * phi[:-1]) + amp2 * np.exp(2j * phi[:-1] + 0.7j)
                x, y = sag[0] + z.real, sag[1] + z.imag
                data[i] = (x * np.cos(angles[i]) + y * np.sin(angles[i])
                           + noise_m * rng.standard_normal(n_chunk))
            data.flags.writeable = False
            block = ProbeBlock(round(k0 * 1e9 / fs_hz), fs_hz, tuple(p.name for p in probes),
                               tuple(float(p.angle_deg) for p in probes), tuple(p.node for p in probes), "m",
                               data, k0)
            t_end = (k0 + n_chunk) / fs_hz
            put(topics.CLOCK, t_end, convert.clock_to_msg(t_end))
            put(topics.PROBES, t_end, convert.probe_block_to_msg(block))
            wrote["blocks"] += 1
            while 2 * np.pi * next_kp <= phi[-1]:  # keyphasor instants inside the chunk
                t_kp = float(np.interp(2 * np.pi * next_kp, phi, t))
                put(topics.KEYPHASOR, t_end, convert.keyphasor_to_msg(t_kp))
                next_kp += 1
                wrote["keyphasor"] += 1
            rpm = float(prof.omega(t_end) / RPM)
            put(topics.SPEED, t_end, _speed_msg(convert, t_end, rpm))
            if c % int(round(1 / chunk_s)) == 0:
                put(topics.STATS, t_end, convert.sim_stats_to_msg(
                    RigStats(t_end, 5.0, 5.0, c + 1, 0, 10 * c), stamp=convert.time_msg(0)))
            near = abs(rpm - CRITICAL_RPM) < 50.0  # one resonance event, on the way up
            if open_event is None and near and not done:
                open_event = Event("resonance", "disk2", t_end, None, 1.0, next_kp - 1, CRITICAL_RPM,
                                   "1X peak with the phase lag through 90 deg: critical speed near 3000 rpm")
                put(topics.EVENTS, t_end, convert.condition_event_to_msg(open_event, True))
                wrote["events"] += 1
            elif open_event is not None and not near:
                cleared = replace(open_event, clear_s=t_end)
                put(topics.EVENTS, t_end, convert.condition_event_to_msg(cleared, False))
                open_event, done = None, True
                wrote["events"] += 1
    return {**wrote, "duration_s": n_chunks * chunk_s, "channels": len(probes)}


def _speed_msg(convert, t_s: float, rpm: float):
    from rotor_rig_msgs.msg import SpeedState

    msg = SpeedState(speed_rpm=rpm, setpoint_rpm=rpm, mode="profile")
    msg.header.stamp = convert.time_msg(convert.s_to_ns(t_s))
    msg.header.frame_id = convert.FRAME
    return msg


def _baseline(bag: Path) -> tuple[float, int]:
    from rotor_rig.recording import stream_recording

    w0 = time.perf_counter()
    n = sum(1 for _ in stream_recording(bag))
    return time.perf_counter() - w0, n


def run(quick: bool = False, keep: Path | None = None) -> dict:
    from rotor_rig.config import load_config
    from rotor_rig.view.recording import convert_recording

    work = Path(tempfile.mkdtemp(prefix="rotor-rig-bench-view-")) if keep is None else Path(keep)
    work.mkdir(parents=True, exist_ok=True)
    bag, rrd = work / "bag", work / "view.rrd"
    try:
        if bag.exists():
            shutil.rmtree(bag)
        w0 = time.perf_counter()
        info = write_rig_bag(bag, QUICK_PROFILE if quick else PROFILE)
        gen_s = time.perf_counter() - w0
        bag_bytes = sum(f.stat().st_size for f in bag.glob("*.mcap"))
        base_s, n_msgs = _baseline(bag)
        conv = convert_recording(bag, rrd, load_config())
        wall = conv["wall_s"]
        out = {"data_s": info["duration_s"], "channels": info["channels"], "probe_blocks": info["blocks"],
               "revolutions": conv["revolutions"], "orbits": conv["orbits"],
               "waveform_points": conv["waveform_points"], "samples": conv["samples_per_channel"] * 8,
               "messages": n_msgs, "bag_bytes": bag_bytes, "rrd_bytes": conv["rrd_bytes"],
               "size_ratio": conv["rrd_bytes"] / bag_bytes, "convert_wall_s": wall,
               "baseline_read_s": base_s, "ratio_vs_baseline": wall / base_s, "generate_s": gen_s,
               "max_wall_s": MAX_WALL_S, "max_size_ratio": MAX_SIZE_RATIO}
        scale = 600.0 / info["duration_s"]
        out["ok"] = bool(wall * scale < MAX_WALL_S and out["size_ratio"] < MAX_SIZE_RATIO)
        return out
    finally:
        if keep is None:
            shutil.rmtree(work, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench view", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="70 s of data instead of 600 s")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--keep", type=Path, default=None, metavar="DIR", help="keep the bag and the .rrd in DIR")
    args = ap.parse_args(argv)
    r = run(args.quick, args.keep)
    if args.json:
        print(json.dumps(r, indent=2))
    else:
        print(f"{r['data_s']:.0f} s of data, {r['channels']} probes at 25.6 kHz: {r['probe_blocks']} blocks, "
              f"{r['revolutions']} revolutions ({r['orbits']} orbits drawn)")
        print(f"bag {r['bag_bytes'] / 1e6:.1f} MB -> .rrd {r['rrd_bytes'] / 1e6:.1f} MB: "
              f"{100 * r['size_ratio']:.1f} % (required < {100 * MAX_SIZE_RATIO:.0f} %)")
        print(f"conversion {r['convert_wall_s']:.1f} s wall (required < {MAX_WALL_S:.0f} s for 600 s); "
              f"reading the bag alone {r['baseline_read_s']:.1f} s: ratio {r['ratio_vs_baseline']:.2f}")
        print(f"{r['samples']} samples shown as {r['waveform_points']} display points "
              f"({r['samples'] / max(1, r['waveform_points']):.0f}:1)")
    return 0 if r["ok"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
