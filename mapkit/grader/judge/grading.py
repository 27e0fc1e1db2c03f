"""Grade one submission on one case: run it in the sandbox, score it, say what happened.

The verdict comes from how the run ended (``mapkit.grader.sandbox.run``) and, for a
run that reached the end, from its points (``mapkit.grader.judge.scoring``): AC with
every point, WA otherwise; a run that did not reach the end scores 0.
Hidden cases keep their details to themselves unless ``reveal_hidden``.
A public case's run is also recorded scan by scan from the frames the
checks accept (``ScanChecker``'s history): with the reference's changes a
failed case names its first difference, and with ``replays`` it keeps the
run for its replay page (only then: a class's results stay small).
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable

from mapkit.core.run_facts import ScanFrame
from mapkit.core.safe_text import shown
from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.results import AnyCaseResult, CaseMaps, CaseResult, Detail
from mapkit.grader.judge.run_failure import failure_verdict
from mapkit.grader.judge.run_judging import REFUSED_HIDDEN, GradeSettings, refuses_hidden
from mapkit.grader.judge.score_texts import (
    check_details,
    first_difference_found,
    printable,
    replay_input,
    score_summary,
)
from mapkit.grader.judge.scoring import Checks, MapScore, ScanChecker, score_maps
from mapkit.grader.judge.submissions import Submission
from mapkit.grader.judge.suite import GradingCase
from mapkit.grader.levels.noise_grading import grade_noise_case, noise_case_result
from mapkit.grader.sandbox.child_pool import ChildPool
from mapkit.grader.sandbox.monitor import RunStatus, SandboxRun
from mapkit.grader.sandbox.run import run_in_sandbox
from mapping_assignment.replay import MAX_RECORDED_CHANGES, ReplayInput

__all__ = [
    "REFUSED_HIDDEN",
    "GradeSettings",
    "ScanProgress",
    "case_result",
    "grade_case",
    "judge_error",
    "unscored_result",
]

_NOT_RUN = Checks(None, None, None)
# Told after every scan a run reports: the scans reported so far and the case's number of scans.
ScanProgress = Callable[[int, int], None]


def case_result(
    case: GradingCase,
    verdict: Verdict,
    message: str,
    run: SandboxRun | None = None,
    score: MapScore | None = None,
    details: tuple[Detail, ...] = (),
    maps: CaseMaps | None = None,
    replay: ReplayInput | None = None,
) -> CaseResult:
    """The result of ``case`` from what is known of it: no run and no score mean 0 points and nothing checked.

    The hidden-case policy is not applied here: a caller whose ``message``
    says nothing of the case (the deadline's, say) may show it as it is.
    """
    e, c = (score.e, score.c) if score is not None else (0, 0)
    return CaseResult(
        name=case.name,
        hidden=case.hidden,
        verdict=verdict,
        e=e,
        c=c,
        points=e + c,
        max_points=config.POINTS_PER_CASE,
        checks=score.checks if score is not None else _NOT_RUN,
        cpu_s=run.cpu_s if run is not None else 0.0,
        wall_s=run.wall_s if run is not None else 0.0,
        message=printable(message),
        details=tuple(detail._replace(text=printable(detail.text)) for detail in details),
        output=printable(run.output_summary) if run is not None else "",
        maps=maps,
        isolation=dict(run.isolation) if run is not None and run.isolation is not None else None,
        replay=replay,
    )


def _result(
    case: GradingCase,
    verdict: Verdict,
    message: str,
    settings: GradeSettings,
    run: SandboxRun | None = None,
    score: MapScore | None = None,
    details: tuple[Detail, ...] = (),
    maps: CaseMaps | None = None,
    replay: ReplayInput | None = None,
) -> CaseResult:
    result = case_result(case, verdict, message, run, score, details, maps, replay)
    if case.hidden and not settings.reveal_hidden:
        return result._replace(
            message=f"{verdict.meaning} (hidden case: only the verdict and points are shown)",
            checks=_NOT_RUN,
            details=(),
            output="",
            maps=None,
            replay=None,
        )
    return result


def unscored_result(case: GradingCase, verdict: Verdict, message: str) -> AnyCaseResult:
    """The result of ``case`` at its level (E/C or noise) without a run or a score: 0 points, as ``message`` says."""
    if case.noise is not None:
        return noise_case_result(case, verdict, message)
    return case_result(case, verdict, message)


def judge_error(case: GradingCase, settings: GradeSettings, error: BaseException) -> AnyCaseResult:
    """The result of a case on which the grader itself failed."""
    text = "".join(traceback.format_exception(type(error), error, error.__traceback__)).rstrip()
    message = f"the grader failed on this case; tell the course staff:\n{text}"
    if case.noise is not None:
        return noise_case_result(case, Verdict.JE, message, hidden_policy=not settings.reveal_hidden)
    return _result(case, Verdict.JE, message, settings)


def grade_case(
    submission: Submission,
    case: GradingCase,
    settings: GradeSettings,
    cancel: threading.Event | None = None,
    progress: ScanProgress | None = None,
    children: ChildPool | None = None,
) -> AnyCaseResult:
    """Run ``submission`` on ``case`` and judge it; a grader failure becomes a JE result.

    A case of the noise level is judged by ``mapkit.grader.levels.noise_grading``, its
    result a ``NoiseCaseResult``. ``progress`` is told of every scan the
    run reports; the run takes its child from ``children`` when given
    (``mapkit.grader.sandbox.child_pool``).
    """
    try:
        if case.noise is not None:
            return grade_noise_case(submission, case, settings, cancel, children)
        return _grade(submission, case, settings, cancel, progress, children)
    except Exception as error:
        return judge_error(case, settings, error)


def _grade(
    submission: Submission,
    case: GradingCase,
    settings: GradeSettings,
    cancel: threading.Event | None,
    progress: ScanProgress | None,
    children: ChildPool | None,
) -> CaseResult:
    if submission.files is None:
        return _result(case, Verdict.RTE, submission.problem, settings)
    mode = settings.sandbox_mode()
    if refuses_hidden(case.hidden, mode, settings):
        refused = _result(case, Verdict.JE, REFUSED_HIDDEN, settings)
        return refused._replace(message=REFUSED_HIDDEN, isolation={"mode": mode.value})
    params = case.case.params
    shape = (params.height, params.width)
    # Recorded for a replay or a first difference, which hidden cases never show.
    outputs = case.outputs
    ships_changes = outputs.done() and outputs.exception() is None and outputs.result().changes is not None
    recording = not case.hidden and (settings.replays or ships_changes)
    checker = ScanChecker(shape, history=MAX_RECORDED_CHANGES if recording else 0)
    scans = len(case.case.records)

    def take_scan(frame: ScanFrame) -> None:
        checker.add(frame)
        if progress is not None:
            progress(checker.scans, scans)

    run = run_in_sandbox(
        submission.files,
        case.case,
        params.width * params.height,
        take_scan,
        settings.limits,
        mode,
        cancel,
        children.take() if children is not None else None,
    )
    title = shown(f"{submission.name}: {submission.path.name} on {case.name}")
    if run.status is not RunStatus.DONE or run.done is None:
        verdict, message = failure_verdict(run, settings.limits, case.lines, str(submission.folder))
        note = f"partial: {verdict.value} ({verdict.meaning}) after {checker.scans} scans; this replay shows them"
        replay = _replay(case, checker, title, [note]) if settings.replays else None
        return _result(case, verdict, message, settings, run, replay=replay)
    inflated = run.done.inflated
    expected = case.expected  # a computed case's outputs may have been computed while the run went on
    updates = checker.summary(expected.touched_bounds)
    score = score_maps(expected, checker.cells, inflated, updates, run.done.inflated_error)
    points = score.e + score.c
    verdict = Verdict.AC if points == config.POINTS_PER_CASE else Verdict.WA
    first = None
    recorded = checker.recorded()
    if verdict is Verdict.WA and expected.changes is not None and recorded is not None:
        first = first_difference_found(case.case, expected.changes, recorded, updates.first)
    details = check_details(score, case.lines, first.detail if first is not None else None)
    message = score_summary(score)
    maps = replay = None
    if verdict is Verdict.WA:
        focus = first.cell if first is not None else None
        maps = CaseMaps(expected.c_map, checker.cells.copy(), expected.inflated, inflated, focus)
        replay = _replay(case, checker, title, []) if settings.replays else None
    return _result(case, verdict, message, settings, run, score, details, maps, replay)


def _replay(case: GradingCase, checker: ScanChecker, title: str, notes: list[str]) -> ReplayInput | None:
    """The replay of what ``checker`` recorded; ``None`` for a hidden case or a run that reported no scan."""
    recorded = checker.recorded()
    if recorded is None or not recorded.scans or not case.outputs.done() or case.outputs.exception() is not None:
        return None
    expected = case.expected
    problems = checker.problems(expected.touched_bounds)
    if checker.history is not None and checker.history.stopped:
        notes = [*notes, checker.history.stopped]
    return replay_input(case.case, title, recorded, checker.rectangles, expected.changes, problems, notes)
