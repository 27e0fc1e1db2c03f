"""What every graded run shares, at either level: the settings, and the verdict of a run that did not finish.

``grader.grading`` judges the runs of the course's E/C cases and
``grader.noise_grading`` those of the noise level; both start a run the
same way, refuse a hidden case where no sandbox runs, and read a run that
did not reach its end the same way (``failure_verdict``).
"""

from __future__ import annotations

from typing import NamedTuple

from . import config
from .jail import SandboxMode, choose_mode, requested_mode
from .limits import Limits
from .monitor import RunStatus, SandboxRun
from .sandbox import PACKAGE_ROOT
from .submissions import Submission
from .verdict import Verdict

__all__ = ["REFUSED_HIDDEN", "GradeSettings", "clean_paths", "failure_verdict", "refuses_hidden"]

REFUSED_HIDDEN = (
    "refused: hidden cases are not graded without a sandbox (bubblewrap cannot run here and the grader "
    "is not root); install bubblewrap (apt install bubblewrap), or pass --unsandboxed to grade them anyway"
)
_MEMORY_FRACTION = 0.9  # a crash at this share of the address space limit counts as out of memory


class GradeSettings(NamedTuple):
    limits: Limits = Limits()
    reveal_hidden: bool = config.REVEAL_HIDDEN_DETAILS
    secret_paths: tuple[str, ...] = ()  # what a dedicated-uid run must be unable to read (checked before grading)
    sandbox: SandboxMode | None = None  # None: the strongest mode that works here (``sandbox_mode``)
    unsandboxed_hidden: bool = False  # grade hidden cases even without a sandbox (--unsandboxed)
    replays: bool = False  # keep each failed public case's run for its replay page (--feedback)

    def sandbox_mode(self) -> SandboxMode:
        """The mode runs use: ``sandbox``, else $GRADER_SANDBOX, else the strongest that works here."""
        if self.sandbox is not None:
            return self.sandbox
        return choose_mode(requested_mode(), PACKAGE_ROOT).mode

    def describe(self) -> str:
        """The settings that change a result, for the rerun key."""
        return repr((tuple(self.limits), self.reveal_hidden, self.sandbox_mode().value, self.unsandboxed_hidden))


def refuses_hidden(hidden: bool, mode: SandboxMode, settings: GradeSettings) -> bool:
    """True when a hidden case must not run in ``mode``: no sandbox, and no --unsandboxed."""
    return hidden and mode is SandboxMode.UNSANDBOXED and not settings.unsandboxed_hidden


def failure_verdict(run: SandboxRun, limits: Limits) -> tuple[Verdict, str]:
    """The verdict of a run that did not reach its end, and what to say of it."""
    where = f" in {run.phase}" if run.phase else ""
    if run.status in (RunStatus.TLE_CPU, RunStatus.TLE_WALL):
        return Verdict.TLE, f"{run.details}{where}"
    if run.status is RunStatus.FAILED and run.fail is not None:
        if run.fail.kind == "memory":
            return Verdict.MLE, f"ran out of memory (limit {limits.as_bytes // 2**20} MiB){where}"
        return Verdict.RTE, f"failed{where}:\n{run.details}"
    if run.status is RunStatus.SIGNALLED and (
        run.memory_limit_hit or run.max_rss_kib * 1024 >= _MEMORY_FRACTION * limits.as_bytes
    ):
        return Verdict.MLE, f"ran out of memory (limit {limits.as_bytes // 2**20} MiB){where}"
    if run.status is RunStatus.EXITED:
        return Verdict.RTE, f"{run.details}; did the submission call os._exit()?"
    if run.status is RunStatus.SANDBOX_ERROR:
        return Verdict.JE, f"the sandbox could not run the submission; tell the course staff: {run.details}"
    return Verdict.RTE, f"{run.details}{where}"


def clean_paths(text: str, run: SandboxRun, submission: Submission) -> str:
    """Tracebacks name the sandbox copy; show the student's own path instead."""
    if run.hello is None:
        return text
    return text.replace(run.hello.workdir.rstrip("/") + "/", f"{submission.folder}/")
