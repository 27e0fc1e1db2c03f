"""What a student reads about a run that did not reach its end: its verdict, and where its code was.

``failure_verdict`` turns how a run ended (``mapkit.grader.sandbox.monitor.SandboxRun``)
into a verdict and its message. A run stopped for time says which limit it
met and, when the run said where the submission's code was at that moment
(a stop frame), its file, line and function, with the submission's own
frames; paths name the student's files, not the sandbox's copy.

>>> from mapkit.core.run_facts import StackEntry
>>> print(stack_text((StackEntry("/tmp/submission/mapping.py", 57, "raytrace", "while x != x1:"),)))
your code was here (most recent call last):
  File "/tmp/submission/mapping.py", line 57, in raytrace
    while x != x1:
"""

from __future__ import annotations

from collections.abc import Sequence

from mapkit.core.run_facts import StackEntry
from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.monitor import RunStatus, SandboxRun

__all__ = ["STOPPED_RUNNING", "clean_paths", "failure_verdict", "stack_text"]

# How the message of a run the batch stopped begins: it was still running when the time for all cases ran out.
STOPPED_RUNNING = "still running"
_MEMORY_FRACTION = 0.9  # a crash at this share of the address space limit counts as out of memory


def clean_paths(text: str, run: SandboxRun, folder: str) -> str:
    """Tracebacks name the sandbox copy; show the student's own ``folder`` instead."""
    if run.hello is None:
        return text
    return text.replace(run.hello.workdir.rstrip("/") + "/", f"{folder}/")


def stack_text(stack: Sequence[StackEntry]) -> str:
    """The submission's frames as a traceback prints them."""
    lines = ["your code was here (most recent call last):"]
    for entry in stack:
        lines.append(f'  File "{entry.file}", line {entry.line}, in {entry.function}')
        if entry.code:
            lines.append(f"    {entry.code}")
    return "\n".join(lines)


def _scan_text(scan: int, lines: Sequence[int]) -> str:
    return f"scan {scan}" + (f" (log line {lines[scan]})" if 0 <= scan < len(lines) else "")


def _where(run: SandboxRun) -> str:
    """`` in raytrace (mapping.py, line 57)``: the innermost frame of the submission, if the run said."""
    if run.stop is None or not run.stop.stack:
        return ""
    inner = run.stop.stack[-1]
    return f" in {inner.function} ({inner.file}, line {inner.line})"


def _located(text: str, run: SandboxRun, unanswered: str) -> str:
    """``text``, then the submission's frames, or why there are none."""
    if run.stop is None:
        return f"{text}\n{unanswered}" if unanswered else text
    if not run.stop.stack:
        return f"{text}\nit was stopped outside your code (between scans, in the kit's runner)"
    return f"{text}\n{stack_text(run.stop.stack)}"


def _scan_overrun_text(run: SandboxRun, lines: Sequence[int]) -> str:
    assert run.overrun is not None
    scan = run.overrun.scan
    # A scan's own overrun names its scan; the watch leaves it out only for time outside the scans.
    on = _scan_text(scan, lines) if scan is not None else "the run, outside its scans"
    first = f"stopped on {on}{_where(run)}: {run.details}"
    reference_ms = config.REFERENCE_SECONDS_PER_SCAN * 1000
    note = (
        f"(the reference takes about {reference_ms:g} ms a scan. The course's grader limits only the whole case, "
        f"to {run.cpu_limit_s:g} s of CPU time here; this one stops a scan this slow to show where your code is, "
        "and --scan-limit 0 lets it run on)"
    )
    unanswered = (
        f"where it was is not known: it did not answer the grader within {config.SCAN_ANSWER_WAIT_S:g} s "
        "(one long call into a library, or code that replaces signal handlers, keeps it from answering)"
    )
    return _located(f"{first}\n{note}", run, unanswered)


def failure_verdict(run: SandboxRun, limits: Limits, lines: Sequence[int], folder: str) -> tuple[Verdict, str]:
    """The verdict of a run that did not reach its end, and its message; ``lines`` are the scans' log lines."""
    where = f" in {run.phase}" if run.phase else ""
    if run.status is RunStatus.TLE_SCAN and run.overrun is not None:
        verdict, message = Verdict.TLE, _scan_overrun_text(run, lines)
    elif run.status is RunStatus.TLE_CPU:
        inner = f"; your code was{_where(run)}" if _where(run) else ""
        verdict, message = Verdict.TLE, _located(f"{run.details}{where}{inner}", run, "")
    elif run.status in (RunStatus.TLE_CPU, RunStatus.TLE_WALL, RunStatus.TLE_SCAN):
        verdict, message = Verdict.TLE, f"{run.details}{where}"
    elif run.status is RunStatus.FAILED and run.fail is not None:
        if run.fail.kind == "memory":
            verdict, message = Verdict.MLE, f"ran out of memory (limit {limits.as_bytes // 2**20} MiB){where}"
        else:
            verdict, message = Verdict.RTE, f"failed{where}:\n{run.details}"
    elif run.status is RunStatus.SIGNALLED and (
        run.memory_limit_hit or run.max_rss_kib * 1024 >= _MEMORY_FRACTION * limits.as_bytes
    ):
        verdict, message = Verdict.MLE, f"ran out of memory (limit {limits.as_bytes // 2**20} MiB){where}"
    elif run.status is RunStatus.EXITED:
        verdict, message = Verdict.RTE, f"{run.details}; did the submission call os._exit()?"
    elif run.status is RunStatus.CANCELLED:
        # The batch stops a run only when the time for all the cases is over; an interrupt keeps no result.
        verdict, message = Verdict.TLE, f"{STOPPED_RUNNING}{where}"
    elif run.status is RunStatus.SANDBOX_ERROR:
        verdict, message = Verdict.JE, f"the sandbox could not run the submission; tell the course staff: {run.details}"
    else:
        verdict, message = Verdict.RTE, f"{run.details}{where}"
    return verdict, clean_paths(message, run, folder)
