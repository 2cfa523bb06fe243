"""A ROS_DOMAIN_ID of this process's own, held by a lock file for the process's lifetime.

The test sessions, the benchmarks and any other run that must never see another rig on the same machine take
the first free domain of 120..229 (``$TMPDIR/tifs-ros-domains/<id>.lock``, flock). The lock goes with the
process, so a killed run frees its domain.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

FIRST, COUNT = 120, 110  # domains 120..229: clear of the default 0 and of the ids users pick by hand
_held: dict[int, object] = {}  # domain -> open lock file (kept open: the lock lasts as long as the process)


def lock_dir() -> Path:
    return Path(os.environ.get("TMPDIR", "/tmp")) / "tifs-ros-domains"


def take_domain() -> int:
    """Lock the first free domain id in 120..229, starting from one that depends on the pid (so parallel runs
    rarely contend for the same file), and return it. The same process asking again gets its own domain back."""
    if _held:
        return next(iter(_held))
    d = lock_dir()
    d.mkdir(parents=True, exist_ok=True)
    start = os.getpid() % COUNT
    for i in range(COUNT):
        domain = FIRST + (start + i) % COUNT
        handle = open(d / f"{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _held[domain] = handle
        return domain
    raise RuntimeError(f"no free ROS_DOMAIN_ID in {FIRST}..{FIRST + COUNT - 1} (locks in {d})")
