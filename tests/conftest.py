"""A ROS_DOMAIN_ID per test that no concurrently running test or benchmark holds (pytest-xdist runs several
at once): claimed through `bench.ros_domain`, released when the test ends."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from bench.ros_domain import claimed_domain

# numba's on-disk cache is not safe for processes that compile different signatures of one function at once:
# each picks the next free data file by the index it read, so two can write the same file and the index can
# point one signature at the other's machine code (numba.core.caching.IndexDataCacheFile.save). Two xdist
# workers and their rig processes do exactly that on a cold cache; a run that loaded such an entry gave other
# rounding (the golden tests failed in a clone, and passed once its caches were removed). So each worker,
# and the processes it starts, which inherit the environment, has a cache directory of its own.
_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if _WORKER and "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = str(Path(sys.prefix) / "numba_cache" / _WORKER)
    if "numba" in sys.modules:  # too late for the environment: tell numba itself
        from numba.core import config as _numba_config

        _numba_config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]


@pytest.fixture(scope="session", autouse=True)
def _warm_kernel_cache() -> None:
    """Compile the solver kernel into this worker's numba cache before its first test.

    On a clean clone the cache is empty, and whichever test first starts a simulator node would wait, under
    its own timeouts, while that process compiled (a /rig/resume went unanswered for 10 s). Compiled here,
    the nodes the tests start load the kernel from the cache.
    """
    from rotor_rig.config import load_config
    from rotor_rig.model import build_model
    from rotor_rig.reduced_model import reduce_model
    from rotor_rig.solver.simulator import Simulator
    from rotor_rig.speed import SpeedProfile

    Simulator(reduce_model(build_model(load_config())), SpeedProfile.constant(3000.0)).advance(0.002)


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
