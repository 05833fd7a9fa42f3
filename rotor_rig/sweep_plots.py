"""Figures of a sweep, laid out like the paper's: the bifurcation diagram and, for chosen values, the state
plot (orbit with the stator circle, Poincaré section, spectrum in orders of running speed).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .plots import DPI, _new_figure, plot_orbit, plot_poincare, plot_spectrum
from .signal.spectrum import dominant_lines
from .sweep_kinds import SWEEP_KINDS
from .sweeps import PointResult, SweepResult

_DIRECTION_STYLE = {"up": ("tab:blue", "continuation, increasing"), "down": ("tab:orange",
                                                                              "continuation, decreasing"),
                    "fixed": ("k", "fixed initial conditions")}


def plot_bifurcation(path: str | Path, result: SweepResult, *, title: str | None = None) -> Path:
    """Bifurcation diagram: Disk-2 x at the keyphasor phase against the swept parameter (MODEL.md §12.1).

    Each direction of a continuation sweep gets its own colour (hysteresis shows as disagreement); values
    with rub are marked along the top, diverged values along the bottom.
    """
    kind = SWEEP_KINDS[result.spec.kind]
    label, factor = kind.axis_label, kind.display_factor
    fig = _new_figure((9.0, 4.8))
    ax = fig.add_subplot()
    seen = set()
    for p in result.points:
        colour, name = _DIRECTION_STYLE[p.direction]
        if len(p.poincare):
            ax.plot(np.full(len(p.poincare), p.value * factor), 1e6 * p.poincare[:, 0], ".", ms=1.5,
                    color=colour, label=None if p.direction in seen else name, alpha=0.6, mew=0)
            seen.add(p.direction)
    rub = [p.value * factor for p in result.points if p.classification.get("rub")]
    div = [p.value * factor for p in result.points if p.diverged]
    ax.set_xlabel(label)
    ax.set_ylabel("Disk 2 x at keyphasor [µm]")
    if kind.log_axis:
        ax.set_xscale("log")
    ymin, ymax = ax.get_ylim()
    if rub:
        ax.plot(rub, np.full(len(rub), ymax), "|", color="tab:red", ms=5, label="rub")
    if div:
        ax.plot(div, np.full(len(div), ymin), "x", color="k", label="diverged")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, lw=0.3)
    s = result.spec
    ax.set_title(title or f"{kind.name} sweep ({len(s.values)} values, {kind.unit}), "
                          f"{s.transient_revs} transient + {s.recorded_revs} recorded rev")
    out = Path(path)
    fig.savefig(out, dpi=DPI)
    return out


def plot_state(path: str | Path, point: PointResult, clearance: float, *, title: str,
               center: tuple[float, float] = (0.0, 0.0)) -> Path:
    """Orbit + stator circle, Poincaré section and Disk-2 x spectrum of one sweep value (MODEL.md §12.2–4).

    ``center`` is the stator centre drawn with the orbit [m]: (0, 0) unless the stator is offset (its rest
    position for a flexible stator, MODEL.md §16.1–16.2).
    """
    fig = _new_figure((13.0, 4.2))
    a1, a2, a3 = fig.subplots(1, 3)
    if len(point.orbit):
        plot_orbit(a1, point.orbit[:, 0], point.orbit[:, 1], clearance, center)
        plot_poincare(a2, point.poincare[:, 0], point.poincare[:, 1], clearance)
        lines = dominant_lines(point.orders, point.amplitude, n=6, min_rel=0.02)
        plot_spectrum(a3, point.orders, point.amplitude, max_order=3.0, lines=lines)
    c = point.classification
    rub = c.get("rub_kind", "none")
    fig.suptitle(f"{title}: {c['motion']}, rub: {rub}")
    a1.set_title("Disk 2 orbit")
    a2.set_title("Poincaré section")
    a3.set_title("spectrum of Disk 2 x")
    out = Path(path)
    fig.savefig(out, dpi=DPI)
    return out


def nearest(points: Sequence[PointResult], value: float, direction: str | None = None) -> PointResult:
    """The run whose value is closest to ``value`` (first direction found unless one is given)."""
    cands = [p for p in points if direction is None or p.direction == direction]
    return min(cands, key=lambda p: abs(p.value - value))
