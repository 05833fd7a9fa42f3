"""The monitor's detectors: one module per detector, each `update(revolution) -> list[Event]` over the good
revolutions of one X/Y plane (`base.PlaneRevolution`), with its own latches and history.

* :mod:`.subharmonic`: fractional lines (``subharmonic``) and oil whirl (``oil_whirl``), per spectrum window;
* :mod:`.rub`: the rub indicator (``rub``);
* :mod:`.levels`: alert / danger levels (``alert``, ``danger``);
* :mod:`.resonance`: 1X resonances on speed sweeps (``resonance``);
* :mod:`.chaos`: chaotic motion at steady speed (``chaos``).
"""

from .base import Detector, PlaneRevolution, latch_events
from .chaos import ChaosDetector
from .levels import LevelsDetector
from .resonance import ResonanceDetector
from .rub import RubDetector
from .subharmonic import SubharmonicDetector

__all__ = ["ChaosDetector", "Detector", "LevelsDetector", "PlaneRevolution", "ResonanceDetector",
           "RubDetector", "SubharmonicDetector", "latch_events"]
