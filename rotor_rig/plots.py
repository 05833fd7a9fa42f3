"""PNG figures of runs and of the linear analysis: orbit, Poincaré section, order spectrum, Campbell diagram.

Figures are built on :class:`matplotlib.figure.Figure` with an explicit Agg canvas, never through ``pyplot``:
no global figure registry, no backend switch, nothing left open after a call, so the functions are safe in
threads, tests and ROS nodes alike. The ``plot_*`` functions draw on an ``Axes`` the caller owns (and return
it); :func:`plot_campbell` and :func:`save_run_figures` write files.

Lengths are stored in m and drawn in µm or mm, whichever keeps the numbers readable (MODEL.md §12.3–§12.4).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .linear import CampbellData
from .signal.spectrum import order_spectrum
from .simulate import POINTS_PER_REV, SimulationResult

__all__ = ["plot_campbell", "plot_orbit", "plot_poincare", "plot_spectrum", "save_run_figures"]

ORBIT_COLOR = "tab:blue"
STATOR_COLOR = "tab:red"
DPI = 110
# The orbit figure shows the last revolutions only (MODEL.md §12.4: the last 20-50), so a slow drift or a
# long recording does not fill the plot with overlapping loops.
ORBIT_REVS = 50
# Campbell points of roots damped beyond this are drawn faded: with the oil film, near-real roots (ζ → 1)
# cross the 1X line without being resonances.
FADE_DAMPING_RATIO = 0.5
_WHIRL_STYLE = {
    "forward": {"color": "tab:blue", "marker": "^", "label": "forward whirl"},
    "backward": {"color": "tab:red", "marker": "v", "label": "backward whirl"},
    "mixed": {"color": "0.5", "marker": ".", "label": "mixed"},
    "torsional": {"color": "tab:green", "marker": "s", "label": "torsional"},
}


def _length_scale(extent_m: float) -> tuple[float, str]:
    """Factor and unit label to draw lengths of about ``extent_m``: µm below 1 mm, else mm."""
    return (1e6, "µm") if extent_m < 1e-3 else (1e3, "mm")


def _new_figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)  # attaches itself as fig.canvas: rendering goes through Agg whatever the backend
    return fig


def _circle(ax: Axes, radius: float, scale: float, center: tuple[float, float] = (0.0, 0.0),
            **style: object) -> None:
    th = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(scale * (center[0] + radius * np.cos(th)), scale * (center[1] + radius * np.sin(th)), **style)


def plot_orbit(ax: Axes, x: np.ndarray, y: np.ndarray, clearance: float | None,
               center: tuple[float, float] = (0.0, 0.0)) -> Axes:
    """Draw an orbit (blue) inside the stator circle of radius ``clearance`` about ``center`` (red), axes
    equal.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes.
    x, y : numpy.ndarray
        Orbit coordinates [m], shape (N,).
    clearance : float or None
        Radius of the stator circle ("boundary") [m]; ``None`` draws no circle.
    center : tuple of float
        The stator centre [m]: the bearing axis (0, 0) unless the stator is offset (MODEL.md §16.1).

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r_max = float(np.hypot(x, y).max()) if len(x) else 0.0
    scale, unit = _length_scale(max(r_max, (clearance or 0.0) + float(np.hypot(*center))))
    ax.plot(scale * x, scale * y, color=ORBIT_COLOR, lw=0.7, label="orbit")
    if clearance is not None:
        offset = "" if center == (0.0, 0.0) else (f", centre ({scale * center[0]:.4g}, "
                                                  f"{scale * center[1]:.4g}) {unit}")
        _circle(ax, clearance, scale, center, color=STATOR_COLOR, lw=1.2,
                label=f"stator, δ = {scale * clearance:.4g} {unit}{offset}")
    ax.plot([0.0], [0.0], "+", color="0.4", ms=8)  # the bearing axis, where the stator is centred
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize="small")
    return ax


