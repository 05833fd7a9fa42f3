"""rotor_rig.view: a simulated recording logged to an .rrd and read back; decimation, revolutions, cascade.

References: the keyphasor instants of the simulator (how many whole revolutions the samples cover), the raw
samples (the envelope keeps their extremes), a synthetic 1X signal of known amplitude and phase, and a
forward circular whirl (a line at order +1 of the full spectrum).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from rotor_rig.config import load_config
from rotor_rig.diagnostics import Event
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeBlock, ProbeSetup, keyphasor_times
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile
from rotor_rig.view import RevolutionTracker, RigViewLogger, ViewLayout, ViewSettings, make_blueprint
from rotor_rig.view.cascade import Cascade
from rotor_rig.view.decimate import minmax_envelope
from rotor_rig.view.logger import event_text

PLANES = ("brg1", "brg2", "disk1", "disk2")


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def recording(cfg):
    """0.4 s at 3000 rpm: 40 blocks of 256 samples of the 8 default probes and their keyphasor pulses."""
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(3000.0))
    setup = ProbeSetup.default(cfg)
    blocks, pulses = [], []
    for _ in range(40):
        chunk = sim.advance(0.01)
        blocks.append(setup.block(sim, chunk))
        pulses.append(keyphasor_times(chunk))
    return blocks, pulses


def _whole_revolutions(blocks, pulses) -> int:
    """Keyphasor pairs whose revolution lies inside the samples (one sample of margin before the opening)."""
    kp = np.concatenate(pulses)
    fs = blocks[0].fs_hz
    t0 = blocks[0].first_sample_index / fs
    t1 = (blocks[-1].first_sample_index + blocks[-1].n_samples - 1) / fs
    return int(sum(1 for a, b in zip(kp[:-1], kp[1:], strict=True) if a - 1 / fs >= t0 and b <= t1))


def _rows(path) -> Counter:
    rows: Counter = Counter()
    for chunk in RrdReader(str(path)).stream():
        if not chunk.is_static:
            rows[str(chunk.entity_path)] += chunk.num_rows
    return rows


@pytest.fixture(scope="module")
def logged(recording, cfg, tmp_path_factory):
    blocks, pulses = recording
    path = tmp_path_factory.mktemp("view") / "sim.rrd"
    rec = rr.RecordingStream("rotor_rig_test")
    rec.save(str(path), default_blueprint=make_blueprint(PLANES))
    logger = RigViewLogger(rec, cfg, ViewSettings.from_config(cfg, waveform_points_per_s=2000.0))
    for i, (b, kp) in enumerate(zip(blocks, pulses, strict=True)):
        logger.feed_block(b)
        for t in kp:
            logger.feed_keyphasor(float(t))
        logger.feed_speed(float(b.t_s[-1]), 3000.0)
        if i % 10 == 0:
            logger.feed_stats(float(b.t_s[-1]), 1.0, 1.0)
    logger.feed_event(Event("rub", "disk2", 0.1, None, None, 5, 2.0, "test"), True)
    logger.feed_event(Event("rub", "disk2", 0.1, 0.3, None, 5, 2.0, "test"), False)
    logger.flush()
    rec.flush()
    rec.disconnect()
    return path, logger


def test_entities_and_one_row_per_revolution(logged, recording) -> None:
    path, logger = logged
    blocks, pulses = recording
    n_rev = _whole_revolutions(blocks, pulses)
    assert n_rev >= 15 and logger.n_revolutions == n_rev
    rows = _rows(path)
    for p in PLANES:
        for entity in (f"orbit/{p}/direct", f"orbit/{p}/filtered_1x", f"orbit/{p}/keyphasor",
                       f"bode/{p}/amplitude", f"bode/{p}/phase", f"centerline/{p}/position",
                       f"centerline/{p}/xy"):
            assert rows[f"/{entity}"] == n_rev, entity  # orbit_period_s 0: every revolution drawn
        assert rows[f"/cascade/{p}"] >= 1 and rows[f"/spectrum/{p}"] >= 1
    assert rows["/speed/rpm"] == len(blocks)
    assert rows["/stats/rtf"] == 4 and rows["/events"] == 2


def test_waveforms_are_decimated_and_keep_the_extremes(logged, recording) -> None:
    path, logger = logged
    blocks, _ = recording
    n = sum(b.n_samples for b in blocks)
    rows = _rows(path)
    for name in blocks[0].names:
        plane = name.rsplit("_", 1)[0]
        got = rows[f"/timebase/{plane}/{name}"]
        assert 0 < got < n / 4, name  # 2000 points/s of 25 600 samples/s
    assert logger.n_waveform_points == sum(rows[f"/timebase/{n.rsplit('_', 1)[0]}/{n}"]
                                           for n in blocks[0].names)


def test_minmax_envelope_against_brute_force() -> None:
    rng = np.random.default_rng(3)
    x = rng.standard_normal(1000)
    t = np.arange(1000) / 100.0
    tt, xx = minmax_envelope(t, x, 50)
    assert len(xx) == 40
    bins = x.reshape(20, 50)
    np.testing.assert_array_equal(np.sort(xx.reshape(20, 2), axis=1),
                                  np.stack([bins.min(axis=1), bins.max(axis=1)], axis=1))
    assert np.all(np.diff(tt) > 0)  # in time order within and across bins
    with pytest.raises(ValueError):
        minmax_envelope(t[:999], x[:999], 50)


def _synthetic_blocks(amp_m=20e-6, lag_deg=60.0, rpm=3000.0, n_blocks=20, fs=25_600.0):
    """X/Y probes at 135°/45° reading a forward circular 1X orbit with the given lag; the pulses."""
    w = rpm / 60 * 2 * np.pi
    angles = (135.0, 45.0)
    blocks = []
    for i in range(n_blocks):
        k0 = 256 * i
        t = (k0 + np.arange(256)) / fs
        z = amp_m * np.exp(1j * (w * t - np.radians(lag_deg)))
        data = np.stack([z.real * np.cos(np.radians(a)) + z.imag * np.sin(np.radians(a)) for a in angles])
        data.flags.writeable = False
        blocks.append(ProbeBlock(int(round(k0 * 1e9 / fs)), fs, ("disk2_x", "disk2_y"), angles, (8, 8), "m",
                                 data, k0))
    pulses = np.arange(1, int(n_blocks * 256 / fs * rpm / 60) + 1) / (rpm / 60)
    return blocks, pulses


def test_tracker_fits_1x_whatever_the_interleaving() -> None:
    blocks, pulses = _synthetic_blocks()
    early = RevolutionTracker()
    revs_early = []
    for t in pulses:  # every pulse before any sample
        revs_early += early.feed_keyphasor(t)
    for b in blocks:
        revs_early += early.feed_block(b)
    late = RevolutionTracker()
    revs_late = []
    for b in blocks:  # every sample before any pulse
        revs_late += late.feed_block(b)
    for t in pulses:
        revs_late += late.feed_keyphasor(t)
    assert len(revs_early) == len(revs_late) >= 8
    for a, b in zip(revs_early, revs_late, strict=True):
        assert a.index == b.index
        np.testing.assert_allclose(a.fit.amp, b.fit.amp, rtol=1e-12)
    layout = ViewLayout.from_block(blocks[0], rub_clearance_m=0.45e-3)
    (plane,) = layout.planes
    assert plane.clearance_m == 0.45e-3
    for r in revs_early:
        # Each probe sees the circle at amplitude A; the phase lag of the Y probe (45°) is the orbit's lag
        # less the probe angle, Bently convention, 1X.
        np.testing.assert_allclose(r.fit.amp[:, 0], 20e-6, rtol=1e-6)
        assert r.speed_rpm == pytest.approx(3000.0, rel=1e-9)
        xy0 = plane.xy(r.resampled[:, :1])[:, 0]  # the orbit at the keyphasor instant
        np.testing.assert_allclose(xy0, 20e-6 * np.array([np.cos(np.radians(-60)), np.sin(np.radians(-60))]),
                                   atol=3e-8)


def test_a_gap_drops_the_revolutions_across_it() -> None:
    blocks, pulses = _synthetic_blocks(n_blocks=30)
    tr = RevolutionTracker()
    revs = []
    for b in blocks[:10] + blocks[12:]:
        revs += tr.feed_block(b)
    for t in pulses:
        revs += tr.feed_keyphasor(t)
    gap = (blocks[10].t_s[0], blocks[12].t_s[0])
    assert revs and all(r.t_close_s <= gap[0] or r.t_open_s >= gap[1] for r in revs)
    assert len({r.index for r in revs}) == len(revs)


def test_cascade_puts_a_forward_circle_at_plus_one() -> None:
    c = Cascade(0.0, 6000.0, bin_rpm=100.0, points_per_rev=64, window_revs=8, max_order=4.0)
    phi = 2 * np.pi * np.arange(64) / 64
    out = None
    for _ in range(8):
        out = c.feed(10.0 * np.cos(phi), 10.0 * np.sin(phi), 3050.0)
    assert out is not None
    rpm, row = out
    assert rpm == 3050.0
    assert c.orders[np.argmax(row)] == pytest.approx(1.0)
    assert row.max() == pytest.approx(10.0, rel=1e-6)
    np.testing.assert_array_equal(c.image[30], row)  # the 3000-3100 rpm bin
    assert np.count_nonzero(c.image.any(axis=1)) == 1


def test_event_text_levels() -> None:
    e = Event("rub", "disk2", 1.5, None, None, 12, 1.7, "score 1.7")
    assert event_text(e, True)[2] == "ERROR" and "onset 1.500 s" in event_text(e, True)[1]
    assert event_text(Event("subharmonic", "disk2", 1.0, order=0.5), True)[2] == "WARN"
    cleared = Event("rub", "disk2", 1.5, 2.5)
    assert event_text(cleared, False)[0] == 2.5 and event_text(cleared, False)[2] == "INFO"
