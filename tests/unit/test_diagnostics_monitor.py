"""The streaming monitor: sensor faults, chunking invariance, and the real simulator (clean and rubbing).

The simulator cases are judged against its ground truth (`Simulator.contact`), which the monitor never sees:
it gets the probe blocks, the keyphasor instants and the speed only.
"""

from __future__ import annotations

import numpy as np
import pytest
from diagnostics_synth import feed, keyphasor_instants, orbit_block

from rotor_rig.config import load_config
from rotor_rig.diagnostics import Monitor, MonitorConfig
from rotor_rig.model import build_model
from rotor_rig.probes import ProbeBlock, default_probes, keyphasor_times
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import RPM, SpeedProfile

RPM0 = 3000.0
T_END = 2.0
PROFILE = SpeedProfile.constant(RPM0)
KP = keyphasor_instants(PROFILE, T_END)
SPEEDS = [(0.01 * i, RPM0) for i in range(int(T_END / 0.01))]
ANALYSIS = {"rub", "subharmonic", "oil_whirl", "resonance", "alert", "danger", "chaos"}


def _orbit(t: np.ndarray, phi: np.ndarray):
    return (40e-6 * np.cos(phi - 0.5) + 10e-6 * np.cos(2 * phi),
            30e-6 * np.sin(phi - 0.5) + 5e-6 * np.sin(2 * phi))


@pytest.fixture(scope="module")
def block() -> ProbeBlock:
    return orbit_block(T_END, {"brg1": _orbit, "disk2": _orbit}, PROFILE, noise=0.5e-6)


def _faults(m: Monitor) -> list:
    return [e for e in m.events if e.condition == "sensor_fault"]


def test_clean_reference(block: ProbeBlock) -> None:
    m = feed(Monitor(MonitorConfig()), block.split(256), KP, SPEEDS)
    assert m.events == ()
    # every revolution but the one opened at t = 0 and the one closed by the pulse at the last sample's end
    assert len(m.features) == len(KP) - 3


def test_gap_in_blocks(block: ProbeBlock) -> None:
    blocks = block.split(256)
    m = feed(Monitor(MonitorConfig()), blocks[:80] + blocks[84:], KP, SPEEDS)
    gap = [e for e in m.events if e.probe == "blocks"]
    assert len(gap) == 1 and gap[0].value == 4 * 256
    assert gap[0].onset_s == pytest.approx(80 * 256 / 25600)
    assert gap[0].clear_s == pytest.approx(84 * 256 / 25600)
    planes = [e for e in _faults(m) if e.probe in ("brg1", "disk2")]
    assert len(planes) == 2 and all(e.clear_s is not None for e in planes)
    assert not [e for e in m.events if e.condition in ANALYSIS]
    revs = {f.revolution for f in m.features if f.planes}
    assert max(revs) == len(KP) - 3 and len(revs) < len(KP) - 3 - 2  # skipped the gap, went on after


def test_nan_block(block: ProbeBlock) -> None:
    blocks = block.split(256)
    bad = blocks[50].data.copy()
    bad[2, 10:20] = np.nan
    bad[3, 5] = np.inf
    bad.flags.writeable = False
    blocks[50] = ProbeBlock(blocks[50].t0_ns, blocks[50].fs_hz, blocks[50].names, blocks[50].angles_deg,
                            blocks[50].nodes, "m", bad, blocks[50].first_sample_index)
    m = feed(Monitor(MonitorConfig()), blocks, KP, SPEEDS)
    f = _faults(m)
    assert [e.probe for e in f] == ["disk2"] and f[0].clear_s is not None
    assert not [e for e in m.events if e.condition in ANALYSIS]
    # brg1 was analysed through it
    assert sum("brg1" in x.planes for x in m.features) == len(KP) - 3


