"""What a reproduction runs with (`ReproductionSettings`) and what it made (`Reproduction`), shared by
the runs and the report, so neither imports the other."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..sweeps import SweepResult
from .claims import STUDIES, Study
from .judging import Verdict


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

