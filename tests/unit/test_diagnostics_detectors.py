"""The detectors' interfaces, and the engine's table of conditions: every plane condition has exactly one
detector per plane, every machine condition one machine detector, and `Monitor.status` lists them all in its
fixed order."""

from __future__ import annotations

import numpy as np
from diagnostics_synth import feed, keyphasor_instants, orbit_block

from rotor_rig.diagnostics import CONDITIONS, Monitor, MonitorConfig
from rotor_rig.diagnostics.design import DesignData
from rotor_rig.diagnostics.detectors import Detector, MachineDetector, PlaneRevolution
from rotor_rig.diagnostics.monitor import (
    MACHINE_STATUS_ORDER,
    SEVERITY,
    STATUS_ORDER,
    machine_detectors,
    plane_detectors,
)
from rotor_rig.diagnostics.order_tracking import fit_revolution
from rotor_rig.speed import SpeedProfile

DESIGN = DesignData(bearing_clearance_m=1.1e-4, bearing_nodes=(2, 13), rub_gap_m=4.5e-4)


def test_each_condition_has_one_detector_and_a_severity() -> None:
    detectors = plane_detectors("disk2", MonitorConfig())
    owned = [c for d in detectors for c in d.conditions]
    machine = machine_detectors(MonitorConfig(design=DESIGN))
    owned_machine = [c for d in machine for c in d.conditions]
    assert sorted(owned + owned_machine) == sorted(c for c in CONDITIONS if c != "sensor_fault")
    assert list(owned_machine) == list(MACHINE_STATUS_ORDER) == ["unbalance_change", "preload", "crack"]
    assert set(STATUS_ORDER) | set(MACHINE_STATUS_ORDER) == set(CONDITIONS) == set(SEVERITY)
    assert machine_detectors(MonitorConfig()) == ()  # no design data, no machine conditions
    for d in detectors:
        assert isinstance(d.conditions, tuple) and set(d.values) == set(d.conditions)
        for name in ("update", "reset", "active"):
            assert callable(getattr(d, name))
        _: Detector = d  # the Protocol, for the type checker
    for m in machine:
        assert isinstance(m.conditions, tuple) and set(m.values) == set(m.conditions)
        for name in ("update", "reset", "rebaseline", "active"):
            assert callable(getattr(m, name))
        _m: MachineDetector = m


def test_a_detector_sees_one_revolution_and_answers_with_events() -> None:
    phi = np.linspace(0.0, 2 * np.pi, 512, endpoint=False)
    fit = fit_revolution(np.vstack([3e-5 * np.cos(phi), 3e-5 * np.sin(phi)]), phi)
    rev = PlaneRevolution(plane="disk2", revolution=0, t_open_s=0.0, speed_rpm=3000.0, fit=fit,
                          max_radius=3e-5, orbit_extent=6e-5, shape_ratio=1.0,
                          section_point=np.array([3e-5, 0.0]), good_revolutions=1, window=None,
                          new_window=False)
    for d in plane_detectors("disk2", MonitorConfig()):
        events = d.update(rev)
        assert events == [] and not any(d.active(c) for c in d.conditions)
        d.reset()


def test_status_lists_every_condition_per_plane_in_order() -> None:
    profile = SpeedProfile.constant(3000.0)
    block = orbit_block(0.3, {"disk2": lambda t, phi: (4e-5 * np.cos(phi), 4e-5 * np.sin(phi))}, profile)
    m = feed(Monitor(MonitorConfig()), block.split(256), keyphasor_instants(profile, 0.3))
    status = m.status()
    assert list(status["disk2"]) == list(STATUS_ORDER)
    assert all(v["level"] == "OK" for v in status["disk2"].values())
    assert status["disk2"]["rub"]["values"]["score"] == m.features[-1].planes["disk2"].rub_score
    assert "machine" not in status
    m = feed(Monitor(MonitorConfig(design=DESIGN)), block.split(256), keyphasor_instants(profile, 0.3))
    status = m.status()
    assert list(status["machine"]) == list(MACHINE_STATUS_ORDER)
    assert all(v["level"] == "OK" for v in status["machine"].values())
