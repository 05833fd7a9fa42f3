"""Signal processing on recorded rotor responses: pure array functions, no model, no I/O (MODEL.md §12):
spectra of probe signals (`spectrum`) and the one revolution slicer of a sample stream (`revolutions`)."""

from .revolutions import (
    RevolutionSamples,
    RevolutionSpan,
    SampleBuffer,
    cut_revolution,
    first_sample_at_or_after,
    revolution_phase,
)
from .spectrum import dominant_lines, full_spectrum, order_spectrum, resample_by_phase

__all__ = ["RevolutionSamples", "RevolutionSpan", "SampleBuffer", "cut_revolution", "dominant_lines",
           "first_sample_at_or_after", "full_spectrum", "order_spectrum", "resample_by_phase",
           "revolution_phase"]
