"""The Rerun blueprint of the rig: the screens a vibration engineer reads a run from.

Tabs:

* **Rig**: the orbit of each plane (unfiltered blue, 1X-filtered orange, keyphasor dots, clearance circle) at
  the revolution under the time cursor; the timebase of each plane's X and Y probe over the last
  ``timebase_s`` before the cursor; speed, real-time factor and the diagnostics events;
* **Bode**: per plane the 1X amplitude (µm pp) and phase lag (deg) of both probes (against time; select the
  ``speed_rpm`` timeline to read them against speed);
* **Cascade**: per plane the cascade image (rows: speed bins, over the speeds seen, as its dimension names
  say; columns: orders from −max to +max, backward whirl left of the middle; turbo colours, gamma 0.5 so
  weak lines show) and the full spectrum of the latest window;
* **Centerline**: per plane the mean shaft position of every revolution up to the cursor, inside the
  clearance circle, and its x and y against time.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

__all__ = ["make_blueprint"]


def make_blueprint(planes: Sequence[str], probes: dict[str, Sequence[str]] | None = None,
                   timebase_s: float = 0.1) -> rrb.Blueprint:
    """The blueprint for the planes (``["brg1", "brg2", "disk1", "disk2"]``); ``probes`` (plane -> its two
    channel names) only names the views."""
    probes = probes or {}
    cursor = rrb.TimeRangeBoundary.cursor_relative
    recent = rrb.VisibleTimeRange("sim_time", start=cursor(seconds=-timebase_s), end=cursor())
    history = rrb.VisibleTimeRange("sim_time", start=rrb.TimeRangeBoundary.infinite(),
                                   end=rrb.TimeRangeBoundary.cursor_relative())

    def label(p: str) -> str:
        return f"{p} ({', '.join(probes[p])})" if p in probes else p

    orbits = rrb.Grid(*[rrb.Spatial2DView(origin=f"orbit/{p}", name=f"orbit {p} (µm)") for p in planes],
                      name="orbits")
    timebase = rrb.Vertical(*[rrb.TimeSeriesView(origin=f"timebase/{p}", name=f"timebase {label(p)} (µm)",
                                                 time_ranges=recent) for p in planes], name="timebase")
    status = rrb.Vertical(
        rrb.TimeSeriesView(origin="speed", name="speed (rpm)"),
        rrb.TimeSeriesView(origin="stats", name="real-time factor"),
        rrb.TextLogView(origin="events", name="diagnostics events"),
        name="speed and events")
    rig = rrb.Horizontal(orbits, timebase, status, column_shares=[2, 2, 1.4], name="Rig")
    bode = rrb.Grid(*[v for p in planes for v in (
        rrb.TimeSeriesView(origin=f"bode/{p}/amplitude", name=f"Bode {p}: 1X amplitude (µm pp)"),
        rrb.TimeSeriesView(origin=f"bode/{p}/phase", name=f"Bode {p}: 1X phase lag (deg)"))],
        grid_columns=2, name="Bode")
    cascade = rrb.Grid(*[v for p in planes for v in (
        rrb.TensorView(origin=f"cascade/{p}", name=f"cascade {p}: speed (rows) × order (µm)", view_fit="Fill",
                       scalar_mapping=rrb.TensorScalarMapping(colormap="Turbo", gamma=0.5)),
        rrb.BarChartView(origin=f"spectrum/{p}", name=f"full spectrum {p} (µm, order)"))],
        grid_columns=2, name="Cascade")
    centerline = rrb.Grid(*[v for p in planes for v in (
        rrb.Spatial2DView(origin=f"centerline/{p}", contents=[f"centerline/{p}/position",
                                                              f"centerline/{p}/clearance"],
                          name=f"centerline {p} (µm)", time_ranges=history),
        rrb.TimeSeriesView(origin=f"centerline/{p}/xy", name=f"centerline {p} x, y (µm)"))],
        grid_columns=2, name="Centerline")
    return rrb.Blueprint(rrb.Tabs(rig, bode, cascade, centerline, active_tab=0),
                         rrb.TimePanel(state="collapsed"), collapse_panels=True)