def test_dropped_keyphasor(block: ProbeBlock) -> None:
    kp = np.delete(KP, 40)
    m = feed(Monitor(MonitorConfig()), block.split(256), kp, SPEEDS)
    f = _faults(m)
    assert [e.probe for e in f] == ["keyphasor"]
    T = 60.0 / RPM0
    assert f[0].onset_s == pytest.approx(KP[39] + 1.5 * T) and f[0].clear_s == pytest.approx(KP[41])
    assert not [e for e in m.events if e.condition in ANALYSIS]


def test_keyphasor_lost_for_good(block: ProbeBlock) -> None:
    m = feed(Monitor(MonitorConfig()), block.split(256), KP[:60], SPEEDS)
    f = _faults(m)
    assert [e.probe for e in f] == ["keyphasor"] and f[0].clear_s is None
    assert f[0].onset_s == pytest.approx(KP[59] + 1.5 * 60.0 / RPM0)
    assert m.status()["keyphasor"]["sensor_fault"]["level"] == "WARN"


def test_speed_zero(block: ProbeBlock) -> None:
    speeds = [(t, 0.0 if 0.8 <= t < 1.0 else v) for t, v in SPEEDS]
    m = feed(Monitor(MonitorConfig()), block.split(256), KP, speeds)
    f = _faults(m)
    assert [e.probe for e in f] == ["speed"]
    assert f[0].onset_s == pytest.approx(0.8) and f[0].clear_s == pytest.approx(1.0)
    assert not [e for e in m.events if e.condition in ANALYSIS]
    assert not any(0.8 <= x.t_end_s and x.t_start_s < 1.0 for x in m.features)


def test_out_of_order_block_dropped(block: ProbeBlock) -> None:
    blocks = block.split(256)
    m = feed(Monitor(MonitorConfig()), blocks[:30] + [blocks[20]] + blocks[30:], KP, SPEEDS)
    f = _faults(m)
    assert [e.probe for e in f] == ["blocks"] and "out-of-order" in f[0].detail
    assert not [e for e in m.events if e.condition in ANALYSIS]


def _eventful_block() -> tuple[ProbeBlock, np.ndarray]:
    """½X from 0.6 s to 1.4 s, a NaN burst, and a dropped pulse: events of several kinds."""
    def orbit(t, phi):
        on = ((t > 0.6) & (t < 1.4)) * 12e-6
        return _orbit(t, phi)[0] + on * np.cos(phi / 2), _orbit(t, phi)[1] + on * np.sin(phi / 2)

    blk = orbit_block(T_END, {"brg1": orbit, "disk2": orbit}, PROFILE, noise=0.5e-6)
    data = blk.data.copy()
    data[0, 40000:40010] = np.nan
    data.flags.writeable = False
    blk = ProbeBlock(0, blk.fs_hz, blk.names, blk.angles_deg, blk.nodes, "m", data, 0)
    return blk, np.delete(KP, 70)


def test_chunking_invariance() -> None:
    blk, kp = _eventful_block()
    speeds = [(t, 0.0 if 0.3 <= t < 0.35 else v) for t, v in SPEEDS]
    a = feed(Monitor(MonitorConfig()), blk.split(256), kp, speeds)
    b = feed(Monitor(MonitorConfig()), blk.split(1000), kp, speeds)
    c = Monitor(MonitorConfig())
    for t, v in speeds:  # all speed readings, then all samples, then the pulses
        c.feed_speed(t, v)
    c.feed_block(blk)
    for t in kp:
        c.feed_keyphasor(t)
    conds = {(e.condition, e.probe) for e in a.events}
    assert {("subharmonic", "disk2"), ("sensor_fault", "brg1"), ("sensor_fault", "keyphasor"),
            ("sensor_fault", "speed")} <= conds
    assert a.events == b.events
    assert a.features == b.features
    assert [e for e in c.events if e.probe != "keyphasor"] == [e for e in a.events if e.probe != "keyphasor"]


