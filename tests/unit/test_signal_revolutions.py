"""The one revolution slicer: the first sample at or after an instant, the cut, and the monitor and the
viewer cutting the same samples."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostics_synth import FS, feed, keyphasor_instants, orbit_block

from rotor_rig.diagnostics import Monitor, MonitorConfig
from rotor_rig.signal.revolutions import (
    RevolutionSpan,
    SampleBuffer,
    cut_revolution,
    first_sample_at_or_after,
)
from rotor_rig.speed import SpeedProfile
from rotor_rig.view import RevolutionTracker


@pytest.mark.parametrize("k", [0, 1, 3, 2560, 10_752, 25_600 * 3600 + 7, 2**40 + 3])
def test_an_instant_on_the_grid_selects_its_own_sample(k: int) -> None:
    # As computed, off by a rounding: another route to k / fs, or one ulp either side.
    for t in (k / FS, k * (1.0 / FS), k / FS * (1 + 2**-52), k / FS * (1 - 2**-53)):
        assert first_sample_at_or_after(t, FS) == k


def test_an_instant_between_samples_selects_the_next() -> None:
    for k in (0, 5, 10_751, 92_160_000):
        assert first_sample_at_or_after((k + 0.5) / FS, FS) == k + 1
        assert first_sample_at_or_after((k + 1e-4) / FS, FS) == k + 1
    assert first_sample_at_or_after(-0.5 / FS, FS) == 0


def test_the_cut_holds_the_revolution_and_one_sample_each_side() -> None:
    buf = SampleBuffer(1, FS, 8)
    buf.restart(100)
    buf.append(np.arange(100, 400, dtype=float)[None, :])
    span = RevolutionSpan.between(150.3 / FS, 301.0 / FS, FS)
    assert (span.first, span.stop) == (151, 301)
    assert buf.holds(span)
    cut = cut_revolution(buf, span)
    np.testing.assert_array_equal(cut.data[0], np.arange(150, 302))
    assert np.all(cut.t_s[1:-1] >= span.t_open_s) and np.all(cut.t_s[1:-1] < span.t_close_s)
    assert cut.t_s[0] < span.t_open_s and cut.t_s[-1] >= span.t_close_s
    assert cut.inner_phase_rad[0] >= 0.0 and cut.inner_phase_rad[-1] < 2 * np.pi
    buf.forget_before(300)
    assert not buf.holds(span) and buf.start == 300


def test_monitor_and_viewer_cut_the_same_samples() -> None:
    profile = SpeedProfile.parse("hold:2000:0.1,ramp:4000:2000")  # a hold, then a ramp (quadratic phase)
    t_end = 0.6
    kp = keyphasor_instants(profile, t_end)
    block = orbit_block(t_end, {"disk2": lambda t, phi: (4e-5 * np.cos(phi), 3e-5 * np.sin(phi - 0.2))},
                        profile, noise=0.5e-6)
    blocks = block.split(256)
    monitor = feed(Monitor(MonitorConfig()), blocks, kp)
    viewer = RevolutionTracker(n_harmonics=8)  # the monitor's fit
    revs = []
    for b in blocks:
        revs += viewer.feed_block(b)
    for t in kp:
        revs += viewer.feed_keyphasor(float(t))
    by_index = {r.index: r for r in revs}
    assert len(monitor.features) >= 20
    for f in monitor.features:
        r = by_index[f.revolution]
        assert (r.t_open_s, r.t_close_s) == (f.t_start_s, f.t_end_s)
        assert float(r.fit.amp[0, 0]) == f.probes["disk2_x"].amp_1x
        assert float(r.fit.pp[1]) == f.probes["disk2_y"].pp
