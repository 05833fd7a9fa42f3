"""Reproduction of the paper's headline results (MODEL.md §13), claim by claim, with objective matching rules.

:func:`reproduce` runs the paper's four bifurcation studies (speed 1000–8000 rpm; eccentricity, rub gap and
rub stiffness at 5200 rpm; continuation in both directions), draws each bifurcation diagram and the state plot
(orbit with the stator, Poincaré section, spectrum) at every value the paper shows, saves the sweep data and
writes ``README.md``: a table of each §13 claim beside our classification, marked **reproduced** or
**differs** with the reason.

Matching rules (all thresholds are module constants, stated in the README):

* A *point* claim (one parameter value) is judged on the run of the primary direction (:data:`PRIMARY`,
  increasing parameter) at that value. Every rule of the claim must hold:

  - motion: "P1" is our ``period-1``, "P2" ``period-2``, "period-5" ``period-5``, "periodic" any
    ``period-n``, "QP" ``quasi-periodic``, "chaos" ``chaotic``, "aperiodic" either of the last two;
  - rub: "no rub" is rub False; "slight local" / "local" rub is our ``local`` (in contact less than half the
    time); "full (whole-cycle)" rub is ``full annular``; "rub" alone is rub True of any kind; "light rub" is
    none or local;
  - lines: a line "nX" is present when one of the :data:`N_LINES` strongest spectral peaks of Disk-2 x at
    least :data:`LINE_MIN_REL` of the strongest lies within :data:`LINE_TOL` of order n; "1X only" means no
    present line off the integer orders (a period-1 motion has harmonics 2X, 3X by definition, and the
    nonlinear film makes them visible, so they are allowed).

* A *region* claim ("1000–3400 rpm: P1") holds when at least :data:`REGION_FRACTION` of the values of the
  primary direction inside the region satisfy its point rules; "mostly" claims need more than half; claims
  of switching or of a route additionally need at least one value of the named class.

* Two claims are about a location: the first critical speed (the speed of the largest Disk-2 radius on the
  increasing sweep, within :data:`CRITICAL_TOL` of 3420 rpm) and the period doubling at k_r = 9e6 (the first
  ``period-2`` value of the increasing sweep within one paper step, 1e6, of it).

The classifier (:mod:`rotor_rig.classify`) is used as it is; nothing here adjusts it per row.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import __version__
from .config import RigConfig, config_to_dict, config_to_toml, load_config
from .signal.spectrum import dominant_lines
from .sweep_runner import run_sweep
from .sweeps import PointResult, SweepResult, SweepSpec, values_of

__all__ = [
    "CLAIMS",
    "STUDIES",
    "Claim",
    "Reproduction",
    "ReproductionSettings",
    "Study",
    "Verdict",
    "evaluate",
    "reproduce",
    "write_readme",
]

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
# The studies


@dataclass(frozen=True)
class Study:
    """One of the paper's bifurcation studies.

    Attributes
    ----------
    kind : str
        Sweep kind (:data:`rotor_rig.sweeps.SWEEP_KINDS`).
    title : str
        Heading used in the README.
    figure : str
        The paper's figure of the bifurcation diagram.
    start, stop, step : float
        The paper's range and step, in the sweep unit (rpm, m, m, N/m^1.5).
    quick_step : float
        Coarse step of ``--quick``.
    show : tuple of float
        Values the paper shows state plots for; always added to the swept values.
    speed_rpm : float
        Run speed of the non-speed studies.
    """

    kind: str
    title: str
    figure: str
    start: float
    stop: float
    step: float
    quick_step: float
    show: tuple[float, ...]
    speed_rpm: float = 5200.0


STUDIES: tuple[Study, ...] = (
    Study("speed", "Speed sweep", "Fig. 6", 1000.0, 8000.0, 20.0, 100.0,
          (2000.0, 3420.0, 4540.0, 5200.0, 6000.0, 7900.0)),
    Study("eccentricity", "Eccentricity sweep at 5200 rpm", "Fig. 13", 0.5e-3, 1.5e-3, 0.005e-3, 0.025e-3,
          (0.7e-3, 0.795e-3, 0.8e-3, 0.875e-3, 1.09e-3)),
    Study("gap", "Rub-gap sweep at 5200 rpm", "Fig. 18", 0.6e-3, 1.5e-3, 0.005e-3, 0.025e-3,
          (0.67e-3, 0.73e-3, 0.87e-3, 0.96e-3, 1.0e-3, 1.2e-3)),
    Study("stiffness", "Rub-stiffness sweep at 5200 rpm", "Fig. 25", 1e6, 2e8, 1e6, 5e6,
          (8e6, 1.5e7, 2.3e7, 1.4e8, 1.6e8)),
)
_STUDY = {s.kind: s for s in STUDIES}


def format_value(kind: str, value: float) -> str:
    """A parameter value as the paper writes it: ``5200 rpm``, ``e = 0.875 mm``, ``k_r = 1.5e7``."""
    if kind == "speed":
        return f"{value:.0f} rpm"
    if kind in ("eccentricity", "gap"):
        sym = "e" if kind == "eccentricity" else "δ"
        return f"{sym} = {value * 1e3:.4g} mm"
    mant, exp = f"{value:.2e}".split("e")
    return f"k_r = {float(mant):g}e{int(exp)}"


def _file_tag(kind: str, value: float) -> str:
    if kind == "speed":
        return f"{value:.0f}rpm"
    if kind in ("eccentricity", "gap"):
        return f"{value * 1e3:.4g}mm"
    return f"{value:.3g}".replace("+", "")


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


# ----------------------------------------------------------------------------------------------------------
# Claims


@dataclass(frozen=True)
class Claim:
    """One row of the §13 table turned into a test.

    Attributes
    ----------
    study : str
        Sweep kind the claim is judged on.
    setting : str
        The value or region, as in the paper (with its figure).
    paper : str
        The paper's claim (MODEL.md §13).
    form : {"point", "region", "critical", "onset"}
    value : float
        The value of a point claim, or the expected location of a "critical"/"onset" claim.
    region : tuple of float
        (lo, hi) of a region claim, inclusive.
    rules : tuple of Rule
        What each judged run must satisfy.
    majority : bool
        Region claim holds with more than half (instead of :data:`REGION_FRACTION`) of the values.
    needs_one : tuple of Rule
        Region claims: each of these must hold for at least one value of the region (switching, a route).
    tol : float
        Location tolerance of "onset" claims (sweep unit).
    """

    study: str
    setting: str
    paper: str
    form: str = "point"
    value: float = math.nan
    region: tuple[float, float] = (math.nan, math.nan)
    rules: tuple[Rule, ...] = ()
    majority: bool = False
    needs_one: tuple[Rule, ...] = ()
    tol: float = 0.0

    def criterion(self) -> str:
        """The matching rule in words (README)."""
        each = "; ".join(r.text() for r in self.rules)
        if self.form == "point":
            return each
        if self.form == "critical":
            return f"largest Disk-2 radius within ±{100 * CRITICAL_TOL:g} % of {self.value:g} rpm"
        if self.form == "onset":
            return f"first period-2 value within ±{self.tol:g} of {self.value:g}"
        share = f"> {100 * MAJORITY:g} %" if self.majority else f"≥ {100 * REGION_FRACTION:g} %"
        text = f"{share} of values: {each}"
        if self.needs_one:
            text += "; at least one value " + " and one ".join(r.text() for r in self.needs_one)
        return text


_S, _E, _G, _K = "speed", "eccentricity", "gap", "stiffness"
_NO_SUB = Rule("integer_only")

CLAIMS: tuple[Claim, ...] = (
    # Speed sweep (Figs. 6-12)
    Claim(_S, "first critical", "1st bending critical 3420 rpm; jump there", "critical", CRITICAL_RPM),
    Claim(_S, "1000–3400 rpm (Fig. 6)", "P1 (straight line)", "region", region=(1000.0, 3400.0),
          rules=(motion("period-1"),)),
    Claim(_S, "region I, 3420–5000 rpm (Fig. 6)", "paroxysmal chaos: switching chaos/periodic, mostly chaos",
          "region", region=(3420.0, 5000.0), rules=(motion("chaotic"),), majority=True,
          needs_one=(motion("periodic"),)),
    Claim(_S, "region II, 5020–6920 rpm (Fig. 6)", "periodic, little/light rub", "region",
          region=(5020.0, 6920.0), rules=(motion("periodic"), rub("light"))),
    Claim(_S, "region III, 6940–8000 rpm (Fig. 6)", "aperiodic", "region", region=(6940.0, 8000.0),
          rules=(motion("aperiodic"),)),
    Claim(_S, "2000 rpm (Fig. 7)", "orbit inside the boundary, no rub; 1 Poincaré point; only 1X → P1",
          value=2000.0, rules=(motion("period-1"), rub("none"), _NO_SUB)),
    Claim(_S, "3420 rpm (Fig. 8)", "orbit touches the boundary: slight local rub; still P1 (1 point, 1X)",
          value=3420.0, rules=(motion("period-1"), rub("local"), _NO_SUB)),
    Claim(_S, "4540 rpm (Fig. 9)", "chaotic orbit; scattered Poincaré points; 1X dominant plus new 0.5X",
          value=4540.0, rules=(motion("chaotic"), Rule("strongest", (1.0,)), lines(0.5))),
    Claim(_S, "5200 rpm (Fig. 10)", "two ellipses, slight local rub; 2 Poincaré points; 0.5X + 1X → P2",
          value=5200.0, rules=(motion("period-2"), rub("local"), lines(0.5, 1.0))),
    Claim(_S, "6000 rpm (Fig. 11)", "single ellipse inside the boundary (no rub); 1 point; 1X → P1",
          value=6000.0, rules=(motion("period-1"), rub("none"), _NO_SUB)),
    Claim(_S, "7900 rpm (Fig. 12)", "many elliptical tracks inside the boundary (no rub); scattered points; "
          "1X + low-frequency components → chaos (oil whirl)", value=7900.0,
          rules=(motion("chaotic"), rub("none"), lines(1.0), Rule("subsynchronous"))),
    # Eccentricity sweep at 5200 rpm (Figs. 13-17)
    Claim(_E, "0.5–0.79 mm (Fig. 13)", "P1, no rub", "region", region=(0.5e-3, 0.79e-3),
          rules=(motion("period-1"), rub("none"))),
    Claim(_E, "e = 0.795 mm (Fig. 13)", "period doubling → P2 (short)", value=0.795e-3,
          rules=(motion("period-2"),)),
    Claim(_E, "0.875–1.5 mm (Fig. 13)", "wide chaotic region, switching chaos ↔ QP", "region",
          region=(0.875e-3, 1.5e-3), rules=(motion("aperiodic"),),
          needs_one=(motion("chaotic"), motion("quasi-periodic"))),
    Claim(_E, "e = 0.7 mm (Fig. 14)", "P1, no rub, 1X only", value=0.7e-3,
          rules=(motion("period-1"), rub("none"), _NO_SUB)),
    Claim(_E, "e = 0.8 mm (Fig. 15)", "P2: two ellipses, 2 points, 0.5X + 1X, slight local rub", value=0.8e-3,
          rules=(motion("period-2"), rub("local"), lines(0.5, 1.0))),
    Claim(_E, "e = 0.875 mm (Fig. 16)", "QP: Poincaré = two closed rings; 0.5X, 1X and other fractional "
          "lines; local rub", value=0.875e-3,
          rules=(motion("quasi-periodic"), rub("local"), lines(0.5, 1.0), Rule("other_fractional", (0.5,)))),
    Claim(_E, "e = 1.09 mm (Fig. 17)", "chaos: many scattered points; 1X, 0.4X, 0.6X …; local rub",
          value=1.09e-3, rules=(motion("chaotic"), rub("local"), lines(1.0, 0.4, 0.6))),
    # Rub-gap sweep at 5200 rpm (Figs. 18-24)
    Claim(_G, "region I, 0.715–0.775 mm (Fig. 18)", "period-5, then chaos through multi-period bifurcations",
          "region", region=(0.715e-3, 0.775e-3), rules=(motion("not period-1"),),
          needs_one=(motion("period-5"),)),
    Claim(_G, "region II, 0.93–0.98 mm (Fig. 18)", "P1, no rub (optimal)", "region",
          region=(0.93e-3, 0.98e-3), rules=(motion("period-1"), rub("none"))),
    Claim(_G, "region III, 0.98–1.5 mm (Fig. 18, text)", "P1, no rub", "region", region=(0.98e-3, 1.5e-3),
          rules=(motion("period-1"), rub("none"))),
    Claim(_G, "0.98–1.005 mm (conclusion)", "rub in 0.98–1.005 mm", "region", region=(0.98e-3, 1.005e-3),
          rules=(rub("any"),)),
    Claim(_G, "δ = 0.67 mm (Fig. 19)", "chaos with rub; 0.2X, 0.4X, 0.8X lines", value=0.67e-3,
          rules=(motion("chaotic"), rub("any"), lines(0.2, 0.4, 0.8))),
    Claim(_G, "δ = 0.73 mm (Fig. 20)", "period-5 with rub (0.2X family)", value=0.73e-3,
          rules=(motion("period-5"), rub("any"), Rule("any_line", (0.2, 0.4, 0.6, 0.8)))),
    Claim(_G, "δ = 0.87 mm (Fig. 21)", "chaos with rub; the 0.2X share grows", value=0.87e-3,
          rules=(motion("chaotic"), rub("any"), lines(0.2))),
    Claim(_G, "δ = 0.96 mm (Fig. 22)", "P1, no rub", value=0.96e-3, rules=(motion("period-1"), rub("none"))),
    Claim(_G, "δ = 1.00 mm (Fig. 23)", "chaos with rub; the 0.2X amplitude exceeds 1X", value=1.0e-3,
          rules=(motion("chaotic"), rub("any"), Rule("louder", (0.2, 1.0)))),
    Claim(_G, "δ = 1.2 mm (Fig. 24)", "stable P1, no rub", value=1.2e-3,
          rules=(motion("period-1"), rub("none"))),
    # Rub-stiffness sweep at 5200 rpm (Figs. 25-30)
    Claim(_K, "region I, 1e6–2.2e7 (Fig. 25)", "periodic", "region", region=(1e6, 2.2e7),
          rules=(motion("periodic"),)),
    Claim(_K, "k_r = 9e6 (Fig. 25)", "period doubling at 9e6", "onset", 9e6, tol=1e6),
    Claim(_K, "region II, 2.3e7–3.5e7 (Fig. 25)",
          "Neimark–Sacker (\"Hopf\") at 2.3e7, chaos via the P2 route", "region",
          region=(2.3e7, 3.5e7), rules=(motion("aperiodic"),)),
    Claim(_K, "region III, 3.6e7–1.45e8 (Fig. 25)", "P1, stable", "region", region=(3.6e7, 1.45e8),
          rules=(motion("period-1"),)),
    Claim(_K, "region IV, 1.46e8–2e8 (Fig. 25)", "QP/chaos, rubbing", "region", region=(1.46e8, 2e8),
          rules=(motion("aperiodic"), rub("any"))),
    Claim(_K, "k_r = 8e6 (Fig. 26)", "P1, slight rub", value=8e6, rules=(motion("period-1"), rub("local"))),
    Claim(_K, "k_r = 1.5e7 (Fig. 27)", "P2, local rub, 0.5X", value=1.5e7,
          rules=(motion("period-2"), rub("local"), lines(0.5))),
    Claim(_K, "k_r = 2.3e7 (Fig. 28)",
          "chaos: loop-like band of aperiodic orbits, scattered points, new 0.8X", value=2.3e7,
          rules=(motion("chaotic"), lines(0.8))),
    Claim(_K, "k_r = 1.4e8 (Fig. 29)", "P1 with full (whole-cycle) rub", value=1.4e8,
          rules=(motion("period-1"), rub("full annular"))),
    Claim(_K, "k_r = 1.6e8 (Fig. 30)", "QP: dense petal orbit beyond the boundary, full rub; oval ring of "
          "Poincaré points; new 2.5X", value=1.6e8,
          rules=(motion("quasi-periodic"), rub("full annular"), lines(2.5))),
)


# ----------------------------------------------------------------------------------------------------------
# Judging


@dataclass(frozen=True)
class Verdict:
    """A claim judged on our results.

    Attributes
    ----------
    claim : Claim
    reproduced : bool
    ours : str
        What we found, in the claim's terms.
    reason : str
        Why it differs ("" when reproduced); with the other direction's outcome where that one matches.
    figure : str or None
        Figure file, relative to the output directory.
    """

    claim: Claim
    reproduced: bool
    ours: str
    reason: str
    figure: str | None


def _in_region(points: Sequence[PointResult], lo: float, hi: float) -> list[PointResult]:
    eps = 1e-9 * max(abs(lo), abs(hi))  # float noise of start + k·step
    return [p for p in points if lo - eps <= p.value <= hi + eps]


def _nearest(points: Sequence[PointResult], value: float) -> PointResult | None:
    return min(points, key=lambda p: abs(p.value - value)) if points else None


def describe_run(p: PointResult) -> str:
    """One run in words: class, rub (contact share), largest radius and present lines."""
    c = p.classification
    if p.diverged:
        return "diverged"
    rub_text = "no rub" if not c.get("rub") else f"{c.get('rub_kind')} rub ({100 * p.contact_fraction:.0f} %)"
    ls = ", ".join(f"{o:.2f}X" for o, _ in lines_of(p)[:5])
    return f"{c['motion']}, {rub_text}, r_max {1e3 * p.max_radius_m:.3f} mm; lines {ls or '—'}"


def _point_failures(claim: Claim, p: PointResult | None) -> list[str]:
    if p is None:
        return ["no run at this value"]
    return [f for r in claim.rules if (f := r.failure(p)) is not None]


def _region_outcome(claim: Claim, pts: Sequence[PointResult]) -> tuple[bool, str, float]:
    """(holds, summary, fraction) of a region claim on one direction's runs."""
    if not pts:
        return False, "no values in the region", 0.0
    ok = [not _point_failures(claim, p) for p in pts]
    frac = sum(ok) / len(pts)
    need = frac > MAJORITY if claim.majority else frac >= REGION_FRACTION
    missing = [r.text() for r in claim.needs_one if all(r.failure(p) is not None for p in pts)]
    counts: dict[str, int] = {}
    for p in pts:
        counts[p.classification["motion"]] = counts.get(p.classification["motion"], 0) + 1
    n_rub = sum(bool(p.classification.get("rub")) for p in pts)
    classes = ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
    summary = f"{classes} of {len(pts)}; rub at {n_rub}; rule met by {100 * frac:.0f} %"
    if missing:
        summary += "; none " + " / ".join(missing)
    return need and not missing, summary, frac


