"""ROS_DOMAIN_ID claims shared by the benchmarks and the tests, so a benchmark never shares a domain with a
test running beside it (two processes on one domain see each other's topics: a recorder would record both).

An id is claimed by creating ``<tmp>/rotor_rig_ros_domains/<id>.lock`` with O_EXCL, which the file system
makes atomic across processes, and released by removing it. Ids stay in 1..101, the range ROS documents as
safe on Linux (higher ids can map DDS ports into the ephemeral range).
"""

from __future__ import annotations

import os
import random
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

LOCKS = Path(tempfile.gettempdir()) / "rotor_rig_ros_domains"
SAFE_IDS = range(1, 102)


def _try_claim(domain: int) -> bool:
    LOCKS.mkdir(exist_ok=True)
    try:
        fd = os.open(LOCKS / f"{domain}.lock", os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    return True


@contextmanager
def claimed_domain(preferred: int | None = None) -> Iterator[int]:
    """Hold a ROS domain id no other claimant holds: ``preferred`` if given (RuntimeError if it is held),
    else a random free one of 1..101."""
    if preferred is not None:
        if not _try_claim(preferred):
            raise RuntimeError(f"ROS domain {preferred} is in use ({LOCKS / f'{preferred}.lock'} exists)")
        domain = preferred
    else:
        ids = list(SAFE_IDS)
        random.SystemRandom().shuffle(ids)
        domain = next((d for d in ids if _try_claim(d)), None)
        if domain is None:
            raise RuntimeError(f"all ROS domain ids 1..101 are held (lock files in {LOCKS})")
    try:
        yield domain
    finally:
        (LOCKS / f"{domain}.lock").unlink(missing_ok=True)
