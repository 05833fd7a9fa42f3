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

Package layout: `claims` (the studies and the claims table), `rules` (matching rules on one run),
`judging` (a verdict per claim), `results` (the settings and what a reproduction made), `runs` (the sweeps,
figures and data), `report` (the README).
"""

from .claims import CLAIMS, STUDIES, Claim, Study
from .judging import Verdict, evaluate
from .report import write_readme
from .results import Reproduction, ReproductionSettings
from .rules import lines, motion, rub
from .runs import reproduce, study_values

__all__ = [
    "CLAIMS",
    "STUDIES",
    "Claim",
    "Reproduction",
    "ReproductionSettings",
    "Study",
    "Verdict",
    "evaluate",
    "lines",
    "motion",
    "reproduce",
    "rub",
    "study_values",
    "write_readme",
]