def evaluate(results: Mapping[str, SweepResult],
             figures: Mapping[tuple[str, float | None], str] | None = None,
             claims: Sequence[Claim] = CLAIMS) -> list[Verdict]:
    """Judge every claim whose study was run.

    Parameters
    ----------
    results : Mapping
        Sweep kind → its `SweepResult` (continuation, both directions preferred).
    figures : Mapping, optional
        (kind, value) → state figure path and (kind, None) → bifurcation figure path, relative to the README.
    claims : sequence of Claim

    Returns
    -------
    list of Verdict
        In the order of ``claims``, skipping studies not in ``results``.
    """
    figures = figures or {}
    out = []
    for claim in claims:
        res = results.get(claim.study)
        if res is None:
            continue
        dirs = [d for d in (PRIMARY, "down", "fixed") if any(p.direction == d for p in res.points)]
        primary, others = dirs[0], dirs[1:]
        runs = {d: values_of(res.points, d) for d in dirs}
        bif = figures.get((claim.study, None))
        if claim.form == "point":
            p = _nearest(runs[primary], claim.value)
            fails = _point_failures(claim, p)
            ours = describe_run(p) if p is not None else "—"
            alt = [d for d in others if not _point_failures(claim, _nearest(runs[d], claim.value))]
            reason = "; ".join(fails)
            if fails and alt:
                reason += f" (the {alt[0]} sweep matches)"
            fig = figures.get((claim.study, claim.value), bif)
            out.append(Verdict(claim, not fails, ours, reason, fig))
        elif claim.form == "region":
            lo, hi = claim.region
            held, summary, _ = _region_outcome(claim, _in_region(runs[primary], lo, hi))
            ours = summary
            reason = ""
            if not held:
                reason = "rule not met on the increasing sweep"
                for d in others:
                    d_held, _, d_frac = _region_outcome(claim, _in_region(runs[d], lo, hi))
                    reason += f"; {d} sweep {'matches' if d_held else f'meets it at {100 * d_frac:.0f} %'}"
            out.append(Verdict(claim, held, ours, reason, bif))
        elif claim.form == "critical":
            pts = [p for p in runs[primary] if np.isfinite(p.max_radius_m)]
            peak = max(pts, key=lambda p: p.max_radius_m) if pts else None
            if peak is None:
                out.append(Verdict(claim, False, "—", "no finite runs", bif))
                continue
            dev = peak.value / claim.value - 1.0
            held = abs(dev) <= CRITICAL_TOL
            ours = (f"largest Disk-2 radius {1e3 * peak.max_radius_m:.3f} mm at {peak.value:.0f} rpm "
                    f"({100 * dev:+.1f} %)")
            out.append(Verdict(claim, held, ours, "" if held else f"peak {100 * dev:+.1f} % from "
                                                               f"{claim.value:.0f} rpm", bif))
        elif claim.form == "onset":
            first = next((p for p in runs[primary] if p.classification["motion"] == "period-2"), None)
            if first is None:
                out.append(Verdict(claim, False, "no period-2 value", "no period doubling on the increasing "
                                                                      "sweep", bif))
                continue
            held = abs(first.value - claim.value) <= claim.tol * (1 + 1e-9)
            ours = f"first period-2 at {format_value(claim.study, first.value)}"
            out.append(Verdict(claim, held, ours, "" if held else "period doubling elsewhere", bif))
        else:
            raise ValueError(f"unknown claim form {claim.form!r}")
    return out


