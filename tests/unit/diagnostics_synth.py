"""Synthetic inputs for the diagnostics tests: analytic probe signals, exact keyphasor instants, feeding."""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from rotor_rig.diagnostics import Monitor
from rotor_rig.probes import ProbeBlock
from rotor_rig.speed import SpeedProfile

FS = 25_600.0
ANGLES = {"x": 135.0, "y": 45.0}


def keyphasor_instants(profile: SpeedProfile, t_end: float) -> np.ndarray:
    """Instants where φ(t) = 2πk, k = 0, 1, ..., by Newton on the exact phase."""
    n = int(np.floor(profile.phase(t_end) / (2 * np.pi)))
    target = 2 * np.pi * np.arange(n + 1)
    grid = np.linspace(0.0, t_end, 200_001)
    t = np.interp(target, profile.phase(grid), grid)
    for _ in range(6):
        w = np.maximum(profile.omega(t), 1e-9)
        t = t - (profile.phase(t) - target) / w
    return t


def orbit_block(t_end: float, orbits: dict[str, Callable[[np.ndarray, np.ndarray], tuple]],
                profile: SpeedProfile, *, noise: float = 0.0, seed: int = 0, fs: float = FS) -> ProbeBlock:
    """Probe readings of planes whose orbit (x, y)(t, φ) is given, X at 135°, Y at 45°."""
    k = np.arange(int(round(t_end * fs)))
    t = k / fs
    phi = profile.phase(t)
    rng = np.random.default_rng(seed)
    names, angles, rows = [], [], []
    for plane, f in orbits.items():
        x, y = f(t, phi)
        for s, a in ANGLES.items():
            r = np.radians(a)
            d = x * np.cos(r) + y * np.sin(r)
            rows.append(d + noise * rng.standard_normal(len(t)) if noise else d)
            names.append(f"{plane}_{s}")
            angles.append(a)
    data = np.array(rows)
    data.flags.writeable = False
    return ProbeBlock(0, fs, tuple(names), tuple(angles), tuple(range(1, len(names) + 1)), "m", data, 0)


def feed(monitor: Monitor, blocks: Iterable[ProbeBlock], kp: np.ndarray,
         speeds: Iterable[tuple[float, float]] = ()) -> Monitor:
    """Feed blocks, each followed by the keyphasor pulses and speed readings up to its end time."""
    kp = list(kp)
    sp = sorted(speeds)
    for b in blocks:
        t_end = (b.first_sample_index + b.n_samples) / b.fs_hz
        while sp and sp[0][0] < t_end:
            monitor.feed_speed(*sp.pop(0))
        monitor.feed_block(b)
        while kp and kp[0] < t_end:
            monitor.feed_keyphasor(kp.pop(0))
    for t in kp:
        monitor.feed_keyphasor(t)
    return monitor
