"""``rotor-rig view`` and ``rotor-rig up --view-rrd``: rig data in Rerun, read back and rendered.

(a) A short run of the real rig (``rotor-rig run``) converted with ``rotor-rig view BAG --rrd FILE``: the
file loads with `rerun.chunk.RrdReader` and holds every view's entity, one Bode / centerline row per
revolution. (b) ``rotor-rig view BAG --web`` on a free port, loaded in headless Chromium over the DevTools
protocol until the viewer has rendered: the screenshot must differ from the loading screen and show the
orbit colours and the red clearance circles. With ``ROTOR_RIG_SCREENSHOT=PATH`` the screenshot is also
written to PATH. (c) ``rotor-rig up --view-rrd FILE``: the viewer node's live stream, one row per
revolution there too.
"""

from __future__ import annotations

import io
import os
import re
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
PROFILE = "hold:2000:0.5,ramp:2600:1000,hold:2600:0.5"
PLANES = ("brg1", "brg2", "disk1", "disk2")


def _rotor_rig(env: dict[str, str], *args: str, timeout: float = 180.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rotor_rig", *args], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _rows(path: Path) -> Counter:
    from rerun.chunk import RrdReader

    rows: Counter = Counter()
    for chunk in RrdReader(str(path)).stream():
        if not chunk.is_static:
            rows[str(chunk.entity_path)] += chunk.num_rows
    return rows


def test_view_converts_a_rig_recording(ros_env, tmp_path) -> None:
    run = _rotor_rig(ros_env, "run", "--profile", PROFILE, "--rtf", "2", "--out", str(tmp_path / "run"))
    assert run.returncode == 0, run.stderr[-2000:]
    rrd = tmp_path / "x.rrd"
    view = _rotor_rig(ros_env, "view", str(tmp_path / "run" / "bag"), "--rrd", str(rrd))
    assert view.returncode == 0, view.stderr[-2000:]
    n_rev = int(re.search(r"(\d+) revolutions", view.stdout).group(1))
    # 1.6 s at 2000-2600 rpm: about 60 revolutions, all but the first one whole in the samples.
    assert 50 <= n_rev <= 70
    rows = _rows(rrd)
    for p in PLANES:
        for e in ("bode/{}/amplitude", "bode/{}/phase", "centerline/{}/position", "centerline/{}/xy",
                  "orbit/{}/direct", "orbit/{}/filtered_1x", "orbit/{}/keyphasor"):
            assert rows[f"/{e.format(p)}"] == n_rev, e.format(p)
        assert rows[f"/cascade/{p}"] >= 1 and rows[f"/spectrum/{p}"] >= 1
        for axis in ("x", "y"):
            assert 0 < rows[f"/timebase/{p}/{p}_{axis}"] < 1.6 * 25_600 / 2
    assert rows["/speed/rpm"] == 160 and rows["/stats/rtf"] >= 1
    # The default output goes next to the bag.
    again = _rotor_rig(ros_env, "view", str(tmp_path / "run"))
    assert again.returncode == 0, again.stderr[-2000:]
    assert (tmp_path / "run" / "view.rrd").is_file()
    bad = _rotor_rig(ros_env, "view", str(tmp_path / "nothing"))
    assert bad.returncode == 1 and "no such recording" in bad.stderr


def _colour_pixels(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> int:
    return int(np.count_nonzero(np.all(np.abs(img.astype(int) - np.array(rgb)) <= tol, axis=2)))


def test_web_viewer_renders_the_panels(ros_env, tmp_path) -> None:
    from _browser import chromium, screenshot_when  # tests/nodes/ is on sys.path (no __init__.py)
    from PIL import Image

    from bench.view_convert import write_rig_bag

    assert chromium() is not None, (
        "chromium is not installed: `make test` (or `make chromium`) installs it (apt-get, as root)")
    from rotor_rig.view.logger import DIRECT, FILTERED
    from rotor_rig.view.web import free_port

    write_rig_bag(tmp_path / "bag", "hold:2500:1,ramp:3500:1000,hold:3500:1")
    port = free_port()
    cmd = [sys.executable, "-m", "rotor_rig", "view", str(tmp_path / "bag"), "--web", "--port", str(port)]
    proc = subprocess.Popen(cmd, cwd=REPO, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        url = None
        deadline = time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            m = re.search(r"(http://127\.0\.0\.1:\d+/\S+)", line)
            url = m.group(1) if m else None
        assert url is not None, proc.stderr.read()[-2000:] if proc.poll() is not None else "no URL printed"
        assert f"127.0.0.1:{port}/" in url
        shots: list[np.ndarray] = []

        def ready(png: bytes) -> bool:
            img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
            shots.append(img)
            n_colours = len(np.unique(img.reshape(-1, 3), axis=0))
            # Settled: two shots 3 s apart alike but for a few pixels (a cursor, a spinner).
            stable = len(shots) >= 2 and np.mean(np.any(shots[-1] != shots[-2], axis=2)) < 0.002
            return stable and n_colours > 1000

        # A loaded 2-core host (the whole suite beside it, software rendering) once took over 75 s.
        png, ok, waited = screenshot_when(url, ready, timeout_s=150.0, every_s=3.0)
        assert ok, f"the viewer did not settle in {waited:.0f} s"
        img = shots[-1]
        loading = shots[0]
        assert not np.array_equal(img, loading)
        background = Counter(map(tuple, img.reshape(-1, 3)[::97])).most_common(1)[0][0]
        drawn = np.count_nonzero(np.any(np.abs(img.astype(int) - np.array(background)) > 12, axis=2))
        assert drawn > 0.05 * img.shape[0] * img.shape[1]  # panels, text and plots, not a blank page
        assert _colour_pixels(img, tuple(DIRECT)) > 300  # the unfiltered orbits
        assert _colour_pixels(img, tuple(FILTERED)) > 300  # the 1X orbits
        assert _colour_pixels(img, (200, 60, 60)) > 300  # the clearance circles
        out = os.environ.get("ROTOR_RIG_SCREENSHOT")
        if out:
            Path(out).write_bytes(png)
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C: the command stops its server and exits 130
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130


def _live_rows(rrd: Path) -> Counter:
    """Rows per entity in an .rrd still being written (none while it is missing or caught mid-frame)."""
    try:
        return _rows(rrd)
    except (OSError, RuntimeError):
        return Counter()


def _live_enough(rows: Counter) -> bool:
    """Over a second of revolutions, and the speed and the simulator's stats (once a second) with them."""
    n_rev = max(rows[f"/bode/{p}/amplitude"] for p in PLANES)
    return n_rev >= 80 and rows["/speed/rpm"] > 0 and rows["/stats/rtf"] > 0


def test_up_view_rrd_records_the_live_stream(ros_env, tmp_path) -> None:
    rrd = tmp_path / "live.rrd"
    cmd = [sys.executable, "-m", "rotor_rig", "up", "--no-record", "--rtf", "2", "--start-rpm", "3000",
           "--view-rrd", str(rrd)]
    proc = subprocess.Popen(cmd, cwd=REPO, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        lines = []
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if "Rerun stream recorded into" in line:
                break
        up = any(line.startswith("rig up on") for line in lines)
        assert up, "".join(lines) + (proc.stderr.read()[-2000:] if proc.poll() is not None else "")
        assert any("rig_viewer pid" in line for line in lines)
        # Until the file holds what the checks below need (at RTF 2 a few seconds; a loaded host is slower).
        deadline = time.monotonic() + 90
        while not _live_enough(_live_rows(rrd)):
            assert proc.poll() is None, proc.stderr.read()[-2000:]
            assert time.monotonic() < deadline, f"timed out: {dict(_live_rows(rrd))} in {rrd}"
            time.sleep(0.5)  # poll rate
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    rows = _rows(rrd)
    n_rev = max(rows[f"/bode/{p}/amplitude"] for p in PLANES)
    assert n_rev > 50  # 3000 rpm: 50 revolutions a second of simulation
    for p in PLANES:
        # One row per revolution in every per-revolution entity of a plane. Between planes the live stream
        # may differ by its last flush (1 s of data, 50 revolutions) when stopped on a loaded host: seen
        # once, in a fresh clone's first full run (brg1 398 rows, the other planes 348).
        assert rows[f"/orbit/{p}/direct"] == rows[f"/centerline/{p}/xy"] == rows[f"/bode/{p}/amplitude"]
        assert rows[f"/bode/{p}/amplitude"] >= n_rev - 60
        assert 0 < rows[f"/timebase/{p}/{p}_x"] < n_rev / 50 * 25_600
    assert rows["/speed/rpm"] > 0 and rows["/stats/rtf"] > 0