# ----------------------------------------------------------------------------------------------------------
# Running


@dataclass(frozen=True)
class ReproductionSettings:
    """How finely and how long the studies run.

    Attributes
    ----------
    steps : Mapping[str, float]
        Step per study kind (sweep unit); missing kinds use the paper's step.
    studies : tuple of str
        Study kinds to run.
    transient_revs, recorded_revs, chaos_revs, lyapunov, rtol
        As in :class:`rotor_rig.sweeps.SweepSpec` (rtol tighter than its default, see the comment).
    label : str
        "paper", "quick" or a free text shown in the README.
    """

    steps: Mapping[str, float] = field(default_factory=dict)
    studies: tuple[str, ...] = tuple(s.kind for s in STUDIES)
    transient_revs: int = 150
    recorded_revs: int = 64
    chaos_revs: int = 256
    lyapunov: str = "auto"
    # The sweep default: at 1e-3 the integrator scatter of a period-1 section reaches ~2e-3 of the orbit at
    # some values (e.g. 4000 rpm with e = 0.2 mm), which fails the period test and reads as chaos in the
    # 0-1 test; at 1e-4 it is below 1e-9 there.
    rtol: float = 1e-4
    label: str = "paper"

    @staticmethod
    def paper() -> ReproductionSettings:
        """The paper's steps (MODEL.md §12.1) and the sweep defaults."""
        return ReproductionSettings()

    @staticmethod
    def quick() -> ReproductionSettings:
        """Coarse steps (about 1/5 of the paper's values), the same revolutions and classification."""
        return ReproductionSettings(steps={s.kind: s.quick_step for s in STUDIES}, label="quick")

    def step(self, study: Study) -> float:
        """The step this study runs with."""
        return float(self.steps.get(study.kind, study.step))