def _snapshot_diff(before: dict, events: tuple) -> list:
    """What changed between two looks at every event (the re-scan `take_changes` saves a live node)."""
    out = []
    for e in events:
        k = (e.condition, e.probe, e.onset_s, e.revolution)
        was = before.get(k)
        if was is None:
            out.append((e, True))
        if (was is None or was) and not e.active:
            out.append((e, False))
        before[k] = e.active
    return out


def test_changes_are_what_a_rescan_of_the_events_finds() -> None:
    blk, kp = _eventful_block()
    blocks = blk.split(256)
    blocks = blocks[:20] + blocks[24:30] + [blocks[25]] + blocks[30:]  # a gap, an out-of-order block
    speeds = [(t, 0.0 if 0.3 <= t < 0.35 else v) for t, v in SPEEDS]
    m, seen, n = Monitor(MonitorConfig()), {}, 0
    kp, sp = list(kp), sorted(speeds)
    inputs = []
    for b in blocks:  # as `feed` interleaves them, one input at a time
        t_end = (b.first_sample_index + b.n_samples) / b.fs_hz
        while sp and sp[0][0] < t_end:
            inputs.append((m.feed_speed, sp.pop(0)))
        inputs.append((m.feed_block, (b,)))
        while kp and kp[0] < t_end:
            inputs.append((m.feed_keyphasor, (kp.pop(0),)))
    for fn, args in inputs:
        fn(*args)
        changes = m.take_changes()
        assert changes == _snapshot_diff(seen, m.events)
        n += len(changes)
    assert m.take_changes() == []
    assert n >= 10 and {e.probe for e in m.events if e.condition == "sensor_fault"} >= {"blocks", "speed"}


# -- the real simulator ---------------------------------------------------------------------------------


def _simulate(overrides: list[str], profile: SpeedProfile, duration_s: float):
    cfg = load_config(overrides=overrides)
    sim = Simulator(reduce_model(build_model(cfg)), profile)
    chunk = sim.advance(duration_s)
    blk = ProbeBlock.from_chunk(sim, chunk, default_probes(cfg), noise=0.5e-6, rng=1)
    kp = keyphasor_times(chunk)
    step = 256
    speeds = [(float(chunk.t_s[i]), float(chunk.speed_rad_s[i] / RPM))
              for i in range(0, len(chunk.t_s), step)]
    return cfg, sim.contact(chunk), chunk, blk, kp, speeds


def test_simulator_clean_no_rub() -> None:
    cfg, contact, chunk, blk, kp, speeds = _simulate([], SpeedProfile.constant(2000.0), 1.5)
    assert not contact.in_contact.any()
    m = feed(Monitor(MonitorConfig.from_rig(cfg)), blk.split(256), kp, speeds)
    assert len(m.features) >= 45
    assert not [e for e in m.events if e.condition in ("rub", "sensor_fault", "subharmonic", "oil_whirl")], \
        m.events


def test_simulator_rub_onset() -> None:
    """Run-up towards the critical: Disk 2 reaches the 0.45 mm stator at about 3430 rpm."""
    profile = SpeedProfile.parse("hold:3000:0.3,ramp:3800:1000")
    cfg, contact, chunk, blk, kp, speeds = _simulate([], profile, 1.1)
    first = chunk.t_s[np.argmax(contact.in_contact)]
    assert contact.in_contact.any() and first > 0.5
    m = feed(Monitor(MonitorConfig.from_rig(cfg)), blk.split(256), kp, speeds)
    rub = [e for e in m.events if e.condition == "rub"]
    assert rub and rub[0].probe == "disk2"
    rev_first = int(np.searchsorted(kp, first)) - 1
    assert rev_first - 2 <= rub[0].revolution <= rev_first + 10
    assert rub[0].onset_s <= kp[min(rev_first + 10, len(kp) - 1)]
    assert not [e for e in m.events if e.condition == "rub" and e.probe != "disk2"]
    assert not [e for e in m.events if e.condition == "sensor_fault"]


