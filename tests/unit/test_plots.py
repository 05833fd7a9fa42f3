"""Tests of rotor_rig.plots: figures are drawn without pyplot and carry what they promise."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from matplotlib.figure import Figure

from rotor_rig.plots import plot_orbit, plot_poincare, plot_spectrum


def test_orbit_draws_orbit_and_stator_in_micrometres() -> None:
    ax = Figure().add_subplot()
    th = np.linspace(0, 2 * np.pi, 100)
    plot_orbit(ax, 3e-4 * np.cos(th), 3e-4 * np.sin(th), 4.5e-4)
    orbit, stator = ax.lines[0], ax.lines[1]
    assert orbit.get_color() == "tab:blue" and stator.get_color() == "tab:red"
    assert np.allclose(np.hypot(*stator.get_data()), 450.0)  # drawn in µm
    assert ax.get_xlabel() == "x [µm]"
    assert ax.get_aspect() == 1.0


def test_large_orbit_switches_to_millimetres() -> None:
    ax = Figure().add_subplot()
    plot_orbit(ax, np.array([1.8e-3, -1.8e-3]), np.zeros(2), 4.5e-4)
    assert ax.get_xlabel() == "x [mm]"


def test_poincare_frames_the_points() -> None:
    ax = Figure().add_subplot()
    plot_poincare(ax, np.array([3.00e-4, 3.04e-4]), np.array([-6e-5, -6.2e-5]), 4.5e-4)
    lo, hi = ax.get_xlim()
    assert lo < 300.0 and hi > 304.0 and hi - lo < 20.0  # a period-2 pair 4 µm apart stays visible


def test_spectrum_axes() -> None:
    ax = Figure().add_subplot()
    plot_spectrum(ax, np.linspace(0, 32, 100), np.full(100, 1e-6), lines=[(1.0, 1e-6)])
    assert ax.get_xlim() == (0.0, 4.0)
    assert ax.get_ylabel() == "amplitude [µm]"
    assert ax.texts[0].get_text() == "1X"


def test_no_pyplot_state() -> None:
    # In a fresh interpreter: drawing and saving figures must not import pyplot (its global figure list).
    code = (
        "import sys, numpy as np, tempfile, pathlib\n"
        "from rotor_rig.linear import CampbellData\n"
        "from rotor_rig.plots import plot_campbell\n"
        "d = CampbellData(np.array([1000., 2000.]), np.array([[20., 60.], [30., 61.]]),"
        " np.array([[.1, .9], [.1, .9]]), np.array([['forward', 'backward'], ['forward', 'torsional']]))\n"
        "crit = [{'speed_rpm': 1500., 'frequency_hz': 25.}]\n"
        "p = plot_campbell(pathlib.Path(tempfile.mkdtemp()) / 'c.png', d, crit)\n"
        "assert p.stat().st_size > 1000\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "False"