def study_values(study: Study, step: float) -> tuple[float, ...]:
    """The swept values: start, start + step, …, stop, plus every shown value, sorted and without repeats.

    The range's end is always included, also where the step does not divide the range.
    """
    grid = SweepSpec.from_range(study.kind, study.start, study.stop, step).values
    merged = sorted(set(grid) | set(study.show) | {study.stop})
    tol = 1e-6 * step
    out: list[float] = []
    for v in merged:
        if out and v - out[-1] <= tol:
            # A shown value that the grid also holds (to float noise): keep the paper's exact number.
            if v in study.show or v == study.stop:
                out[-1] = v
            continue
        out.append(v)
    return tuple(out)


@dataclass
class Reproduction:
    """What :func:`reproduce` made."""

    out_dir: Path
    preset: str
    settings: ReproductionSettings
    results: dict[str, SweepResult]
    verdicts: list[Verdict]
    files: list[Path]
    wall_s: dict[str, float]

    @property
    def counts(self) -> dict[str, tuple[int, int]]:
        """Study kind (and "all") → (reproduced, rows)."""
        out: dict[str, tuple[int, int]] = {}
        for v in self.verdicts:
            n, m = out.get(v.claim.study, (0, 0))
            out[v.claim.study] = (n + v.reproduced, m + 1)
        out["all"] = (sum(v.reproduced for v in self.verdicts), len(self.verdicts))
        return out