def plot_poincare(ax: Axes, px: np.ndarray, py: np.ndarray, clearance: float | None = None, *,
                  zoom: bool = True) -> Axes:
    """Draw Poincaré points (one per revolution, at the keyphasor) with the stator circle.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes.
    px, py : numpy.ndarray
        Section points [m].
    clearance : float or None
        Stator radius [m], drawn dashed red; ``None`` draws no circle.
    zoom : bool
        Frame the points rather than the whole stator: a period-2 pair a few µm apart would otherwise
        look like one dot.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    px = np.asarray(px, dtype=float)
    py = np.asarray(py, dtype=float)
    n = len(px)
    spread = float(max(np.ptp(px), np.ptp(py))) if n else 0.0
    extent = spread if zoom and n else max(clearance or 0.0, float(np.hypot(px, py).max()) if n else 0.0)
    scale, unit = _length_scale(extent if extent > 0 else (clearance or 1e-4))
    if clearance is not None:
        _circle(ax, clearance, scale, color=STATOR_COLOR, lw=1.0, ls="--", label="stator")
    ax.plot(scale * px, scale * py, ".", color="k", ms=4, label=f"{n} points")
    if zoom and n:
        # Half-width: the spread plus a margin, never under 1 µm so a single point sits in a readable frame.
        half = max(0.6 * spread, 1e-6)
        cx, cy = 0.5 * (px.max() + px.min()), 0.5 * (py.max() + py.min())
        ax.set_xlim(scale * (cx - half), scale * (cx + half))
        ax.set_ylim(scale * (cy - half), scale * (cy + half))
    # A square frame was just set; "box" keeps it, where "datalim" would override the limits.
    ax.set_aspect("equal", adjustable="box" if zoom and n else "datalim")
    # A zoomed frame far from the origin has long tick labels (−1381.25 …): few ticks keep them apart.
    ax.xaxis.set_major_locator(MaxNLocator(4))
    ax.yaxis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize="small")
    return ax


def plot_spectrum(ax: Axes, orders: np.ndarray, amp: np.ndarray, *, max_order: float = 4.0,
                  lines: Sequence[tuple[float, float]] = ()) -> Axes:
    """Draw an order spectrum: amplitude in µm against f / f_rot.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes.
    orders : numpy.ndarray
        Orders [-], e.g. from :func:`rotor_rig.signal.order_spectrum`.
    amp : numpy.ndarray
        Amplitudes [m].
    max_order : float
        Right end of the order axis.
    lines : sequence of (float, float)
        (order, amplitude [m]) pairs to label, e.g. from :func:`rotor_rig.signal.dominant_lines`.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    orders = np.asarray(orders, dtype=float)
    amp = np.asarray(amp, dtype=float)
    ax.plot(orders, 1e6 * amp, color=ORBIT_COLOR, lw=0.8)
    for order, a in lines:
        if order <= max_order:
            ax.annotate(f"{order:.3g}X", (order, 1e6 * a), textcoords="offset points", xytext=(3, 3),
                        fontsize="small")
    ax.set_xlim(0.0, max_order)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("f / f_rot")
    ax.set_ylabel("amplitude [µm]")
    ax.grid(True, lw=0.3)
    return ax


