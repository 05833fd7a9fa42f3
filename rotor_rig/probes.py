"""Proximity probes as a monitoring system sees them: displacement along each probe's axis, in blocks.

Conventions (MODEL.md §2: x horizontal, y vertical up, both in the plane of the shaft section):

- A probe mounted at ``angle_deg`` (measured from +x towards +y) reads the shaft displacement towards itself,
  ``d = x cos a + y sin a`` (m). Positive d means the shaft moved towards the probe: the gap shrank.
- The default pairs follow the usual vertical-split mounting, seen from the drive end: the "Y" probe at 45°
  right of vertical is at 45° from +x, the "X" probe at 45° left of vertical is at 135° from +x.
- Gap voltage: an API 670 probe outputs -7.87 V/mm of gap around a -10 V mean gap, so a shaft moving towards
  the probe (gap decreasing) makes the voltage less negative: ``V = -10 + 7.87e3 d`` (d in m).
- Runout (electrical and mechanical, of the probe's track on the shaft) is a pattern fixed to the shaft
  surface, ``r(β) = Σ_h A_h cos(h β + θ_h)`` at body angle β; a probe at angle a sees body angle
  ``β = a − φ``, so the reading is locked to the shaft phase φ and a 1× runout looks like a forward orbit.
- Noise is white, std ``noise`` (m), drawn per absolute sample index from a counter-based generator (Philox
  keyed by seed, channel index and block of `NOISE_BLOCK` samples). The same seed gives the same noisy sample
  k whatever the chunking: one 1-s chunk and a hundred 10-ms chunks give identical blocks.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .config import RigConfig
from .errors import ConfigError
from .solver.simulator import Chunk, Simulator

GAP_VOLTS = -10.0  # mean gap voltage (V)
SENSITIVITY_V_PER_M = 7.87e3  # API 670 probe sensitivity, 7.87 V/mm of gap
NOISE_BLOCK = 1024  # samples per noise-generator block (the counter unit; no effect on the values' law)
NOISE_BLOCKS_CACHED = 256  # the blocks last drawn (2 MiB): every channel's current one, many times over


@dataclass(frozen=True, slots=True)
class Probe:
    """One proximity probe.

    Attributes
    ----------
    name : str
        Channel name, e.g. ``"brg1_x"``.
    node : int
        1-based shaft node it looks at (checked against the mesh in `ProbeBlock.from_chunk`).
    angle_deg : float
        Mounting angle from +x towards +y (deg); it reads ``x cos a + y sin a`` (m).
    """

    name: str
    node: int
    angle_deg: float

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("probe.name", self.name, "a non-empty channel name")
        if isinstance(self.node, bool) or not isinstance(self.node, (int, np.integer)) or self.node < 1:
            raise ConfigError("probe.node", self.node, "an integer node number >= 1")
        if not np.isfinite(self.angle_deg):
            raise ConfigError("probe.angle_deg", self.angle_deg, "a finite angle (deg from +x towards +y)")


@dataclass(frozen=True, slots=True)
class Runout:
    """Runout pattern of a probe track, fixed to the shaft surface.

    Attributes
    ----------
    amplitudes_m : tuple of float
        Amplitude A_h (m, >= 0) of harmonic h = 1, 2, ... of the shaft phase.
    phases_deg : tuple of float
        Phase θ_h of each harmonic (deg); zeros when omitted.
    """

    amplitudes_m: tuple[float, ...]
    phases_deg: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        a = np.asarray(self.amplitudes_m, dtype=float)
        if a.ndim != 1 or not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ConfigError("runout.amplitudes_m", self.amplitudes_m,
                              "finite amplitudes >= 0 (m), one per harmonic")
        if self.phases_deg and (len(self.phases_deg) != len(a) or not np.all(np.isfinite(self.phases_deg))):
            raise ConfigError("runout.phases_deg", self.phases_deg,
                              f"{len(a)} finite phases (deg), one per harmonic, or none")

    def reading(self, phase_rad: np.ndarray, angle_deg: float) -> np.ndarray:
        """Runout seen by a probe at ``angle_deg`` when the shaft is at phase ``phase_rad`` (m)."""
        beta = math.radians(angle_deg) - np.asarray(phase_rad, dtype=float)
        out = np.zeros_like(beta)
        for h, amp in enumerate(self.amplitudes_m, start=1):
            th = math.radians(self.phases_deg[h - 1]) if self.phases_deg else 0.0
            out += amp * np.cos(h * beta + th)
        return out


def default_probes(cfg: RigConfig) -> tuple[Probe, ...]:
    """X/Y pairs at both bearings and both disks: X at 135° from +x (45° left of vertical), Y at 45°.

    >>> from rotor_rig.config import load_config
    >>> [p.name for p in default_probes(load_config())][:2]
    ['brg1_x', 'brg1_y']
    """
    places = [(f"brg{i}", n) for i, n in enumerate(cfg.bearing.nodes, start=1)]
    places += [("disk1", cfg.disk1.node), ("disk2", cfg.disk2.node)]
    return tuple(p for name, node in places
                 for p in (Probe(f"{name}_x", node, 135.0), Probe(f"{name}_y", node, 45.0)))


def probe_planes(names: Sequence[str]) -> tuple[tuple[str, int, int], ...]:
    """The X/Y planes among channel names: ``(plane, ix, iy)`` for each ``<plane>_x`` that has a
    ``<plane>_y``, in the order of the X channels.

    >>> probe_planes(("disk2_x", "disk2_y", "brg1_y", "brg1_x", "lone_x"))
    (('disk2', 0, 1), ('brg1', 3, 2))
    """
    names = tuple(names)
    return tuple((n[:-2], i, names.index(n[:-2] + "_y")) for i, n in enumerate(names)
                 if n.endswith("_x") and n[:-2] + "_y" in names)


def reading_m(data: np.ndarray, units: str) -> np.ndarray:
    """Probe readings as displacement towards the probe (m), whatever their unit: gap volts
    (``units == "V"``) are converted back by ``d = (V + 10) / 7.87e3``; metres are returned as floats.

    >>> np.round(reading_m(np.array([-10.0, -2.13]), "V") * 1e3, 9).tolist()  # mm
    [0.0, 1.0]
    """
    if units == "V":
        return (np.asarray(data, dtype=float) - GAP_VOLTS) / SENSITIVITY_V_PER_M
    return np.asarray(data, dtype=float)


def parse_probe(text: str) -> Probe:
    """A probe from ``"NAME:NODE:ANGLE_DEG"``, e.g. ``"disk2_x:8:135"``; ConfigError names a bad field."""
    fields = text.split(":")
    if len(fields) != 3:
        raise ConfigError("probes", text, "entries NAME:NODE:ANGLE_DEG, e.g. disk2_x:8:135")
    name, node, angle = (f.strip() for f in fields)
    try:
        node_i = int(node)
    except ValueError:
        raise ConfigError("probes", text, "NODE must be an integer node number >= 1") from None
    try:
        angle_f = float(angle)
    except ValueError:
        raise ConfigError("probes", text, "ANGLE_DEG must be a number (deg from +x towards +y)") from None
    return Probe(name, node_i, angle_f)


@dataclass(frozen=True)
class ProbeSetup:
    """The instrumentation of a run: which probes, and what they add to the true displacement.

    Attributes
    ----------
    probes : tuple of Probe
    noise_m : float
        White-noise standard deviation (m, >= 0); 0 for none.
    runout : Runout or None
        One runout pattern for every probe track.
    gap_voltage : bool
        Output volts (``-10 + 7.87e3 d``) instead of metres.
    seed : int
        Noise seed (>= 0); the same seed gives the same noise whatever the chunking.
    """

    probes: tuple[Probe, ...]
    noise_m: float = 0.0
    runout: Runout | None = None
    gap_voltage: bool = False
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.probes:
            raise ConfigError("probes", self.probes, "at least one probe")
        if not (np.isfinite(self.noise_m) and self.noise_m >= 0):
            raise ConfigError("probe_noise_m", self.noise_m, "a finite standard deviation >= 0 (m)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ConfigError("noise_seed", self.seed, "an integer >= 0")

    @staticmethod
    def default(cfg: RigConfig) -> ProbeSetup:
        """`default_probes`, no noise, no runout, metres."""
        return ProbeSetup(default_probes(cfg))

    def block(self, sim: Simulator, chunk: Chunk) -> ProbeBlock:
        """What these probes read over ``chunk`` (see `ProbeBlock.from_chunk`)."""
        return ProbeBlock.from_chunk(sim, chunk, self.probes, noise=self.noise_m or None, runout=self.runout,
                                     gap_voltage=self.gap_voltage, rng=int(self.seed))


def keyphasor_times(chunk: Chunk) -> np.ndarray:
    """Keyphasor instants of a chunk (s), φ = 2πk exactly; a read-only copy."""
    t = np.array(chunk.keyphasor_t_s, dtype=float)
    t.flags.writeable = False
    return t


def _seed_entropy(rng: int | np.random.SeedSequence | None) -> int:
    if rng is None:
        return 0
    if isinstance(rng, np.random.SeedSequence):
        return int(rng.generate_state(1, np.uint64)[0])
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)) or rng < 0:
        raise ConfigError("rng", rng, "an integer seed >= 0, a numpy SeedSequence, or None (seed 0)")
    return int(rng)


def white_noise(seed: int, channel: int, k0: int, n: int) -> np.ndarray:
    """Standard normal samples for absolute sample indices k0 .. k0+n-1 of one channel.

    Sample k comes from block ``k // NOISE_BLOCK``, whose generator is Philox keyed by (seed, channel, block),
    so the value of sample k depends on nothing else: not on the chunking, nor on the other channels.
    """
    out = np.empty(n)
    if n == 0:
        return out
    b0, b1 = k0 // NOISE_BLOCK, (k0 + n - 1) // NOISE_BLOCK
    for b in range(b0, b1 + 1):
        block = _noise_block(seed, channel, b)
        lo, hi = max(k0, b * NOISE_BLOCK), min(k0 + n, (b + 1) * NOISE_BLOCK)
        out[lo - k0:hi - k0] = block[lo - b * NOISE_BLOCK:hi - b * NOISE_BLOCK]
    return out


@functools.lru_cache(maxsize=NOISE_BLOCKS_CACHED)
def _noise_block(seed: int, channel: int, block: int) -> np.ndarray:
    """Block ``block`` of one channel's noise (read-only). Cached: a 10-ms chunk at 25.6 kHz is a quarter of
    a block, and making the generator costs more than drawing from it."""
    ss = np.random.SeedSequence(seed, spawn_key=(channel, block))
    out = np.random.Generator(np.random.Philox(ss)).standard_normal(NOISE_BLOCK)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class ProbeBlock:
    """Probe samples of consecutive instants on the absolute grid k / fs_hz.

    Attributes
    ----------
    t0_ns : int
        Time of the first sample (ns), ``round(first_sample_index * 1e9 / fs_hz)``.
    fs_hz : float
        Sample rate (Hz).
    names, angles_deg, nodes : tuple
        Per channel: name, mounting angle (deg from +x towards +y), 1-based node.
    units : str
        ``"m"`` (displacement towards the probe) or ``"V"`` (gap voltage).
    data : numpy.ndarray
        Samples, shape (n_channels, n_samples), read-only.
    first_sample_index : int
        Absolute index k of the first sample.
    """

    t0_ns: int
    fs_hz: float
    names: tuple[str, ...]
    angles_deg: tuple[float, ...]
    nodes: tuple[int, ...]
    units: str
    data: np.ndarray
    first_sample_index: int

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.shape[0] != len(self.names):
            raise ValueError(f"data must have shape (n_channels={len(self.names)}, n_samples)")
        if self.data.flags.writeable:
            raise ValueError("ProbeBlock.data must be read-only")

    @property
    def n_samples(self) -> int:
        return int(self.data.shape[1])

    @property
    def t_s(self) -> np.ndarray:
        """Sample times (s)."""
        return (self.first_sample_index + np.arange(self.n_samples)) / self.fs_hz

    def channel(self, name: str) -> np.ndarray:
        """The samples of the channel called ``name`` (read-only view)."""
        return self.data[self.names.index(name)]

    def split(self, n: int) -> list[ProbeBlock]:
        """Cut into consecutive blocks of ``n`` samples (the last one shorter if n does not divide)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ConfigError("n", n, "an integer block length >= 1 (samples)")
        return [self._slice(i, min(i + n, self.n_samples)) for i in range(0, self.n_samples, n)]

    def _slice(self, i: int, j: int) -> ProbeBlock:
        k = self.first_sample_index + i
        data = self.data[:, i:j]  # a view of read-only data is read-only
        return ProbeBlock(_t_ns(k, self.fs_hz), self.fs_hz, self.names, self.angles_deg, self.nodes,
                          self.units, data, k)

    @staticmethod
    def from_chunk(sim: Simulator, chunk: Chunk, probes: Sequence[Probe], *, noise: float | None = None,
                   runout: Runout | Mapping[str, Runout] | None = None, gap_voltage: bool = False,
                   rng: int | np.random.SeedSequence | None = None) -> ProbeBlock:
        """What the probes read over one simulator chunk.

        Parameters
        ----------
        sim : Simulator
            The simulator that produced ``chunk`` (for the node mode shapes and the mesh).
        chunk : Chunk
        probes : sequence of Probe
        noise : float, optional
            White-noise standard deviation (m, >= 0), added per sample; see `white_noise`.
        runout : Runout or mapping of probe name to Runout, optional
            Track runout, locked to ``chunk.phase_rad``; one pattern for all probes, or one per name
            (probes not named have none).
        gap_voltage : bool
            Output volts, ``-10 + 7.87e3 d``, instead of metres.
        rng : int or numpy.random.SeedSequence, optional
            Noise seed (default 0). The same seed gives the same sample k in any chunking.
        """
        n_nodes = sim.reduced.model.config.n_nodes
        if not probes:
            raise ConfigError("probes", probes, "at least one probe")
        names = [p.name for p in probes]
        if len(set(names)) != len(names):
            raise ConfigError("probe.name", names, "distinct channel names")
        for p in probes:
            if p.node > n_nodes:
                raise ConfigError("probe.node", p.node, f"an integer node number in 1..{n_nodes}")
        if noise is not None and not (np.isfinite(noise) and noise >= 0):
            raise ConfigError("noise", noise, "a finite standard deviation >= 0 (m)")
        if runout is not None and not isinstance(runout, (Runout, Mapping)):
            raise ConfigError("runout", runout, "a Runout, or a mapping of probe name to Runout")
        if isinstance(runout, Mapping) and set(runout) - set(names):
            raise ConfigError("runout", sorted(set(runout) - set(names)), f"probe names among {names}")
        seed = _seed_entropy(rng)
        fs = chunk.fs_hz
        n = len(chunk.t_s)
        # The chunk's own first time gives k0; an empty chunk starts at the simulator's next sample.
        k0 = int(round((chunk.t_s[0] if n else sim.t_s) * fs))
        data = np.empty((len(probes), n))
        xy = {}
        for c, p in enumerate(probes):
            if p.node not in xy:
                xy[p.node] = sim.node_xy(chunk, p.node)
            x, y = xy[p.node]
            a = np.deg2rad(p.angle_deg)
            d = x * np.cos(a) + y * np.sin(a)
            pattern = runout.get(p.name) if isinstance(runout, Mapping) else runout
            if pattern is not None:
                d = d + pattern.reading(chunk.phase_rad, p.angle_deg)
            if noise:
                d = d + noise * white_noise(seed, c, k0, n)
            data[c] = GAP_VOLTS + SENSITIVITY_V_PER_M * d if gap_voltage else d
        data.flags.writeable = False
        return ProbeBlock(_t_ns(k0, fs), float(fs), tuple(names), tuple(float(p.angle_deg) for p in probes),
                          tuple(int(p.node) for p in probes), "V" if gap_voltage else "m", data, k0)


def _t_ns(k: int, fs_hz: float) -> int:
    """Time of sample k in integer nanoseconds (exact for integer rates up to ~1e8 s)."""
    if float(fs_hz).is_integer():
        return (k * 1_000_000_000 + int(fs_hz) // 2) // int(fs_hz)
    return int(round(k * 1e9 / fs_hz))
