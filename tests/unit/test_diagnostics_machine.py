"""The machine detectors on revolutions built by construction (`MachineRevolution`): an unbalance change is a
1X step at every probe at once and not a drift or a local change; a preload is a journal centerline shift
with a flatter orbit that moves the shaft as a whole, not one that bends it; a crack at constant speed is a
2X change that the 1X does not explain; on a run-up, a crack's static 2X below the 2X critical, not a 2X
that grows with the square of the 1X. And the design data carry no fault parameter."""

from __future__ import annotations

import numpy as np
import pytest

from rotor_rig.config import load_config
from rotor_rig.diagnostics.design import DesignData, design_config
from rotor_rig.diagnostics.detectors import CrackDetector, PreloadDetector, UnbalanceChangeDetector
from rotor_rig.diagnostics.machine import MachineRevolution, MachineSettings, bending, flattening

C = 1.1e-4  # bearing clearance (m)
PLANES = ("brg1", "brg2", "disk1", "disk2")
AXIAL = np.array([0.05, 0.60, 0.35, 0.70])
JOURNAL = np.array([True, True, False, False])
V1 = np.array([10, 12, 11, 14, 30, 33, 9, 10], dtype=complex) * 1e-6
V2 = np.full(8, 0.1e-6, dtype=complex)
NOISE = np.full(8, 0.05e-6)  # one revolution's vector scatter (m)


def rev(k: int, *, rpm: float = 3000.0, v1=V1, v2=V2, centerline=None, flat=None) -> MachineRevolution:
    return MachineRevolution(
        revolution=k, t_open_s=k * 60.0 / rpm, speed_rpm=rpm, probes=tuple(f"{p}_{a}" for p in PLANES
                                                                           for a in "xy"),
        v1=np.asarray(v1, dtype=complex), v2=np.asarray(v2, dtype=complex), noise=NOISE, planes=PLANES,
        bearing=JOURNAL, axial_m=AXIAL,
        centerline=np.zeros(4, complex) if centerline is None else np.asarray(centerline, dtype=complex),
        flattening=np.full(4, 0.1) if flat is None else np.asarray(flat, dtype=float),
        amp_2x=np.full(4, 0.1e-6), rub_evidence=0.0, rub_active=False)


def run(detector, revs) -> list:
    return [e for r in revs for e in detector.update(r)]


def test_unbalance_change_is_a_1x_step_at_every_probe() -> None:
    step = 0.4 * V1 * np.exp(1j * 0.7)
    revs = [rev(k, v1=V1 if k < 40 else V1 + step) for k in range(80)]
    events = run(UnbalanceChangeDetector(MachineSettings(), C), revs)
    assert len(events) == 1
    e = events[0]
    assert (e.condition, e.probe, e.revolution) == ("unbalance_change", "machine", 40)
    assert e.value == pytest.approx(np.max(np.abs(step)), rel=1e-9)
    assert e.clear_s is not None and e.clear_s > e.onset_s  # reported whole, at the decision


def test_a_drift_or_a_local_change_is_no_unbalance_change() -> None:
    s = MachineSettings()
    drift = [rev(k, v1=V1 * (1 + 0.4 * min(max(k - 20, 0), 40) / 40)) for k in range(80)]
    assert run(UnbalanceChangeDetector(s, C), drift) == []
    local = V1.copy()
    local[6:] *= 1.5  # the disk-2 probes only
    assert run(UnbalanceChangeDetector(s, C), [rev(k, v1=V1 if k < 40 else local) for k in range(80)]) == []
    moved = np.array([0.15 * C, 0.15 * C, 0.15 * C, 0.15 * C])  # journals pushed: a preload, not unbalance
    revs = [rev(k, v1=V1 if k < 40 else 1.4 * V1, centerline=None if k < 40 else moved) for k in range(80)]
    assert run(UnbalanceChangeDetector(s, C), revs) == []


