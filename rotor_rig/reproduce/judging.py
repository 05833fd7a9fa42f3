"""Judging each claim against the sweep results: a verdict per claim, reproduced or differs."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..sweeps import PointResult, SweepResult, values_of
from .claims import (
    CLAIMS,
    Claim,
    format_value,
)
from .rules import (
    CRITICAL_TOL,
    MAJORITY,
    PRIMARY,
    REGION_FRACTION,
    lines_of,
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
