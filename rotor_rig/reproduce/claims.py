"""The paper's four studies (what is swept, over which range, which values it shows) and its claims
(MODEL.md §13), each a set of rules from `rotor_rig.reproduce.rules`."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..sweep_kinds import SWEEP_KINDS
from .rules import (
    CRITICAL_RPM,
    CRITICAL_TOL,
    MAJORITY,
    REGION_FRACTION,
    Rule,
    lines,
    motion,
    rub,
)

# ----------------------------------------------------------------------------------------------------------
# The studies


@dataclass(frozen=True)
class Study:
    """One of the paper's bifurcation studies.

    Attributes
    ----------
    kind : str
        Sweep kind (:data:`rotor_rig.sweep_kinds.SWEEP_KINDS`).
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
    return SWEEP_KINDS[kind].format_value(value)


def _file_tag(kind: str, value: float) -> str:
    return SWEEP_KINDS[kind].file_tag(value)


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
