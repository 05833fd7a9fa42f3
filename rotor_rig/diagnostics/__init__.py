"""ROS-free condition monitoring: what a monitoring system computes from probe blocks, keyphasor pulses and
speed, and never from the simulator's ground truth. `Monitor` is the streaming engine; detectors report.

One idea per module:

* :mod:`.monitor`: `Monitor`, the engine: buffering, revolutions (`rotor_rig.signal.revolutions`), per-probe
  fits, plane orbits, spectrum windows, sensor faults and the severity table; it feeds the detectors;
* :mod:`.detectors`: one module per detector, `update(revolution) -> list[Event]` (subharmonic and oil whirl,
  rub, alert / danger levels, resonance, chaos);
* :mod:`.order_tracking`: per revolution 1X / 2X amplitude and phase lag, peak-to-peak, DC, centerline;
* :mod:`.spectra`: full (forward / reverse) spectrum of an X/Y pair and the non-harmonic line finder;
* :mod:`.window`: a plane's spectrum window over its last revolutions and what its lines show;
* :mod:`.subharmonic`: fractional lines n/m X and oil whirl;
* :mod:`.resonance`: critical speed, phase change and amplification factor on a speed sweep;
* :mod:`.rub`: the rub indicator's signatures and score;
* :mod:`.levels`: alert / danger levels (ISO 20816-2, API 670);
* :mod:`.sensor_faults`: block gaps, bad samples, lost keyphasor, low speed;
* :mod:`.events`: `Features`, `Event` and the alarm `Latch`;
"""

from .events import CONDITIONS, Event, Features, Latch, PlaneFeatures, ProbeFeatures
from .levels import Levels, default_levels
from .monitor import Monitor, MonitorConfig
from .order_tracking import RevolutionFit, centerline, fit_revolution, revolution_phase
from .resonance import Resonance, find_resonance
from .rub import RubSettings
from .spectra import Line, find_lines, orbit_xy, pair_full_spectrum
from .subharmonic import Fractional, WhirlTracker, fractional_lines, whirl_candidate

__all__ = [
    "CONDITIONS",
    "Event",
    "Features",
    "Fractional",
    "Latch",
    "Levels",
    "Line",
    "Monitor",
    "MonitorConfig",
    "PlaneFeatures",
    "ProbeFeatures",
    "Resonance",
    "RevolutionFit",
    "RubSettings",
    "WhirlTracker",
    "centerline",
    "default_levels",
    "find_lines",
    "find_resonance",
    "fit_revolution",
    "fractional_lines",
    "orbit_xy",
    "pair_full_spectrum",
    "revolution_phase",
    "whirl_candidate",
]
