"""Running the studies: the sweep settings, the sweeps themselves, their figures and saved data."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..config import RigConfig, config_to_toml
from ..sweep_kinds import SWEEP_KINDS
from ..sweep_runner import run_sweep
from ..sweeps import PointResult, SweepResult, SweepSpec, values_of
from .claims import (
    STUDIES,
    Study,
    _file_tag,
    format_value,
)
from .judging import (
    evaluate,
)
from .report import write_readme
from .results import Reproduction, ReproductionSettings
from .rules import (
    PRIMARY,
)

# ----------------------------------------------------------------------------------------------------------
# Running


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
    from ..sweep_io import save_sweep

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
    from ..sweep_plots import nearest, plot_bifurcation, plot_state

    made = [plot_bifurcation(sub / "bifurcation.png", res,
                             title=f"{study.title} (cf. paper {study.figure}), continuation both ways")]
    fig_paths[(study.kind, None)] = made[-1].relative_to(root).as_posix()
    for v in study.show:
        p = nearest(values_of(res.points, PRIMARY) or res.points, v)
        vcfg = SWEEP_KINDS[study.kind].config_for(cfg, p.value)
        delta = vcfg.rub.clearance  # δ swept or set
        path = sub / f"state_{_file_tag(study.kind, v)}.png"
        made.append(plot_state(path, p, delta, title=f"{format_value(study.kind, p.value)} ({p.direction})",
                               center=(vcfg.stator.offset_x, vcfg.stator.offset_y)))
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
