"""The Makefile's dependency structure (issue 10, item 16): ``make install`` and ``make run`` must not need
Chromium (apt-get, root); only ``make test`` (the browser test) does, through the ``chromium`` target.

``make -n -B`` prints every recipe a target would run, without running any.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="no make")


def _recipes(*targets: str) -> str:
    res = subprocess.run(["make", "-n", "-B", *targets], cwd=REPO, capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_install_and_run_do_not_need_chromium() -> None:
    out = _recipes("install", "run")
    assert "rotor-rig run" in out and "build.sh" in out
    assert "chromium" not in out and "apt-get" not in out


def test_test_installs_chromium_or_fails_with_one_line() -> None:
    out = _recipes("test")
    assert "apt-get install -y --no-install-recommends chromium" in out
    assert "the browser test needs chromium, which could not be installed" in out
    assert "pytest" in out
