"""``rotor-rig export``: every table of a bag read back by an independent reader (pyarrow, scipy.io.loadmat,
numpy, the csv module) equals what `rotor_rig.recording.read_recording` reads; bad input is one line; the
export streams (its memory does not grow with the bag)."""

from __future__ import annotations

import csv
import gc
import json
import math
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import serialize_message  # noqa: E402
from rotor_rig_msgs.msg import ConditionEvent, GroundTruth, ProbeBlock, RubContact, SpeedState  # noqa: E402
from sensor_msgs.msg import TimeReference  # noqa: E402

from rotor_rig.bag import BagWriter  # noqa: E402
from rotor_rig.export import export_recording  # noqa: E402
from rotor_rig.probes import GAP_VOLTS, SENSITIVITY_V_PER_M  # noqa: E402
from rotor_rig.recording import read_recording, topics  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
NAMES = ["disk2_x", "disk2_y", "brg1_x"]


def _stamp(msg, t_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)


def write_bag(path: Path, n_blocks: int, seed: int = 5, chunk_size: int = 4 * 1024 * 1024) -> Path:
    """``n_blocks`` 10-ms blocks of three channels (block 2 logged after block 3, block 5 lost), a pulse
    and a speed per block, ground truth, and one event's onset and clear."""
    rng = np.random.default_rng(seed)
    order = [k for k in range(n_blocks) if k != 5]
    if n_blocks > 3:
        order[2], order[3] = order[3], order[2]
    with BagWriter(path, chunk_size=chunk_size) as w:
        for name in (topics.PROBES, topics.KEYPHASOR, topics.SPEED, topics.GROUND_TRUTH, topics.EVENTS):
            w.add_topic(name, topics.TYPES[name])
        for k in order:
            t_ns = k * 10_000_000
            b = ProbeBlock(sample_rate_hz=25600.0, channel_names=NAMES,
                           mounting_angles_deg=[135.0, 45.0, 135.0], nodes=[14, 14, 4], units="m",
                           samples_per_channel=256,
                           data=(rng.normal(size=3 * 256) * 1e-4).tolist(), first_sample_index=256 * k)
            _stamp(b, t_ns)
            w.write(topics.PROBES, t_ns, serialize_message(b))
            s = SpeedState(speed_rpm=3000.0 + k, mode="hold")
            _stamp(s, t_ns)
            w.write(topics.SPEED, t_ns, serialize_message(s))
            g = GroundTruth(rub=[RubContact(node=14, in_contact=k % 3 == 0, normal_force_n=0.5 * k,
                                            penetration_m=1e-7 * k)])
            _stamp(g, t_ns + 10_000_000)
            w.write(topics.GROUND_TRUTH, t_ns + 10_000_000, serialize_message(g))
            kp = TimeReference(source="keyphasor")
            kp.time_ref.sec, kp.time_ref.nanosec = divmod(t_ns + 4_000_000, 1_000_000_000)
            kp.header.stamp = kp.time_ref
            w.write(topics.KEYPHASOR, t_ns + 4_000_000, serialize_message(kp))
            if k not in (2, 4):
                continue
            # An event's onset and clear, written in log-time order as a recorder writes them.
            active, t_ns = k == 2, k * 10_000_000
            e = ConditionEvent(condition="rub", probe="disk2", onset_s=0.02,
                               clear_s=math.nan if active else 0.04, order=math.nan, revolution=1,
                               value=1.5, detail="rub score 1.5", active=active)
            _stamp(e, t_ns)
            w.write(topics.EVENTS, t_ns, serialize_message(e))
    return path


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    return write_bag(tmp_path_factory.mktemp("export") / "bag", 12)


def _expected(bag: Path) -> dict[str, dict[str, np.ndarray]]:
    rec = read_recording(bag)
    t = np.concatenate([(b.first_sample_index + np.arange(b.n_samples)) / b.fs_hz for b in rec.blocks])
    data = np.concatenate([b.data for b in rec.blocks], axis=1)
    probes = {"t_s": t, **{f"{n}_m": data[i] for i, n in enumerate(NAMES)}}
    events = {"t_s": np.array([0.02, 0.04]), "condition": np.array(["rub", "rub"]),
              "probe": np.array(["disk2", "disk2"]), "active": np.array([True, False]),
              "onset_s": np.array([0.02, 0.02]), "clear_s": np.array([math.nan, 0.04]),
              "order": np.array([math.nan] * 2), "value": np.array([1.5, 1.5]),
              "revolution": np.array([1, 1]), "detail": np.array(["rub score 1.5"] * 2)}
    return {"probes": probes, "keyphasor": {"t_s": rec.keyphasor_s},
            "speed": {"t_s": rec.speed_t_s, "speed_rpm": rec.speed_rpm}, "events": events,
            "ground_truth": {"t_s": rec.truth_t_s, "in_contact": rec.truth_in_contact,
                             "normal_force_n": rec.truth_normal_force_n,
                             "penetration_m": rec.truth_penetration_m}}


def _same(got: dict[str, np.ndarray], want: dict[str, np.ndarray], table: str) -> None:
    assert list(got) == list(want), table
    for k, v in want.items():
        g = np.asarray(got[k])
        if v.dtype.kind in "US":
            assert [str(x) for x in g] == [str(x) for x in v], (table, k)
        else:
            np.testing.assert_array_equal(g.astype(float), v.astype(float), err_msg=f"{table}.{k}")


