"""Matching rules on one run of a sweep: motion family, rub kind, spectral lines (thresholds here)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..signal.spectrum import dominant_lines
from ..sweeps import PointResult

PRIMARY = "up"
"""The direction point and region claims are judged on (the paper most likely swept upwards)."""
N_LINES = 8
LINE_MIN_REL = 0.05
LINE_TOL = 0.03  # orders: about two bins of the 64-revolution spectrum (resolution 1/64)
REGION_FRACTION = 0.9
MAJORITY = 0.5
CRITICAL_TOL = 0.05
CRITICAL_RPM = 3420.0

# ----------------------------------------------------------------------------------------------------------
# Rules on one run


def lines_of(p: PointResult) -> list[tuple[float, float]]:
    """The present spectral lines of a run: (order, amplitude [m]), strongest first (module rules)."""
    if p.diverged or not len(p.amplitude):
        return []
    return dominant_lines(p.orders, p.amplitude, n=N_LINES, min_rel=LINE_MIN_REL)


def _line(lines: Sequence[tuple[float, float]], order: float) -> float | None:
    """Amplitude of the present line nearest ``order`` within :data:`LINE_TOL`, else None."""
    near = [a for o, a in lines if abs(o - order) <= LINE_TOL]
    return max(near) if near else None


def _is_integer_order(order: float) -> bool:
    return round(order) >= 1 and abs(order - round(order)) <= LINE_TOL


_MOTIONS = {
    "period-1": ("P1", lambda m: m == "period-1"),
    "period-2": ("P2", lambda m: m == "period-2"),
    "period-5": ("period-5", lambda m: m == "period-5"),
    "periodic": ("periodic (any period-n)", lambda m: m.startswith("period-")),
    "quasi-periodic": ("QP", lambda m: m == "quasi-periodic"),
    "chaotic": ("chaos", lambda m: m == "chaotic"),
    "aperiodic": ("QP or chaos", lambda m: m in ("quasi-periodic", "chaotic")),
    "not period-1": ("not P1 (period ≥ 2, QP or chaos)",
                     lambda m: m != "period-1" and m != "diverged"),
}
_RUBS = {
    "none": ("no rub", lambda c: c.get("rub") is False),
    "any": ("rub", lambda c: bool(c.get("rub"))),
    "local": ("local rub", lambda c: c.get("rub_kind") == "local"),
    "full annular": ("full annular rub", lambda c: c.get("rub_kind") == "full annular"),
    "light": ("no or local rub", lambda c: c.get("rub_kind") in ("none", "local")),
}


@dataclass(frozen=True)
class Rule:
    """One checkable property of a single run.

    Attributes
    ----------
    what : {"motion", "rub", "lines", "any_line", "integer_only", "strongest", "louder", "subsynchronous",
            "other_fractional"}
    arg : tuple
        The motion family or rub kind (one string), or the orders the line rules refer to.
    """

    what: str
    arg: tuple = ()

    def text(self) -> str:
        """The rule in words (README)."""
        a = self.arg
        orders = ", ".join(f"{o:g}X" for o in a) if a and not isinstance(a[0], str) else ""
        return {
            "motion": lambda: _MOTIONS[a[0]][0],
            "rub": lambda: _RUBS[a[0]][0],
            "lines": lambda: f"lines {orders}",
            "any_line": lambda: f"a line at {' or '.join(f'{o:g}X' for o in a)}",
            "integer_only": lambda: "1X only (no line off the integer orders)",
            "strongest": lambda: f"{a[0]:g}X strongest",
            "louder": lambda: f"{a[0]:g}X above {a[1]:g}X",
            "subsynchronous": lambda: "a sub-synchronous line (< 1X)",
            "other_fractional": lambda: f"another fractional line (not {orders})",
        }[self.what]()

    def failure(self, p: PointResult) -> str | None:
        """None when ``p`` satisfies the rule, else a short reason."""
        c = p.classification
        motion = str(c.get("motion"))
        if self.what == "motion":
            ok = _MOTIONS[self.arg[0]][1](motion)
            return None if ok else f"{motion} (paper: {_MOTIONS[self.arg[0]][0]})"
        if self.what == "rub":
            ok = _RUBS[self.arg[0]][1](c)
            ours = "no rub" if not c.get("rub") else f"{c.get('rub_kind')} rub"
            return None if ok else f"{ours} (paper: {_RUBS[self.arg[0]][0]})"
        lines = lines_of(p)
        if self.what == "lines":
            missing = [o for o in self.arg if _line(lines, o) is None]
            return None if not missing else "no " + ", ".join(f"{o:g}X" for o in missing) + " line"
        if self.what == "any_line":
            ok = any(_line(lines, o) is not None for o in self.arg)
            return None if ok else f"no line at {' or '.join(f'{o:g}X' for o in self.arg)}"
        if self.what == "integer_only":
            off = [o for o, _ in lines if not _is_integer_order(o)]
            return None if not off else "lines off the integer orders: " + ", ".join(f"{o:.2f}X" for o in off)
        if self.what == "strongest":
            ok = bool(lines) and abs(lines[0][0] - self.arg[0]) <= LINE_TOL
            return None if ok else f"strongest line {lines[0][0]:.2f}X" if lines else "no lines"
        if self.what == "louder":
            a, b = _line(lines, self.arg[0]), _line(lines, self.arg[1])
            ok = a is not None and (b is None or a > b)
            return None if ok else f"{self.arg[0]:g}X not above {self.arg[1]:g}X"
        if self.what == "subsynchronous":
            ok = any(LINE_TOL < o < 1.0 - LINE_TOL for o, _ in lines)
            return None if ok else "no sub-synchronous line"
        if self.what == "other_fractional":
            ok = any(not _is_integer_order(o) and all(abs(o - x) > LINE_TOL for x in self.arg)
                     for o, _ in lines)
            return None if ok else "no further fractional line"
        raise ValueError(f"unknown rule {self.what!r}")


def motion(family: str) -> Rule:
    """Rule: the motion class is ``family`` (a key of the motion table, e.g. "period-2", "aperiodic")."""
    return Rule("motion", (family,))


def rub(kind: str) -> Rule:
    """Rule: the rub is ``kind`` ("none", "any", "local", "full annular" or "light")."""
    return Rule("rub", (kind,))


def lines(*orders: float) -> Rule:
    """Rule: lines at every one of ``orders`` are present."""
    return Rule("lines", tuple(orders))
