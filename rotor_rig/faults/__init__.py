"""Machine faults beyond the paper (MODEL.md §16): which keys may change during a run, and schedules."""

from .keys import BUILD_TIME_KEYS, RUNTIME_FAULT_KEYS, check_schedulable
from .schedule import FaultEntry, FaultSchedule, parse_entry, parse_faults

__all__ = ["BUILD_TIME_KEYS", "RUNTIME_FAULT_KEYS", "FaultEntry", "FaultSchedule", "check_schedulable",
           "parse_entry", "parse_faults"]
