"""A run's own uid: drawn at random from ``config.SANDBOX_UID_RANGE`` and claimed with a lock, so no two runs share one.

Two runs on one machine (of one grader or of two) may draw the same number;
each claims its draw with an exclusive ``flock`` on a file named after it,
in a folder only root can enter, and draws again while that lock is taken.
The kernel drops a lock when its descriptor closes, so a grader that dies
leaves no claim behind. A run keeps its claim until its clean-up is done:
the uid's processes killed, its files and IPC objects removed.

>>> import tempfile
>>> folder = Path(tempfile.mkdtemp())
>>> draws = iter([200_001, 200_001, 200_002])
>>> first = claim_uid(folder, draw=lambda: next(draws))
>>> second = claim_uid(folder, draw=lambda: next(draws))
>>> first.uid, second.uid
(200001, 200002)
>>> release(first), release(second)
(None, None)
"""

from __future__ import annotations

import fcntl
import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from mapkit.grader import config

__all__ = ["UID_CLAIMS_DIR", "UidClaim", "claim_uid", "release"]

UID_CLAIMS_DIR = Path("/run/grader-uid-claims")  # root's alone (0700): no run can take or hold a claim
_MAX_DRAWS = 1000


class UidClaim(NamedTuple):
    uid: int
    fd: int  # held open while the uid is the run's


def _random_uid() -> int:
    return secrets.SystemRandom().randrange(*config.SANDBOX_UID_RANGE)


def claim_uid(folder: Path = UID_CLAIMS_DIR, draw: Callable[[], int] = _random_uid) -> UidClaim:
    """A uid no other run holds now, with its claim; ``RuntimeError`` when none could be claimed."""
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    for _ in range(_MAX_DRAWS):
        uid = draw()
        fd = os.open(folder / str(uid), os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        return UidClaim(uid, fd)
    raise RuntimeError(f"no free uid in {_MAX_DRAWS} draws from {config.SANDBOX_UID_RANGE}; too many runs at once")


def release(claim: UidClaim | None) -> None:
    """Give the uid back (the lock file stays: removing it could let two runs lock two files of one name)."""
    if claim is not None:
        os.close(claim.fd)
