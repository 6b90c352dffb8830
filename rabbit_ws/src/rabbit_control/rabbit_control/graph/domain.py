"""ROS_DOMAIN_ID allocation so concurrent runs and tests never cross.

A domain is held by an exclusive, non-blocking ``flock`` on a file in the system's temp
directory (``rabbit-ros-domain-<id>.lock``); the lock dies with the process, so a
crashed run never leaks its domain. A ROS_DOMAIN_ID already set in the environment is
honoured (an outside tool may be listening on it).
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import random
import tempfile
from typing import Iterator

from rabbit_description.errors import RabbitError

# Fast DDS maps a domain to UDP ports 7400 + 250 * id; ids above 232 overflow the range.
DOMAIN_RANGE = range(101, 232)


@contextlib.contextmanager
def allocate_domain_id(*, honour_environment: bool = False) -> Iterator[int]:
    if honour_environment and os.environ.get("ROS_DOMAIN_ID", "").strip():
        yield int(os.environ["ROS_DOMAIN_ID"])
        return
    candidates = list(DOMAIN_RANGE)
    # a fresh order each time: consecutive runs of one process (tests) rarely reuse a domain, so a
    # participant a previous run left behind cannot reach the next one
    random.SystemRandom().shuffle(candidates)
    for domain in candidates:
        path = os.path.join(tempfile.gettempdir(), f"rabbit-ros-domain-{domain}.lock")
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        try:
            yield domain
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        return
    raise RabbitError(f"no free ROS_DOMAIN_ID in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1}: "
                      "too many RABBIT runs at once on this machine")
