"""The monitor's detectors: one module per detector, each `update(revolution) -> list[Event]` over the good
revolutions of one X/Y plane (`base.PlaneRevolution`), with its own latches and history.

* :mod:`.subharmonic`: fractional lines (``subharmonic``) and oil whirl (``oil_whirl``), per spectrum window;
* :mod:`.rub`: the rub indicator (``rub``);
* :mod:`.levels`: alert / danger levels (``alert``, ``danger``);
* :mod:`.resonance`: 1X resonances on speed sweeps (``resonance``);
* :mod:`.chaos`: chaotic motion at steady speed (``chaos``);

and, over every plane at once (`rotor_rig.diagnostics.machine.MachineRevolution`), the machine detectors:

* :mod:`.unbalance`: a 1X step at every probe (``unbalance_change``);
* :mod:`.preload`: a journal centerline shift with 2X rise or orbit flattening (``preload``);
* :mod:`.crack`: a crack's 2X on a run-up or its growth at constant speed (``crack``).
"""

from .base import Detector, MachineDetector, PlaneRevolution, latch_events
from .chaos import ChaosDetector
from .crack import CrackDetector
from .levels import LevelsDetector
from .preload import PreloadDetector
from .resonance import ResonanceDetector
from .rub import RubDetector
from .subharmonic import SubharmonicDetector
from .unbalance import UnbalanceChangeDetector

__all__ = ["ChaosDetector", "CrackDetector", "Detector", "LevelsDetector", "MachineDetector",
           "PlaneRevolution", "PreloadDetector", "ResonanceDetector", "RubDetector", "SubharmonicDetector",
           "UnbalanceChangeDetector", "latch_events"]
