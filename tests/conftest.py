"""A ROS_DOMAIN_ID per test that no concurrently running test holds (pytest-xdist runs several at once).

A random id can collide between workers, and two tests on one domain see each other's topics. Each id is
claimed by creating a lock file with O_EXCL, which the file system makes atomic across processes, and
released when the test ends. Ids stay in 1..101, the range ROS documents as safe on Linux (higher ids can
map DDS ports into the ephemeral range).
"""

from __future__ import annotations

import os
import random
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

_LOCKS = Path(tempfile.gettempdir()) / "rotor_rig_ros_domains"


@pytest.fixture
def ros_domain_id() -> Iterator[int]:
    _LOCKS.mkdir(exist_ok=True)
    ids = list(range(1, 102))
    random.SystemRandom().shuffle(ids)
    for domain in ids:
        lock = _LOCKS / f"{domain}.lock"
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            continue
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        try:
            yield domain
        finally:
            lock.unlink(missing_ok=True)
        return
    raise RuntimeError(f"all ROS domain ids 1..101 are held (lock files in {_LOCKS})")


@pytest.fixture
def ros_env(tmp_path, monkeypatch, ros_domain_id) -> dict[str, str]:
    """The environment of a test's ROS processes (and of the test's own node): its own domain, localhost
    discovery, a temporary ROS_LOG_DIR; the repository on PYTHONPATH."""
    env = {"ROS_DOMAIN_ID": str(ros_domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_LOG_DIR": str(tmp_path / "ros_log")}
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    return {**os.environ, **env, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
