"""A run's own uid: claimed while the run lasts, so two runs never share one, and given back after its clean-up."""

from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path

import pytest

from mapkit.grader.sandbox.jail import SandboxMode
from mapkit.grader.sandbox.run import discard_child, start_child
from mapkit.grader.sandbox.uid_claims import UID_CLAIMS_DIR, claim_uid, release

ROOT = os.geteuid() == 0


def _is_free(folder: Path, uid: int) -> bool:
    fd = os.open(folder / str(uid), os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    finally:
        os.close(fd)
    return True


def test_a_claimed_uid_is_drawn_again_and_freed_by_its_release(tmp_path: Path) -> None:
    draws = iter([200_007, 200_007, 200_007, 200_008])
    first = claim_uid(tmp_path, draw=lambda: next(draws))
    second = claim_uid(tmp_path, draw=lambda: next(draws))
    assert (first.uid, second.uid) == (200_007, 200_008)
    assert not _is_free(tmp_path, 200_007)
    release(first)
    assert _is_free(tmp_path, 200_007)
    release(second)


def test_claims_live_in_a_folder_only_root_enters(tmp_path: Path) -> None:
    folder = tmp_path / "claims"
    release(claim_uid(folder, draw=lambda: 200_009))
    assert folder.stat().st_mode & 0o777 == 0o700


@pytest.mark.skipif(not ROOT, reason="a uid of the run's own is given only when the grader is root")
@pytest.mark.parametrize("mode", [SandboxMode.DEDICATED_UID, SandboxMode.BUBBLEWRAP])
def test_a_started_child_holds_its_uid_until_it_is_discarded(mode: SandboxMode) -> None:
    if mode is SandboxMode.BUBBLEWRAP and shutil.which("bwrap") is None:
        pytest.skip("bubblewrap is not installed (apt install bubblewrap)")
    child = start_child(mode)
    try:
        assert child.uid is not None and child.uid_claim is not None
        assert not _is_free(UID_CLAIMS_DIR, child.uid)
    finally:
        discard_child(child)
    assert _is_free(UID_CLAIMS_DIR, child.uid)
