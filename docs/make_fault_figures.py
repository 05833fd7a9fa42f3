"""The README's fault pictures: for each fault of MODEL.md §16, orbit and spectrum, healthy against faulty.

Run from the repository root: ``python docs/make_fault_figures.py [OUT_DIR]`` (default ``docs/img/faults``).
Each case is the default model at one constant speed, integrated from the static equilibrium; the healthy
run (grey) and the faulty one (blue) show the same node over the same last revolutions. A fault that starts
during the run (a step, a ramp) is scheduled with `rotor_rig.faults` and compared with its own run before
the fault (grey). Prints, per case, the 1X and 2X amplitudes it drew, so the README's numbers are these.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rotor_rig.config import load_config
from rotor_rig.faults import parse_faults
from rotor_rig.fe.assembly import X, Y
from rotor_rig.model import build_model
from rotor_rig.plots import plot_orbit
from rotor_rig.reduced_model import reduce_model
from rotor_rig.signal.spectrum import order_spectrum
from rotor_rig.solver.simulator import Simulator
from rotor_rig.speed import SpeedProfile

POINTS_PER_REV = 128
REVS = 32  # revolutions drawn and analysed


@dataclass(frozen=True)
class Case:
    name: str
    title: str
    speed_rpm: float
    node: int  # where the orbit and spectrum are taken
    overrides: tuple[str, ...] = ()
    faults: str = ""  # a schedule: healthy = the same run's revolutions before the first entry
    settle_s: float = 2.0


CASES = (
    Case("offset", "Stator offset 0.42 mm (+x), k_r = 1e8: one-sided partial rub at Disk 2", 3000.0, 14,
         ("stator.offset_x=0.42e-3", "rub.stiffness=1e8")),
    Case("flexible", "Flexible stator (2 kg on 2e6 N/m, 100 N s/m), offset 0.42 mm, k_r = 1e8", 3000.0, 14,
         ("stator.offset_x=0.42e-3", "rub.stiffness=1e8", "stator.stiffness=2e6", "stator.mass=2",
          "stator.damping=100")),
    Case("gap", "Gap closure 0.45 → 0.25 mm over 1.5 s: rub at Disk 2", 5200.0, 14, (),
         "2.0:rub.clearance=0.25e-3/1.5", settle_s=4.0),
    Case("unbalance", "Unbalance change: Disk 2 eccentricity 0.5 → 1.5 mm (blade loss) at 2 s", 5200.0, 14,
         (),
         "2.0:disk2.eccentricity=1.5e-3", settle_s=3.0),
    Case("preload", "Radial preload 100 N along +x on both journals: bearing 1", 3000.0, 2,
         ("bearing1.preload_n=100", "bearing2.preload_n=100")),
    Case("crack", "Breathing crack, element 8, β = 0.3, at its 2X resonance (half the 1X peak): Disk 1",
         1780.0, 8,
         ("crack.element=8", "crack.stiffness_loss=0.3")),
)


def run(overrides: tuple[str, ...], faults: str, speed_rpm: float, until_s: float):
    """The run's config, simulator and its last chunk of `until_s` seconds from the static equilibrium."""
    cfg = load_config(overrides=list(overrides))
    sim_fs = POINTS_PER_REV * speed_rpm / 60.0
    schedule = parse_faults(faults if faults else [])
    sim = Simulator(reduce_model(build_model(cfg)), SpeedProfile.constant(speed_rpm), fs_hz=sim_fs,
                    params=schedule.parameters_at(cfg, 0.0))
    schedule.apply(sim, cfg)
    return cfg, sim, sim.advance(until_s)


def window(sim, chunk, node: int, end_s: float):
    """x, y and phase of ``node`` over the REVS revolutions that end at ``end_s``."""
    n = REVS * POINTS_PER_REV
    k_end = int(np.searchsorted(chunk.t_s, end_s))
    sl = slice(max(0, k_end - n), k_end)
    red = sim.reduced
    return chunk.q[sl] @ red.physical(node, X), chunk.q[sl] @ red.physical(node, Y), chunk.phase_rad[sl]


def amplitudes(x: np.ndarray, phase: np.ndarray) -> tuple[float, float]:
    orders, amp = order_spectrum(x, phase, POINTS_PER_REV)
    return tuple(float(amp[np.argmin(np.abs(orders - k))]) for k in (1.0, 2.0))  # type: ignore[return-value]


def figure(case: Case, out: Path) -> str:
    t_rev = 60.0 / case.speed_rpm
    if case.faults:
        t0 = min(e.t_s for e in parse_faults(case.faults).entries)
        cfg, sim, chunk = run(case.overrides, case.faults, case.speed_rpm, case.settle_s + t0)
        healthy = window(sim, chunk, case.node, t0 - t_rev)
        faulty = window(sim, chunk, case.node, chunk.t_s[-1])
    else:
        cfg0, sim0, chunk0 = run((), "", case.speed_rpm, case.settle_s)
        healthy = window(sim0, chunk0, case.node, chunk0.t_s[-1])
        cfg, sim, chunk = run(case.overrides, "", case.speed_rpm, case.settle_s)
        faulty = window(sim, chunk, case.node, chunk.t_s[-1])
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax_orbit, ax_spec = fig.subplots(1, 2, width_ratios=[1.0, 1.4])
    params = sim.parameters
    rub_node = case.node == cfg.rub.node
    ax_orbit.plot(1e6 * healthy[0], 1e6 * healthy[1], color="0.6", lw=0.8, label="healthy")
    plot_orbit(ax_orbit, faulty[0], faulty[1], params.rub.clearance if rub_node else None,
               params.stator_offset_m if rub_node else (0.0, 0.0))
    ax_orbit.set_title(f"node {case.node} orbit, {case.speed_rpm:g} rpm")
    for (x, _, ph), color, label in ((healthy, "0.6", "healthy"), (faulty, "tab:blue", "fault")):
        orders, amp = order_spectrum(x - x.mean(), ph, POINTS_PER_REV)
        ax_spec.plot(orders, 1e6 * amp, color=color, lw=1.0, label=label)
    ax_spec.set_xlim(0.0, 4.0)
    ax_spec.set_ylim(bottom=0.0)
    ax_spec.set_xlabel("f / f_rot")
    ax_spec.set_ylabel("amplitude of x [µm]")
    ax_spec.grid(True, lw=0.3)
    ax_spec.legend(fontsize="small")
    ax_spec.set_title(f"spectrum of node {case.node} x, last {REVS} revolutions")
    fig.suptitle(case.title)
    fig.savefig(out / f"{case.name}.png", dpi=90)
    h1, h2 = amplitudes(healthy[0], healthy[2])
    f1, f2 = amplitudes(faulty[0], faulty[2])
    return (f"{case.name}: node {case.node} 1X {1e6 * h1:.1f} -> {1e6 * f1:.1f} µm, "
            f"2X {1e6 * h2:.2f} -> {1e6 * f2:.2f} µm")


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path("docs/img/faults")
    out.mkdir(parents=True, exist_ok=True)
    for case in CASES:
        print(figure(case, out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
