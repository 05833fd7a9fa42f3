"""``rotor-rig view BAG [--rrd FILE | --web] [--port N]``: a recorded run in Rerun.

The recording (a run directory holding ``bag/``, a bag directory or an ``.mcap`` file) is read message by
message (`rotor_rig.view.recording.convert_recording`) into `rotor_rig.view.RigViewLogger`, the same logger
the live viewer node feeds, and written as an ``.rrd`` with the rig's blueprint
(`rotor_rig.view.make_blueprint`): by default ``view.rrd`` next to the bag directory. ``--web`` then serves
it in Rerun's web viewer, bound to 127.0.0.1 (the ``rerun`` binary of the rerun-sdk wheel), prints the URL
and runs until Ctrl-C.
``--diagnose`` runs the condition monitor over the recording and logs its events too (for a bag recorded
without the diagnostics node). The design data (stator gap, bearing clearance) come from the configuration
recorded in the bag (`rotor_rig.bag.rig.bag_config`), with ``--config`` / ``--set`` on top; a bag without one
uses the preset, after a warning.

Nothing of ROS is needed: the bag is decoded by the library (`rotor_rig.recording`).
"""

from __future__ import annotations

import argparse
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

from ..config import RigConfig
from ..errors import RotorRigError
from ._common import EXIT_INTERRUPTED, EXIT_OK, check_port

DEFAULT_PORT = 9090
# The conversion's defaults as --help states them: rotor_rig.view.recording's (imported only when a view runs,
# rerun and numba take seconds to load; tests/io/test_recording.py checks that the two agree).
WAVEFORM_BUDGET = 50_000
MIN_POINTS_PER_S = 300.0


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("view", parents=[common], help="a recorded run in Rerun (.rrd or the web viewer)")
    p.add_argument("bag", type=Path, metavar="BAG",
                   help="the recording: a run directory (holding bag/), a bag directory or an .mcap file")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--rrd", type=Path, default=None, metavar="FILE",
                     help="where to write the recording (default: view.rrd next to the bag directory)")
    out.add_argument("--web", action="store_true",
                     help="serve it in the web viewer on 127.0.0.1 until Ctrl-C (prints the URL)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, metavar="N",
                   help=f"web viewer port with --web (default {DEFAULT_PORT}; 0 picks a free one)")
    p.add_argument("--diagnose", action="store_true",
                   help="run the condition monitor over the recording and log its events")
    p.add_argument("--waveform-points-per-s", type=float, default=None, metavar="F",
                   help="timebase display points per second per probe (default: from the length, "
                        f"{WAVEFORM_BUDGET} per probe over the recording, at least {MIN_POINTS_PER_S:g}/s)")
    p.set_defaults(func=view_bag)


def view_bag(args: argparse.Namespace, cfg: RigConfig) -> int:
    """Convert the recording to an ``.rrd`` and, with ``--web``, serve it (module docstring)."""
    from ..bag.reader import bag_topics, resolve_bag
    from ..bag.rig import bag_config
    from ..output_paths import check_output_file
    from ..view.recording import convert_recording

    check_port(args.port, "--port")
    bag = resolve_bag(args.bag)
    rig_topics = {"/rig/probes", "/rig/keyphasor", "/rig/speed", "/rig/stats", "/rig/diagnostics/events"}
    if not rig_topics & set(bag_topics(bag)):  # a foreign bag: say so before any warning about its config
        raise RotorRigError(f"no rig messages in {bag}")
    cfg = bag_config(bag, args.config, args.overrides,
                     warn=lambda text: print(f"rotor-rig view: warning: {text}", file=sys.stderr))
    if args.web:
        tmpdir = Path(tempfile.mkdtemp(prefix="rotor-rig-view-"))
        rrd = tmpdir / "view.rrd"
    else:
        bag_dir = bag if bag.is_dir() else bag.parent
        rrd = check_output_file(args.rrd if args.rrd is not None else bag_dir.resolve().parent / "view.rrd",
                                "--rrd")
    signal.signal(signal.SIGTERM, _interrupt)  # a SIGTERM stops the server as Ctrl-C does
    try:
        info = convert_recording(bag, rrd, cfg, diagnose=args.diagnose,
                                 waveform_points_per_s=args.waveform_points_per_s)
    except KeyboardInterrupt:
        print("rotor-rig: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if args.web and not rrd.exists():
            shutil.rmtree(rrd.parent, ignore_errors=True)
    print(f"{info['revolutions']} revolutions, {info['samples_per_channel']} samples per probe "
          f"({info['waveform_points']} display points), {info['messages']} messages in "
          f"{info['wall_s']:.1f} s; "
          f"wrote {rrd} ({info['rrd_bytes'] / 1e6:.1f} MB)", flush=True)
    if not args.web:
        return EXIT_OK
    try:
        return serve_web(rrd, args.port)
    finally:
        shutil.rmtree(rrd.parent, ignore_errors=True)


def _interrupt(signum, frame) -> None:  # noqa: ARG001
    raise KeyboardInterrupt


def serve_web(rrd: Path, port: int) -> int:
    """Serve ``rrd`` in the web viewer on 127.0.0.1 until Ctrl-C (or the server exits)."""
    from ..view.web import free_port, start_web_viewer, stop, view_url

    web_port = port or free_port()
    grpc_port = free_port()
    log = rrd.with_suffix(".serve.log")
    proc = start_web_viewer(web_port, grpc_port, rrd, log)
    try:
        print(f"Rerun web viewer: {view_url(web_port, grpc_port)}  (Ctrl-C stops it)", flush=True)
        while proc.poll() is None:
            time.sleep(0.2)
        raise RotorRigError(f"the Rerun web viewer exited with code {proc.returncode} (log {log})")
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        stop(proc)
