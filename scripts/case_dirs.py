"""Writing a generated case directory: all of it or nothing, and its ``case.json``."""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from mapkit.core.case import COURSE_PARAMS, MapParams

__all__ = ["build_case_directory", "params_json"]

_Made = TypeVar("_Made")


def params_json(params: MapParams) -> str:
    """The ``case.json`` of a case on the map ``params``: only what differs from the course's map.

    >>> params_json(COURSE_PARAMS._replace(width=260))
    '{\\n  "width": 260\\n}\\n'
    """
    changed = {key: value for key, value in params._asdict().items() if COURSE_PARAMS._asdict()[key] != value}
    return json.dumps(changed, indent=2) + "\n"


def build_case_directory(final: Path, make: Callable[[Path], _Made]) -> _Made:
    """Run ``make`` on a fresh folder beside ``final``, then put it in ``final``'s place; returns what ``make`` did.

    A failure leaves ``final`` as it was and no folder behind.
    """
    final.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    try:
        result = make(staging)
        _replace_directory(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return result


def _replace_directory(new: Path, final: Path) -> None:
    new.chmod(0o755)
    if final.exists():
        old = final.with_name(f".{final.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        final.rename(old)
        new.rename(final)
        shutil.rmtree(old)
    else:
        new.rename(final)
