"""Signal processing on recorded rotor responses: pure array functions, no model, no I/O (MODEL.md §12)."""

from .spectrum import dominant_lines, full_spectrum, order_spectrum, resample_by_phase

__all__ = ["dominant_lines", "full_spectrum", "order_spectrum", "resample_by_phase"]
