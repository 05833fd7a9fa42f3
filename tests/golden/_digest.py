"""Digests of what the rig produces, for the golden test: a `simulate` run, a scenario bag and a short
`rotor-rig run` bag, each reduced to SHA-256 digests of its values.

Bags are decoded by rosbags (a reader independent of ours) and hashed message by message, field by field:
never the raw CDR, whose padding bytes Fast-CDR leaves unset. Each topic's digest covers every message's
log time and values in log-time order. Values that depend on the host's pace, not on the simulation, are
left out: ``/rig/stats`` (wall time, counts per stats period), ``/rig/speed_status`` (stamped on arrival)
and the start-up ``/clock`` 0, which reaches the bag or not by discovery timing.

``python -m tests.golden._digest`` prints the digests of the present code, for `golden.json`: regenerate it
only for a change that is meant to change results, and say so in the commit.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).with_name("golden.json")

SIMULATE = ["simulate", "--speed-rpm", "5200", "--duration-s", "0.2", "--transient-revs", "5", "--json"]
SCENARIO = "rub_light_4500"
RUN_PROFILE = "hold:3500:0.3,ramp:4000:2000,hold:4000:0.2"  # through the rub near the critical, 0.75 s
PACE_DEPENDENT = ("/rig/stats", "/rig/speed_status")
# simulate's summary fields that measure the host, not the run.
SIMULATE_WALL_FIELDS = ("rtf", "wall_s", "solver_wall_s", "out", "figures")


def _update(h, value) -> None:
    """Feed one decoded value (message, array, list, scalar) into the hash, with its structure."""
    if hasattr(value, "__dataclass_fields__"):
        for name in value.__dataclass_fields__:
            h.update(name.encode())
            _update(h, getattr(value, name))
    elif isinstance(value, np.ndarray):
        h.update(f"{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, (list, tuple)):
        h.update(f"[{len(value)}".encode())
        for v in value:
            _update(h, v)
    elif isinstance(value, float):
        h.update(np.float64(value).tobytes())
    else:
        h.update(repr(value).encode())


def bag_digests(bag: Path) -> dict[str, str]:
    """Per topic: message count and the digest of (log time, values) of every message."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    hashes: dict[str, object] = {}
    counts: dict[str, int] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, log_ns, raw in reader.messages():
            if conn.topic in PACE_DEPENDENT:
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/clock" and msg.clock.sec == 0 and msg.clock.nanosec == 0:
                continue
            h = hashes.setdefault(conn.topic, hashlib.sha256())
            h.update(int(log_ns).to_bytes(8, "little", signed=True))
            _update(h, msg)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return {t: f"{counts[t]}:{h.hexdigest()}" for t, h in sorted(hashes.items())}


def npz_digests(path: Path) -> dict[str, str]:
    """Every array of a run's .npz; its summary without the host's figures; not its creation time."""
    with np.load(path, allow_pickle=False) as z:
        out = {}
        for name in sorted(z.files):
            if name == "created_utc":
                continue
            if name == "summary_json":
                out[name] = json_digest(_without_wall(json.loads(str(z[name]))))
                continue
            h = hashlib.sha256()
            _update(h, z[name])
            out[name] = h.hexdigest()
    return out


def _without_wall(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in SIMULATE_WALL_FIELDS}


def json_digest(obj: object) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, allow_nan=True).encode()).hexdigest()


def diagnosis_digest(diagnosis: dict) -> str:
    """A `diagnose --json` report without the bag's path (a temporary directory)."""
    summary = {k: v for k, v in diagnosis["summary"].items() if k != "bag"}
    return json_digest({**diagnosis, "summary": summary})


def _rotor_rig(args: list[str], env: dict[str, str] | None = None) -> str:
    proc = subprocess.run([sys.executable, "-m", "rotor_rig", *args], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"rotor-rig {' '.join(args)} exited {proc.returncode}: {proc.stderr[-2000:]}")
    return proc.stdout


def simulate_digests(work: Path) -> dict[str, object]:
    out = work / "sim.npz"
    summary = json.loads(_rotor_rig([*SIMULATE, "--out", str(out)]))
    return {"arrays": npz_digests(out), "summary": json_digest(_without_wall(summary))}


def scenario_digests(work: Path) -> dict[str, object]:
    root = work / "scenarios"
    _rotor_rig(["scenarios", "--only", SCENARIO, "--out", str(root)])
    bag = root / SCENARIO / "bag"
    diagnosis = json.loads(_rotor_rig(["diagnose", str(bag), "--json"]))
    return {"bag": bag_digests(bag), "diagnosis": diagnosis_digest(diagnosis)}


def run_digests(work: Path, env: dict[str, str]) -> dict[str, object]:
    run_dir = work / "run"
    summary = json.loads(_rotor_rig(["run", "--profile", RUN_PROFILE, "--rtf", "0", "--out", str(run_dir),
                                     "--json"], env=env))
    return {"bag": bag_digests(run_dir / "bag"), "diagnosis": diagnosis_digest(summary["diagnosis"])}


def all_digests(env: dict[str, str]) -> dict[str, object]:
    with tempfile.TemporaryDirectory(prefix="golden_") as tmp:
        work = Path(tmp)
        return {"simulate": simulate_digests(work), "scenario": scenario_digests(work),
                "run": run_digests(work, env)}


if __name__ == "__main__":
    env = {**os.environ, "ROS_DOMAIN_ID": os.environ.get("ROS_DOMAIN_ID", "97"),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    print(json.dumps(all_digests(env), indent=2, sort_keys=True))