def test_preload_is_a_journal_shift_with_a_flatter_orbit_along_a_straight_shaft() -> None:
    s = MachineSettings()
    # Journal 1 pushed 30 um in +x; the disk planes follow the straight line through the journals.
    d = np.array([30e-6, 0.0, 30e-6 * (1 - (0.35 - 0.05) / 0.55), 30e-6 * (1 - 0.65 / 0.55)])
    flat = np.array([0.5, 0.1, 0.1, 0.1])
    revs = [rev(k, centerline=None if k < 30 else d, flat=None if k < 30 else flat) for k in range(60)]
    events = run(PreloadDetector(s, C), revs)
    assert [(e.condition, e.probe) for e in events] == [("preload", "machine")]
    assert 30 <= events[0].revolution <= 30 + s.average_revs  # within the averaging of the centerline
    assert events[0].value == pytest.approx(30e-6)
    bent = d.copy()
    bent[3] = 60e-6  # Disk 2 pushed: a force on the overhung disk (a rub) bends the shaft
    revs = [rev(k, centerline=None if k < 30 else bent, flat=None if k < 30 else flat) for k in range(60)]
    assert run(PreloadDetector(s, C), revs) == []
    still = [rev(k, centerline=None if k < 30 else d) for k in range(60)]  # shift, but no stiffer film
    assert run(PreloadDetector(s, C), still) == []


def test_crack_at_constant_speed_is_a_2x_change_the_1x_does_not_explain() -> None:
    s = MachineSettings()
    design = DesignData(bearing_clearance_m=C, bearing_nodes=(2, 13))
    v2 = V2.copy()
    v2[4] += 1.5e-6  # Disk 1's 2X grows
    revs = [rev(k, v2=V2 if k < 30 else v2, v1=V1 if k < 30 else V1 * 1.02) for k in range(60)]
    events = run(CrackDetector(s, design), revs)
    assert [(e.condition, e.probe, e.revolution) for e in events] == [("crack", "machine", 30)]
    # A 1X that doubled and a 2X that grew with its square (a nonlinear film): the 1X response changed, not
    # the 2X forcing.
    revs = [rev(k, v2=V2 if k < 30 else 4 * V2, v1=V1 if k < 30 else V1 * 2.0) for k in range(60)]
    assert run(CrackDetector(s, design), revs) == []


class _Design(DesignData):
    def critical_2x_rpm(self, speed_range_rpm=(300.0, 6000.0)) -> float:  # noqa: ARG002
        return 1800.0


def _runup(static_2x: float, nonlinear: float) -> list[MachineRevolution]:
    """A run-up 600 -> 2400 rpm through a 2X resonance at 1800 rpm (Q 10), with a 2X forcing that is
    constant (a crack's static sag) or grows as the square of the 1X (a nonlinear film)."""
    out, k = [], 0
    for rpm in np.linspace(600.0, 2400.0, 600):
        r = rpm / 1800.0
        h = 1.0 / (1 - r * r + 0.1j * r)
        v1 = V1 * (rpm / 1800.0) ** 2
        force = static_2x + nonlinear * np.abs(v1) ** 2 / C
        out.append(rev(k, rpm=rpm, v1=v1, v2=force * h))
        k += 1
    return out


def test_crack_on_a_runup_is_a_static_2x_below_half_the_critical() -> None:
    s, design = MachineSettings(), _Design(bearing_clearance_m=C, bearing_nodes=(2, 13))
    revs = _runup(0.5e-6, 0.0)
    events = run(CrackDetector(s, design), revs)
    assert [e.condition for e in events] == ["crack"] and events[0].clear_s is None
    # decided once past the peak band, before the run-up ends
    assert 1.15 * 1800 < revs[events[0].revolution].speed_rpm < 2400
    assert run(CrackDetector(s, design), _runup(0.0, 1.0)) == []  # the film's 2X: grows with 1X squared
    assert run(CrackDetector(s, design), _runup(0.01e-6, 0.0)) == []  # below the floor


def test_geometry_helpers() -> None:
    shift = np.array([2.0, 4.0, 3.0 + 1.0, 5.0])  # line through (0.05, 2) and (0.60, 4)
    assert bending(shift, AXIAL, JOURNAL) == pytest.approx(max(abs(4.0 - (2 + 2 * 0.3 / 0.55)),
                                                               abs(5.0 - (2 + 2 * 0.65 / 0.55))))
    assert bending(shift, AXIAL, np.array([True, False, False, False])) is None
    assert flattening(1.0, 1j) == pytest.approx(0.0, abs=1e-12)  # a circle
    assert flattening(1.0, 0.0) == pytest.approx(1.0)


def test_design_data_carry_no_fault_parameter() -> None:
    cfg = load_config()
    faulty = cfg.with_overrides({"bearing1.preload_n": 150.0, "crack.element": 5, "crack.stiffness_loss": 0.3,
                                 "stator.offset_x": 4e-4})
    assert DesignData.from_config(faulty) == DesignData.from_config(cfg)
    d = design_config(faulty)
    assert (d.bearing1.preload_n, d.crack.element, d.crack.stiffness_loss, d.stator.offset_x) == (0, 0, 0, 0)