def test_parquet_read_by_pyarrow_equals_the_bag(bag: Path, tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    counts = export_recording(bag, tmp_path / "out", "parquet")
    want = _expected(bag)
    assert counts == {t: len(next(iter(c.values()))) for t, c in want.items()}
    assert counts["probes"] == 11 * 256  # block 5 lost: a jump in t_s, no invented samples
    for table, cols in want.items():
        t = pq.read_table(tmp_path / "out" / f"{table}.parquet")
        _same({n: t.column(n).to_numpy(zero_copy_only=False) for n in t.column_names}, cols, table)
    assert not (tmp_path / "out.part").exists()


def test_mat_read_by_scipy_equals_the_bag(bag: Path, tmp_path: Path) -> None:
    from scipy.io import loadmat

    export_recording(bag, tmp_path / "rig.mat", "mat", volts=True)
    m = loadmat(tmp_path / "rig.mat")
    for table, cols in _expected(bag).items():
        got = {}
        for k, v in cols.items():
            a = m[f"{table}_{k}"]
            got[k] = [s.rstrip() for s in a] if v.dtype.kind == "U" else a.ravel()
        _same(got, cols, table)
    np.testing.assert_allclose(m["probes_disk2_x_v"].ravel(),
                               GAP_VOLTS + SENSITIVITY_V_PER_M * _expected(bag)["probes"]["disk2_x_m"],
                               rtol=1e-15)


def test_npz_and_csv_equal_the_bag(bag: Path, tmp_path: Path) -> None:
    export_recording(bag, tmp_path / "rig.npz", "npz", tables=["probes", "/rig/speed", "events"],
                     start_s=0.015, end_s=0.08)
    want = _expected(bag)
    with np.load(tmp_path / "rig.npz") as z:
        assert sorted({k.split("_")[0] for k in z.files}) == ["events", "probes", "speed"]
        t = want["probes"]["t_s"]
        keep = (t >= 0.015) & (t < 0.08)
        _same({k: z[f"probes_{k}"] for k in want["probes"]}, {k: v[keep] for k, v in want["probes"].items()},
              "probes")
        st = want["speed"]["t_s"]
        np.testing.assert_array_equal(z["speed_speed_rpm"],
                                      want["speed"]["speed_rpm"][(st >= 0.015) & (st < 0.08)])
        assert list(z["events_condition"]) == ["rub", "rub"]
    export_recording(bag, tmp_path / "csv", "csv")
    for table, cols in want.items():
        with (tmp_path / "csv" / f"{table}.csv").open(newline="") as f:
            rows = list(csv.reader(f))
        assert rows[0] == list(cols), table
        got = {}
        for i, (k, v) in enumerate(cols.items()):
            col = [r[i] for r in rows[1:]]
            got[k] = np.array(col) if v.dtype.kind == "U" else np.array(
                [x == "True" for x in col] if v.dtype.kind == "b" else [float(x) for x in col])
        _same(got, cols, table)


def test_export_streams_its_memory_does_not_grow_with_the_bag(tmp_path: Path, monkeypatch) -> None:
    import rotor_rig.export

    # The small tables (a row per block) go out in batches of BATCH_ROWS: smaller than both bags here, so
    # that a batch filling up is not taken for growth (at 4096 both bags fit in one, and the peak grew 17 %).
    monkeypatch.setattr(rotor_rig.export, "BATCH_ROWS", 128)
    peaks = []
    for n in (400, 1600):  # 10 and 40 chunks of 256 KiB
        bag = write_bag(tmp_path / f"bag{n}", n, chunk_size=256 * 1024)
        gc.collect()  # the garbage earlier tests left is not this export's memory
        tracemalloc.start()
        export_recording(bag, tmp_path / f"rig{n}.npz", "npz")
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    # 4x the data (2.5 -> 9.8 MB of samples): the peak stays that of the chunks being read, the reader's
    # 2-s reordering window, a few blocks held and one batch of rows.
    assert peaks[1] < 1.15 * peaks[0], peaks


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rotor_rig", "export", *args], cwd=REPO, capture_output=True,
                          text=True, timeout=120)


def test_export_cli_and_its_bad_input(bag: Path, tmp_path: Path) -> None:
    ok = _cli(str(bag), "--format", "parquet", "--out", str(tmp_path / "pq"), "--json")
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["rows"]["keyphasor"] == 11
    bad = {"--topics": ["--topics", "wobble"], "--start": ["--start", "-1"],
           "--end": ["--start", "0.5", "--end", "0.1"]}
    for flag, extra in bad.items():
        out = _cli(str(bag), "--format", "npz", "--out", str(tmp_path / "x.npz"), *extra)
        assert out.returncode == 2 and out.stderr.count("\n") == 1 and flag in out.stderr, (flag, out.stderr)
        assert not (tmp_path / "x.npz").exists()
    fmt = _cli(str(bag), "--format", "xlsx", "--out", str(tmp_path / "x"))
    assert fmt.returncode == 2 and fmt.stderr.count("\n") == 1 and "--format" in fmt.stderr
    missing = _cli(str(tmp_path / "nothing"), "--format", "csv", "--out", str(tmp_path / "c"))
    assert missing.returncode in (1, 2) and missing.stderr.count("\n") == 1
    cut = tmp_path / "cut"
    cut.mkdir()
    src = next(bag.glob("*.mcap"))
    (cut / src.name).write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    broken = _cli(str(cut), "--format", "csv", "--out", str(tmp_path / "c2"))
    assert broken.returncode == 1 and broken.stderr.count("\n") == 1, broken.stderr
    assert not (tmp_path / "c2").exists() and not (tmp_path / "c2.part").exists()