def plot_campbell(path: str | Path, campbell_data: CampbellData, critical: Sequence[dict], *,
                  max_frequency_hz: float | None = None) -> Path:
    """Write a Campbell diagram: mode frequencies against speed, the 1X and 0.5X lines, critical speeds.

    Parameters
    ----------
    path : str or Path
        PNG file to write (parent directories are created).
    campbell_data : CampbellData
        From :func:`rotor_rig.linear.campbell`; each point is marked by its whirl direction.
    critical : sequence of dict
        Critical speeds as from :func:`rotor_rig.linear.critical_speeds` (``speed_rpm``, ``frequency_hz``).
    max_frequency_hz : float, optional
        Top of the frequency axis [Hz]; default the highest mode drawn.

    Notes
    -----
    Roots with a damping ratio of :data:`FADE_DAMPING_RATIO` or more, and critical speeds whose dict carries
    such a ``damping_ratio``, are drawn faded.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = _new_figure((8.0, 5.5))
    ax = fig.add_subplot()
    speed = np.asarray(campbell_data.speed_rpm, dtype=float)
    freq = np.asarray(campbell_data.frequency_hz, dtype=float)
    whirl = np.asarray(campbell_data.whirl)
    damped = np.asarray(campbell_data.damping_ratio, dtype=float) >= FADE_DAMPING_RATIO
    speeds_2d = np.broadcast_to(speed[:, None], freq.shape)
    # Points, not lines: the k-th mode by frequency changes identity where modes cross, and a line joining
    # them would invent a veering that is not there.
    for kind, style in _WHIRL_STYLE.items():
        mask = (whirl == kind) & np.isfinite(freq)
        if mask.any():
            ax.scatter(speeds_2d[mask & ~damped], freq[mask & ~damped], s=10, **style)
            faded = {k: v for k, v in style.items() if k != "label"}
            ax.scatter(speeds_2d[mask & damped], freq[mask & damped], s=10, alpha=0.2, **faded)
    ax.plot(speed, speed / 60.0, "k--", lw=1.0, label="1X")
    ax.plot(speed, 0.5 * speed / 60.0, ":", color="0.4", lw=1.0, label="0.5X (oil whirl)")
    for c in critical:
        zeta = c.get("damping_ratio")
        alpha = 0.3 if zeta is not None and zeta >= FADE_DAMPING_RATIO else 1.0
        ax.plot(c["speed_rpm"], c["frequency_hz"], "o", mfc="none", mec="k", ms=9, alpha=alpha)
        ax.annotate(f"{c['speed_rpm']:.0f} rpm", (c["speed_rpm"], c["frequency_hz"]), alpha=alpha,
                    textcoords="offset points", xytext=(5, -12), fontsize="small")
    top = max_frequency_hz if max_frequency_hz is not None else float(np.nanmax(freq, initial=1.0)) * 1.05
    ax.set_ylim(0.0, top)
    ax.set_xlim(speed.min(), speed.max())
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title("Campbell diagram (linearised oil film); ○ critical speed; "
                 f"faded: ζ ≥ {FADE_DAMPING_RATIO:g}")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper left", fontsize="small")
    fig.savefig(path, dpi=DPI)
    return path


def _last_revs(result: SimulationResult, n_revs: float) -> slice:
    phase = result.phase_rad
    if len(phase) == 0:
        return slice(0, 0)
    start = int(np.searchsorted(phase, phase[-1] - 2 * np.pi * n_revs))
    return slice(start, len(phase))


def _spectrum(result: SimulationResult) -> tuple[np.ndarray, np.ndarray] | None:
    phase = result.phase_rad
    if len(phase) < 2 or phase[-1] - phase[0] < 2 * np.pi:
        return None
    return order_spectrum(result.disk2_x_m, phase, POINTS_PER_REV)


def _draw_spectrum(ax: Axes, result: SimulationResult) -> None:
    spec = _spectrum(result)
    if spec is None:
        ax.text(0.5, 0.5, "less than one revolution recorded", ha="center", transform=ax.transAxes)
        return
    lines = [(d["order"], d["amplitude_m"]) for d in result.summary.get("spectral_lines", [])]
    plot_spectrum(ax, *spec, lines=lines)


def _stator_over_time(result: SimulationResult, n_max: int = 4000
                      ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every ``step``-th sample time of the whole recorded run (at most about ``n_max``), and the rub gap
    and stator (rest) centre in force at each, as the run's fault schedule sets them (a gap closure, an
    offset that moves)."""
    step = max(1, len(result.t_s) // n_max)
    t = result.t_s[::step]
    cfg, faults = result.config, result.faults
    keys = ("rub.clearance", "stator.offset_x", "stator.offset_y")
    base = (cfg.rub.clearance, cfg.stator.offset_x, cfg.stator.offset_y)
    if not any(e.key in keys for e in faults.entries):
        return step, t, *(np.full(len(t), v) for v in base)
    values = np.array([[faults.values_at(cfg, float(ti)).get(k, b) for k, b in zip(keys, base, strict=True)]
                       for ti in t])
    return step, t, values[:, 0], values[:, 1], values[:, 2]


def save_run_figures(result: SimulationResult, out_dir: str | Path) -> list[Path]:
    """Write the standard figures of a run: orbit, Poincaré section, spectrum and an overview.

    Parameters
    ----------
    result : SimulationResult
        The run.
    out_dir : str or Path
        Directory (created if missing).

    Returns
    -------
    list of Path
        ``orbit.png`` (Disk 2, last 50 revolutions, with the stator circle), ``poincare.png``,
        ``spectrum.png`` (Disk-2 x) and ``overview.png`` (the three plus the Disk-2 radius against time).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # The orbit (the last revolutions) is drawn with the gap and stator centre in force at the run's end.
    step, t_gap, gap, cx, cy = _stator_over_time(result)
    delta = float(gap[-1]) if len(gap) else result.config.rub.clearance
    stator = (float(cx[-1]), float(cy[-1])) if len(gap) else (result.config.stator.offset_x,
                                                               result.config.stator.offset_y)
    rpm = result.speed_rpm
    tail = _last_revs(result, ORBIT_REVS)
    x2, y2 = result.disk2_x_m[tail], result.disk2_y_m[tail]
    px, py = result.poincare_x_m, result.poincare_y_m
    paths = []

    fig = _new_figure((5.5, 5.5))
    plot_orbit(fig.add_subplot(), x2, y2, delta, stator).set_title(f"Disk 2 orbit, {rpm:g} rpm")
    paths.append(out / "orbit.png")
    fig.savefig(paths[-1], dpi=DPI)

    fig = _new_figure((5.5, 5.5))
    plot_poincare(fig.add_subplot(), px, py, delta).set_title(f"Disk 2 Poincaré section, {rpm:g} rpm")
    paths.append(out / "poincare.png")
    fig.savefig(paths[-1], dpi=DPI)

    fig = _new_figure((7.0, 4.0))
    ax = fig.add_subplot()
    _draw_spectrum(ax, result)
    ax.set_title(f"Disk 2 x spectrum, {rpm:g} rpm")
    paths.append(out / "spectrum.png")
    fig.savefig(paths[-1], dpi=DPI)

    fig = _new_figure((11.0, 9.0))
    axes = fig.subplots(2, 2)
    plot_orbit(axes[0, 0], x2, y2, delta, stator).set_title("Disk 2 orbit")
    plot_poincare(axes[0, 1], px, py, delta).set_title("Poincaré section")
    _draw_spectrum(axes[1, 0], result)
    axes[1, 0].set_title("spectrum of Disk 2 x")
    ax = axes[1, 1]
    t = t_gap
    r = np.hypot(result.disk2_x_m[::step] - cx, result.disk2_y_m[::step] - cy)
    scale, unit = _length_scale(max(float(r.max(initial=0.0)), float(gap.max(initial=delta))))
    offset = bool(np.any(cx != 0.0) or np.any(cy != 0.0))
    what = "Disk 2 distance from the stator centre" if offset else "Disk 2 radius"
    ax.plot(t, scale * r, color=ORBIT_COLOR, lw=0.7, label=what)
    ax.plot(t, scale * gap, color=STATOR_COLOR, lw=1.0, label="stator δ")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"{'distance' if offset else 'radius'} [{unit}]")
    ax.grid(True, lw=0.3)
    ax.legend(loc="lower right", fontsize="small")
    s = result.summary
    ax.set_title(f"contact {100 * s['contact_fraction']:.1f} % of the time")
    fig.suptitle(f"{rpm:g} rpm, {s['duration_s']:g} s after {s['transient_revs']:g} transient revolutions")
    paths.append(out / "overview.png")
    fig.savefig(paths[-1], dpi=DPI)
    return paths
