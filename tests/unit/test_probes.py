"""Proximity probes: projection along the probe axis, gap volts, runout, noise, blocks, bad input.

Independent references: the simulator's own node_xy (a probe at 0° must read x, at 90° y, at any angle the
projection), the API 670 scale factor, the standard error of a sample mean for the noise, and the shaft
phase for the runout.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.errors import ConfigError
from rotor_rig.model import build_model
from rotor_rig.probes import (
    Probe,
    ProbeBlock,
    ProbeSetup,
    Runout,
    default_probes,
    keyphasor_times,
    parse_probe,
    white_noise,
)
from rotor_rig.reduced_model import reduce_model
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def run(cfg):
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(3000.0))
    chunk = sim.advance(0.2)
    return sim, chunk


def test_axes_and_pairs(run, cfg) -> None:
    sim, chunk = run
    node = cfg.disk1.node
    x, y = sim.node_xy(chunk, node)
    probes = [Probe("px", node, 0.0), Probe("py", node, 90.0), Probe("a", node, 45.0),
              Probe("b", node, 135.0)]
    blk = ProbeBlock.from_chunk(sim, chunk, probes)
    assert blk.units == "m" and blk.data.shape == (4, len(chunk.t_s))
    np.testing.assert_allclose(blk.channel("px"), x, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(blk.channel("py"), y, rtol=1e-12, atol=1e-18)
    r = np.sqrt(0.5)
    np.testing.assert_allclose(blk.channel("a"), r * (x + y), rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(blk.channel("b"), r * (y - x), rtol=1e-12, atol=1e-18)
    # The 45° pair is orthogonal: it recovers the radius of the orbit.
    np.testing.assert_allclose(np.hypot(blk.channel("a"), blk.channel("b")), np.hypot(x, y), rtol=1e-12)


def test_default_probes(cfg) -> None:
    ps = default_probes(cfg)
    assert len(ps) == 8
    assert [p.name for p in ps] == ["brg1_x", "brg1_y", "brg2_x", "brg2_y", "disk1_x", "disk1_y", "disk2_x",
                                    "disk2_y"]
    assert {p.angle_deg for p in ps if p.name.endswith("_x")} == {135.0}
    assert {p.angle_deg for p in ps if p.name.endswith("_y")} == {45.0}
    assert [p.node for p in ps[::2]] == [*cfg.bearing.nodes, cfg.disk1.node, cfg.disk2.node]


def test_gap_voltage(run) -> None:
    sim, chunk = run
    p = [Probe("d", 5, 30.0)]
    m = ProbeBlock.from_chunk(sim, chunk, p)
    v = ProbeBlock.from_chunk(sim, chunk, p, gap_voltage=True)
    assert v.units == "V"
    # 7.87 V/mm, shaft towards the probe = smaller gap = less negative.
    np.testing.assert_allclose(v.data, -10.0 + 7.87 * (m.data * 1e3), rtol=1e-12)
    # 0.1 mm towards the probe is 0.787 V less negative.
    assert np.all(np.sign(v.data + 10.0) == np.sign(m.data))
    ro = ProbeBlock.from_chunk(sim, chunk, p, gap_voltage=True, runout=Runout((0.1e-3,))).data - v.data
    assert ro.max() == pytest.approx(0.787, rel=1e-3)


def test_noise_statistics_and_reproducible(run) -> None:
    sim, chunk = run
    p = [Probe("a", 3, 0.0), Probe("b", 3, 0.0)]
    clean = ProbeBlock.from_chunk(sim, chunk, p)
    noisy = ProbeBlock.from_chunk(sim, chunk, p, noise=2e-6, rng=11)
    e = noisy.data - clean.data
    n = e.shape[1]
    assert abs(e.mean()) < 4 * 2e-6 / np.sqrt(2 * n)
    assert e.std() == pytest.approx(2e-6, rel=4 / np.sqrt(2 * n))
    assert abs(np.corrcoef(e[0], e[1])[0, 1]) < 4 / np.sqrt(n)  # channels independent
    assert abs(np.corrcoef(e[0, 1:], e[0, :-1])[0, 1]) < 4 / np.sqrt(n)  # white
    again = ProbeBlock.from_chunk(sim, chunk, p, noise=2e-6, rng=11)
    np.testing.assert_array_equal(again.data, noisy.data)
    other = ProbeBlock.from_chunk(sim, chunk, p, noise=2e-6, rng=12)
    assert not np.array_equal(other.data, noisy.data)


def test_noise_does_not_depend_on_chunking(cfg) -> None:
    red = reduce_model(build_model(cfg))
    p = default_probes(cfg)
    one = Simulator(red, SpeedProfile.constant(3000.0))
    ref = ProbeBlock.from_chunk(one, one.advance(0.3), p, noise=1e-6, rng=5)
    many = Simulator(red, SpeedProfile.constant(3000.0))
    blocks = [ProbeBlock.from_chunk(many, many.advance(0.01), p, noise=1e-6, rng=5) for _ in range(30)]
    np.testing.assert_array_equal(np.concatenate([b.data for b in blocks], axis=1), ref.data)
    assert [b.first_sample_index for b in blocks] == list(range(0, 7680, 256))
    # And the noise alone, over block edges of the generator.
    np.testing.assert_array_equal(white_noise(1, 0, 1000, 100), white_noise(1, 0, 0, 2000)[1000:1100])


def test_runout_locked_to_phase(run) -> None:
    sim, chunk = run
    ro = Runout((5e-6, 2e-6), (30.0, -60.0))
    p = [Probe("x", 4, 0.0), Probe("y", 4, 90.0)]
    clean = ProbeBlock.from_chunk(sim, chunk, p)
    with_ro = ProbeBlock.from_chunk(sim, chunk, p, runout=ro)
    r = with_ro.data - clean.data
    phi = chunk.phase_rad
    expect_x = 5e-6 * np.cos(-phi + np.deg2rad(30)) + 2e-6 * np.cos(2 * -phi - np.deg2rad(60))
    np.testing.assert_allclose(r[0], expect_x, rtol=0, atol=1e-18)
    # Same value at every keyphasor instant (locked to the shaft, not to time).
    kp = keyphasor_times(chunk)
    vals = np.interp(kp, chunk.t_s, r[0])
    assert np.ptp(vals) < 0.05 * 5e-6
    # 1× runout is a forward circular orbit of radius A1.
    one = ProbeBlock.from_chunk(sim, chunk, p, runout=Runout((5e-6,))).data - clean.data
    np.testing.assert_allclose(np.hypot(one[0], one[1]), 5e-6, rtol=1e-12)
    # Per-probe runout: only the named channel.
    only = ProbeBlock.from_chunk(sim, chunk, p, runout={"y": ro}).data - clean.data
    assert np.all(only[0] == 0) and np.any(only[1] != 0)


def test_blocks_read_only_and_split(run) -> None:
    sim, chunk = run
    blk = ProbeBlock.from_chunk(sim, chunk, default_probes(sim.reduced.model.config))
    with pytest.raises(ValueError):
        blk.data[0, 0] = 1.0
    parts = blk.split(256)
    assert [b.n_samples for b in parts] == [256] * 20
    np.testing.assert_array_equal(np.concatenate([b.data for b in parts], axis=1), blk.data)
    assert parts[1].first_sample_index == 256
    assert parts[1].t0_ns == 10_000_000  # 256 / 25.6 kHz = 10 ms
    assert not parts[1].data.flags.writeable
    assert [b.n_samples for b in blk.split(3000)] == [3000, 2120]
    with pytest.raises(ConfigError):
        blk.split(0)
    kp = keyphasor_times(chunk)
    assert not kp.flags.writeable and np.all(np.diff(kp) > 0)
    np.testing.assert_allclose(np.diff(kp), 60 / 3000, rtol=1e-9)


def test_bad_input(run) -> None:
    sim, chunk = run
    n = sim.reduced.model.config.n_nodes
    with pytest.raises(ConfigError) as e:
        ProbeBlock.from_chunk(sim, chunk, [Probe("p", n + 1, 0.0)])
    assert e.value.key == "probe.node"
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ConfigError) as e:
            Probe("p", bad, 0.0)
        assert e.value.key == "probe.node"
    for bad in (np.nan, np.inf):
        with pytest.raises(ConfigError) as e:
            Probe("p", 1, bad)
        assert e.value.key == "probe.angle_deg"
    for bad in (-1e-6, np.nan):
        with pytest.raises(ConfigError) as e:
            ProbeBlock.from_chunk(sim, chunk, [Probe("p", 1, 0.0)], noise=bad)
        assert e.value.key == "noise"
    with pytest.raises(ConfigError) as e:
        Runout((-1e-6,))
    assert e.value.key == "runout.amplitudes_m"
    with pytest.raises(ConfigError) as e:
        ProbeBlock.from_chunk(sim, chunk, [Probe("p", 1, 0.0), Probe("p", 2, 0.0)])
    assert e.value.key == "probe.name"
    with pytest.raises(ConfigError) as e:
        ProbeBlock.from_chunk(sim, chunk, [Probe("p", 1, 0.0)], noise=1e-6, rng=-3)
    assert e.value.key == "rng"


def test_parse_probe_and_setup_errors_name_the_field() -> None:
    assert parse_probe(" disk2_x : 8 : 135 ") == Probe("disk2_x", 8, 135.0)
    cases = (("disk2_x:8", "probes"), ("a:b:1", "NODE"), ("a:3:east", "ANGLE_DEG"), ("a:0:1", "node"))
    for bad, field in cases:
        with pytest.raises(ConfigError, match=field):
            parse_probe(bad)
    with pytest.raises(ConfigError, match="probe_noise_m"):
        ProbeSetup((Probe("a", 2, 0.0),), noise_m=-1e-6)
    with pytest.raises(ConfigError, match="noise_seed"):
        ProbeSetup((Probe("a", 2, 0.0),), seed=-1)
