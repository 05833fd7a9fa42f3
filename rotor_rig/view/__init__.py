"""Rerun views of the rig, ROS-free: what a vibration engineer looks at, from library objects.

One idea per module:

* :mod:`.layout`: probe planes (X/Y pairs), their clearances, the unit conversion to micrometres;
* :mod:`.decimate`: min/max envelope of a waveform per display bin;
* :mod:`.revolutions`: streaming per-revolution fits (1X vectors, DC, phase-resampled orbit);
* :mod:`.cascade`: full order spectra of revolution windows, binned by speed;
* :mod:`.blueprint`: the Rerun blueprint (timebase, orbits, Bode, cascade, centerline, events, speed/RTF);
* :mod:`.logger`: `RigViewLogger`, which turns blocks, keyphasor instants, speeds, stats and events into Rerun
  columns; the live viewer node and the offline converter (``rotor-rig view``) both feed it;
* :mod:`.feed`: one rig message, as a library object, handed to the logger (the feed those two share);
* :mod:`.recording`: `convert_recording`, a recorded bag streamed into the logger and written as ``.rrd``.

Timelines: ``sim_time`` (duration, the data's clock), ``revolution`` (sequence, 0 opens at the first
keyphasor pulse) and, on the per-revolution rows, ``speed_rpm`` (sequence, whole rpm: select it to read the
Bode plots against speed).
"""

from .blueprint import make_blueprint
from .decimate import minmax_envelope
from .layout import Plane, ViewLayout
from .logger import RigViewLogger, ViewSettings
from .revolutions import Revolution, RevolutionTracker

__all__ = ["Plane", "Revolution", "RevolutionTracker", "RigViewLogger", "ViewLayout", "ViewSettings",
           "make_blueprint", "minmax_envelope"]
