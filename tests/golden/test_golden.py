"""Golden values: a `simulate` run, a scenario bag and a short `rotor-rig run` bag give the values pinned in
`golden.json`, bit for bit (digests of every array and message field; `_digest.py` says what is left out).

A refactor must leave these alone; a change meant to alter results regenerates `golden.json` with
``python -m tests.golden._digest > tests/golden/golden.json`` and says why in its commit.
"""

from __future__ import annotations

import json

import pytest

from tests.golden import _digest

GOLDEN = json.loads(_digest.GOLDEN.read_text(encoding="utf-8"))


def test_simulate_run_is_unchanged(tmp_path):
    assert _digest.simulate_digests(tmp_path) == GOLDEN["simulate"]


def test_scenario_bag_is_unchanged(tmp_path):
    assert _digest.scenario_digests(tmp_path) == GOLDEN["scenario"]


@pytest.mark.ros
def test_rig_run_bag_is_unchanged(tmp_path, ros_env):
    assert _digest.run_digests(tmp_path, ros_env) == GOLDEN["run"]