def test_simulator_oil_whirl() -> None:
    """6500 rpm with e = 0.05 mm (bench/solver_rtf.py's whirl case): the 0.4687X whirl of the README."""
    cfg, contact, chunk, blk, kp, speeds = _simulate(["disk1.eccentricity=5e-5", "disk2.eccentricity=5e-5"],
                                                     SpeedProfile.constant(6500.0), 2.0)
    assert not contact.in_contact.any()
    m = feed(Monitor(MonitorConfig.from_rig(cfg)), blk.split(256), kp, speeds)
    whirl = {e.probe: e for e in m.events if e.condition == "oil_whirl"}
    assert {"brg1", "brg2", "disk1"} <= set(whirl)
    for e in whirl.values():
        assert 0.46 < e.order < 0.49
    assert not [e for e in m.events if e.condition in ("rub", "subharmonic", "sensor_fault")]


def test_simulator_gap_volts_and_chunking() -> None:
    """The rubbing run-up in gap volts gives the metres' features; 256- and 1000-sample blocks the same
    events."""
    profile = SpeedProfile.parse("hold:3000:0.3,ramp:3800:1000")
    cfg = load_config()
    sim = Simulator(reduce_model(build_model(cfg)), profile)
    chunk = sim.advance(1.0)
    blk_m = ProbeBlock.from_chunk(sim, chunk, default_probes(cfg), noise=0.5e-6, rng=1)
    blk_v = ProbeBlock.from_chunk(sim, chunk, default_probes(cfg), noise=0.5e-6, rng=1, gap_voltage=True)
    kp = keyphasor_times(chunk)
    a = feed(Monitor(MonitorConfig.from_rig(cfg)), blk_m.split(256), kp)
    b = feed(Monitor(MonitorConfig.from_rig(cfg)), blk_m.split(1000), kp)
    v = feed(Monitor(MonitorConfig.from_rig(cfg)), blk_v.split(256), kp)
    assert a.events == b.events and a.features == b.features
    assert "rub" in {e.condition for e in a.events}
    assert [(e.condition, e.probe, e.revolution) for e in v.events] == \
        [(e.condition, e.probe, e.revolution) for e in a.events]
    for fa, fv in zip(a.features, v.features, strict=True):
        for name, pa in fa.probes.items():
            pv = fv.probes[name]
            assert pv.amp_1x == pytest.approx(pa.amp_1x, rel=1e-9, abs=1e-15)
            assert pv.pp == pytest.approx(pa.pp, rel=1e-9, abs=1e-15)


def test_stop_is_a_speed_fault_not_a_lost_keyphasor(block: ProbeBlock) -> None:
    speeds = [(t, 0.0 if t >= 1.0 else v) for t, v in SPEEDS]
    m = feed(Monitor(MonitorConfig()), block.split(256), KP[KP < 1.0], speeds)
    assert [(e.probe, e.clear_s) for e in m.events] == [("speed", None)]


def test_garbage_never_raises(block: ProbeBlock) -> None:
    m = Monitor(MonitorConfig())
    blocks = block.split(256)
    m.feed_speed(float("nan"), 3000.0)
    m.feed_speed(0.0, float("nan"))
    m.feed_keyphasor(float("nan"))
    m.feed_block(blocks[0])
    m.feed_block(blocks[1]._slice(0, 0))  # an empty block
    other = ProbeBlock(blocks[2].t0_ns, blocks[2].fs_hz, ("a_x",), (135.0,), (1,), "m", blocks[2].data[:1],
                       blocks[2].first_sample_index)
    m.feed_block(other)  # different channels
    for t in (0.0, 0.02, 0.01, 0.02):  # out of order and repeated pulses
        m.feed_keyphasor(t)
    feed(m, blocks[1:], KP[KP > 0.02], SPEEDS)
    assert all(e.condition == "sensor_fault" for e in m.events)
    assert len(m.features) > 90
