"""A ROS_DOMAIN_ID per test that no concurrently running test or benchmark holds (pytest-xdist runs several
at once): claimed through `bench.ros_domain`, released when the test ends."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from bench.ros_domain import claimed_domain


@pytest.fixture
def ros_domain_id() -> Iterator[int]:
    with claimed_domain() as domain:
        yield domain


@pytest.fixture
def ros_env(tmp_path, monkeypatch, ros_domain_id) -> dict[str, str]:
    """The environment of a test's ROS processes (and of the test's own node): its own domain, localhost
    discovery, a temporary ROS_LOG_DIR; the repository on PYTHONPATH."""
    env = {"ROS_DOMAIN_ID": str(ros_domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_LOG_DIR": str(tmp_path / "ros_log")}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    return {**os.environ, **env, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