def _slim(result: SweepResult, keep: Sequence[float]) -> SweepResult:
    """A copy for the files: orbits of the shown values only, sections and spectra in float32.

    Orbits are 90 % of a full sweep file; float32 (7 digits) halves the rest and is far finer than the
    period test's tolerance (1e-3 of the orbit). The in-memory results, which the rows are judged on, keep
    full precision.
    """
    def keep_orbit(p: PointResult) -> bool:
        return any(abs(p.value - k) <= 1e-9 * max(abs(k), 1e-30) for k in keep)

    pts = [replace(p, orbit=p.orbit if keep_orbit(p) else np.zeros((0, 2)),
                   poincare=p.poincare.astype(np.float32), amplitude=p.amplitude.astype(np.float32))
           for p in result.points]
    return replace(result, points=pts)


def reproduce(cfg: RigConfig, out_dir: str | Path, settings: ReproductionSettings | None = None, *,
              preset: str = "nan2025", workers: int | None = None, figures: bool = True,
              progress: Callable[[str], Callable[[int, int], None] | None] | None = None) -> Reproduction:
    """Run the studies, write figures, sweep data, ``rows.json`` and ``README.md`` into ``out_dir``.

    Parameters
    ----------
    cfg : RigConfig
        The configuration every study starts from (a study sets only its swept key and speed).
    out_dir : str or Path
        Output directory (created); one sub-directory per study holds its ``sweep.npz``/``sweep.json`` and
        figures.
    settings : ReproductionSettings, optional
        Default: the paper's steps.
    preset : str
        Name shown in the README (the configuration itself is written to ``config.toml``).
    workers : int, optional
        Local processes per sweep (default all cores; the two continuation directions run in parallel).
    figures : bool
        Draw the PNGs (the table links them).
    progress : callable, optional
        ``progress(kind)`` returns a ``(done, total)`` callback for that study, or None.

    Returns
    -------
    Reproduction
    """
    from .sweep_io import save_sweep

    settings = settings or ReproductionSettings.paper()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, SweepResult] = {}
    fig_paths: dict[tuple[str, float | None], str] = {}
    files: list[Path] = []
    wall: dict[str, float] = {}
    for study in STUDIES:
        if study.kind not in settings.studies:
            continue
        spec = SweepSpec(kind=study.kind, values=study_values(study, settings.step(study)),
                         speed_rpm=study.speed_rpm, transient_revs=settings.transient_revs,
                         recorded_revs=settings.recorded_revs, chaos_revs=settings.chaos_revs,
                         initial="continuation", directions=("up", "down"), lyapunov=settings.lyapunov,
                         rtol=settings.rtol)
        t0 = time.perf_counter()
        res = run_sweep(cfg, spec, workers=workers, progress=progress(study.kind) if progress else None)
        wall[study.kind] = time.perf_counter() - t0
        results[study.kind] = res
        sub = out / study.kind
        files.extend(save_sweep(_slim(res, study.show), sub))
        if figures:
            files.extend(_draw(study, res, cfg, sub, fig_paths, out))
    verdicts = evaluate(results, fig_paths)
    rep = Reproduction(out, preset, settings, results, verdicts, files, wall)
    (out / "config.toml").write_text(config_to_toml(cfg), encoding="utf-8")
    rows = out / "rows.json"
    rows.write_text(json.dumps(_rows_json(rep), indent=1), encoding="utf-8")
    readme = write_readme(rep, cfg)
    rep.files.extend([out / "config.toml", rows, readme])
    return rep


