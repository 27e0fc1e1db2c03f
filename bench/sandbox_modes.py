"""The two sandbox modes the bench compares: the bubblewrap jail, and no sandbox as the baseline.

The jail's cost is its figures minus the baseline's, measured in the same run.
Where bubblewrap cannot start a jail (not installed, user namespaces not
allowed), ``bubblewrap_problem`` says why and the bench measures the
baseline alone, its jail rows saying so.
"""

from __future__ import annotations

import shutil
import subprocess

from mapkit.grader.sandbox.jail import SandboxMode, choose_mode
from mapkit.grader.sandbox.run import PACKAGE_ROOT

__all__ = ["BASELINE", "JAIL", "bubblewrap_problem", "bubblewrap_version", "grade_options", "mode_label"]

JAIL = SandboxMode.BUBBLEWRAP
BASELINE = SandboxMode.UNSANDBOXED


def bubblewrap_problem() -> str:
    """'' when a jail runs here; else the grader's own words on why not (what ``--sandbox bubblewrap`` prints)."""
    try:
        choose_mode(JAIL.value, PACKAGE_ROOT)
    except (RuntimeError, PermissionError) as error:
        return str(error)
    return ""


def bubblewrap_version() -> str:
    """What ``bwrap --version`` says, e.g. "bubblewrap 0.8.0"; "" when it cannot say."""
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        return ""
    try:
        said = subprocess.run([bwrap, "--version"], capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return ""
    return said.stdout.strip()


def grade_options(mode: SandboxMode) -> list[str]:
    """The ``python -m mapkit.grader grade`` options that make every run of a class use ``mode``.

    >>> grade_options(BASELINE)
    ['--sandbox', 'unsandboxed', '--unsandboxed']
    """
    # Without --unsandboxed the baseline would refuse the hidden cases (JE, no run at all) and look fast.
    return ["--sandbox", mode.value, *(["--unsandboxed"] if mode is SandboxMode.UNSANDBOXED else [])]


def mode_label(mode: SandboxMode) -> str:
    """How the table names ``mode``.

    >>> mode_label(JAIL), mode_label(BASELINE)
    ('in the bubblewrap jail', 'unsandboxed')
    """
    return "in the bubblewrap jail" if mode is SandboxMode.BUBBLEWRAP else mode.value