def _draw(study: Study, res: SweepResult, cfg: RigConfig, sub: Path,
          fig_paths: dict[tuple[str, float | None], str], root: Path) -> list[Path]:
    from .sweep_plots import nearest, plot_bifurcation, plot_state

    made = [plot_bifurcation(sub / "bifurcation.png", res,
                             title=f"{study.title} (cf. paper {study.figure}), continuation both ways")]
    fig_paths[(study.kind, None)] = made[-1].relative_to(root).as_posix()
    for v in study.show:
        p = nearest(values_of(res.points, PRIMARY) or res.points, v)
        delta = p.value if study.kind == "gap" else cfg.rub.clearance
        path = sub / f"state_{_file_tag(study.kind, v)}.png"
        made.append(plot_state(path, p, delta, title=f"{format_value(study.kind, p.value)} ({p.direction})"))
        fig_paths[(study.kind, v)] = path.relative_to(root).as_posix()
    return made


def _rows_json(rep: Reproduction) -> dict:
    return {
        "preset": rep.preset,
        "settings": rep.settings.label,
        "counts": {k: {"reproduced": n, "rows": m} for k, (n, m) in rep.counts.items()},
        "rows": [{"study": v.claim.study, "setting": v.claim.setting, "paper": v.claim.paper,
                  "criterion": v.claim.criterion(), "ours": v.ours, "reproduced": v.reproduced,
                  "reason": v.reason, "figure": v.figure} for v in rep.verdicts],
        "wall_s": rep.wall_s,
    }


# ----------------------------------------------------------------------------------------------------------
# README


def _config_changes(cfg: RigConfig) -> list[str]:
    """``key = value (nan2025: value)`` for every key that differs from the shipped default preset."""
    base = config_to_dict(load_config())
    mine = config_to_dict(cfg)
    out = []
    for sec, keys in mine.items():
        for k, v in keys.items():
            if base[sec][k] != v:
                out.append(f"`{sec}.{k} = {v!r}` (nan2025: `{base[sec][k]!r}`)")
    return out


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def write_readme(rep: Reproduction, cfg: RigConfig) -> Path:
    """Write ``README.md`` of a reproduction: settings, matching rules, the claim table and the counts."""
    s = rep.settings
    n, m = rep.counts["all"]
    preset_flag = "" if rep.preset == "nan2025" else f" --preset {rep.preset}"
    quick_flag = " --quick" if s.label == "quick" else ""
    lines_md = [
        f"# Reproduction of Nan et al. (2025), preset `{rep.preset}`",
        "",
        f"Generated by `rotor-rig reproduce --out {rep.out_dir.as_posix()}{preset_flag}{quick_flag}` "
        f"(rotor_rig {__version__}, {time.strftime('%Y-%m-%d')}). Every row of MODEL.md §13 is judged by the "
        "objective rules below on our own classification (MODEL.md §12.5, `rotor_rig.classify`, unchanged).",
        "",
        f"**Reproduced: {n} of {m} rows.** "
        + ", ".join(f"{k}: {a}/{b}" for k, (a, b) in rep.counts.items() if k != "all") + ".",
        "",
        "## Settings",
        "",
        f"* Steps ({s.label}): " + "; ".join(
            f"{st.kind} {format_step(st, s.step(st))} ({len(rep.results[st.kind].spec.values)} values)"
            for st in STUDIES if st.kind in rep.results) + ". The shown values are always included.",
        f"* Per value: {s.transient_revs} transient + {s.recorded_revs} recorded revolutions "
        f"({s.chaos_revs} for a non-periodic value), Lyapunov exponent: {s.lyapunov}, rtol {s.rtol:g}. "
        "Continuation in both directions; rows are judged on the increasing sweep, and the reason says "
        "when the decreasing one matches instead.",
        "* Non-speed studies run at 5200 rpm. Runtime: " + ", ".join(
            f"{k} {t:.0f} s" for k, t in rep.wall_s.items()) + ".",
        "* Configuration: `config.toml` (complete). Differences from the `nan2025` preset: "
        + ("; ".join(_config_changes(cfg)) or "none") + ".",
        "* Data: `<study>/sweep.npz` + `sweep.json` (all runs: Poincaré points and spectra in float32, "
        "classifications; orbits only for the shown values, to keep the files small; "
        "`rotor_rig.sweep_io.load_sweep` reads them), `rows.json` (this table).",
        "",
        "## Matching rules",
        "",
        "* **Motion:** paper \"P1\" = our `period-1`, \"P2\" = `period-2`, \"period-5\" = `period-5`, "
        "\"periodic\" = any `period-n`, \"QP\" = `quasi-periodic`, \"chaos\" = `chaotic`, \"aperiodic\" = "
        "quasi-periodic or chaotic.",
        "* **Rub:** \"no rub\" = Disk-2 radius never above δ; \"(slight) local rub\" = `local` (in contact "
        "< 50 % of the time); \"full (whole-cycle) rub\" = `full annular` (≥ 95 %); \"rub\" = any contact; "
        "\"light rub\" = none or local.",
        f"* **Lines:** a line nX is present when one of the {N_LINES} strongest peaks of the Disk-2 x "
        f"spectrum with at least {100 * LINE_MIN_REL:g} % of the strongest lies within ±{LINE_TOL:g} of "
        "order n. \"1X only\" = no present line off the integer orders (2X, 3X belong to any period-1 "
        "motion).",
        f"* **Regions:** at least {100 * REGION_FRACTION:g} % of the region's values satisfy the row's "
        f"rules; \"mostly\" = more than {100 * MAJORITY:g} %; \"switching\" or a named route also needs at "
        "least one value of each named class.",
        f"* **Locations:** the first critical is the speed of the largest Disk-2 radius on the increasing "
        f"sweep (±{100 * CRITICAL_TOL:g} % of 3420 rpm); a period doubling is the first `period-2` value of "
        "the increasing sweep (± one paper step).",
        "",
        "## Rows",
        "",
        "| # | study | setting | paper (MODEL.md §13) | criterion | ours | verdict | reason | figure |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for i, v in enumerate(rep.verdicts, 1):
        verdict = "**reproduced**" if v.reproduced else "**differs**"
        fig = f"[png]({v.figure})" if v.figure else "—"
        lines_md.append("| " + " | ".join(_cell(x) for x in (
            str(i), v.claim.study, v.claim.setting, v.claim.paper, v.claim.criterion(), v.ours, verdict,
            v.reason or "", fig)) + " |")
    lines_md += ["", "## Bifurcation diagrams", ""]
    for st in STUDIES:
        path = f"{st.kind}/bifurcation.png"
        if st.kind in rep.results and (rep.out_dir / path).exists():
            lines_md += [f"### {st.title} (paper {st.figure})", "", f"![{st.kind}]({path})", ""]
    lines_md += [
        "## Reading the differences",
        "",
        "The paper's studies cannot share one parameter set (MODEL.md §8.5, §14): at 5200 rpm the speed "
        "sweep has P2 with rub at e = 0.5 mm and δ = 0.45 mm, the eccentricity sweep P1 without rub up to "
        "0.79 mm, and the gap sweep rub for δ up to 1 mm. A row that differs here is a statement about this "
        "model and preset, judged by the rules above, not a tuning target.",
        "",
        "The shipped presets (`rotor-rig reproduce --preset NAME`): `nan2025` (the paper's values and "
        "MODEL.md's decisions), `nan2025_whirl` (e = 0.12 mm: oil whirl in the speed sweep's regions II/III) "
        "and `nan2025_touch` (δ = 0.515 mm: slight local rub at 3420 rpm). How they were found, and what "
        "no setting of the levers reproduced, is in `docs/preset_search.md`.",
        "",
    ]
    path = rep.out_dir / "README.md"
    path.write_text("\n".join(lines_md), encoding="utf-8")
    return path


def format_step(study: Study, step: float) -> str:
    """A step in the study's display unit."""
    if study.kind == "speed":
        return f"{step:g} rpm"
    if study.kind in ("eccentricity", "gap"):
        return f"{step * 1e3:g} mm"
    return f"{step:.3g} N/m^1.5"
