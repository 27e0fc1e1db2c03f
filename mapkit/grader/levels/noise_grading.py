"""Grade one submission on one case of the noise level: run its ``CountingMapping``, score the map against the truth.

A noisy case runs in the sandbox like any case, but the child builds the
submission's ``CountingMapping`` (instantiated as ``Mapping`` is) and does
not inflate its map. The final map is scored against the case's truth
(``mapkit.grader.levels.noise_score``): ``config.NOISE_POINTS_PER_CASE`` from the counting
reference's F1 less the margin, none at or below the exact E/C solution's
F1 on the noisy run, linear in between, and none when any scan's update is
not valid (``ScanChecker``, against the case's ``touched_bounds.json``, as
for C). AC with every point, WA otherwise.

A submission that does not take the level on scores 0 with a message that
says how to: when no file of it names ``CountingMapping`` it is not even
run; when one names it but the module defines no such class, the child
says so (a ``missing`` fail). The truth stays in the grader's process, and
a hidden case shows its verdict and points only, unless ``reveal_hidden``.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.results import NoiseCaseResult, NoiseMaps
from mapkit.grader.judge.run_failure import failure_verdict
from mapkit.grader.judge.run_judging import REFUSED_HIDDEN, GradeSettings, refuses_hidden
from mapkit.grader.judge.score_texts import printable, updates_text
from mapkit.grader.judge.scoring import ScanChecker, UpdateSummary
from mapkit.grader.judge.submissions import Submission
from mapkit.grader.judge.suite import GradingCase
from mapkit.grader.levels.noise_score import NoiseScore, noise_points, points_text, score_noisy_map
from mapkit.grader.levels.noise_truth import NoiseBands
from mapkit.grader.sandbox.child_pool import ChildPool
from mapkit.grader.sandbox.monitor import RunStatus, SandboxRun
from mapkit.grader.sandbox.run import SubmissionFiles, run_in_sandbox
from mapping_assignment.submission import COUNTING_CLASS, MAIN_NAME

__all__ = [
    "NOT_TAKEN",
    "grade_noise_case",
    "names_counting_class",
    "noise_case_result",
    "noise_details",
]

NOT_TAKEN = (
    f"not taken: the submission defines no class {COUNTING_CLASS}, so the noise level (an extension, not part of "
    f"the total or the grade) scores 0. To take it on, add class {COUNTING_CLASS}(Mapping) to your {MAIN_NAME}: "
    f"the kit's mapping_assignment/{MAIN_NAME} holds its stub, whose docstring explains the idea step by step "
    "(count the hits and misses of every cell)."
)
_HINT = (
    f"count the hits and misses of every cell and trust a wall only after several hits (the docstring of "
    f"{COUNTING_CLASS} in the kit's {MAIN_NAME})"
)


def names_counting_class(files: SubmissionFiles) -> bool:
    """True when some file of the submission names ``CountingMapping``: only such a submission is run."""
    return any(COUNTING_CLASS.encode() in content for _, content in files.files)


def noise_case_result(
    case: GradingCase,
    verdict: Verdict,
    message: str,
    run: SandboxRun | None = None,
    points: float = 0.0,
    taken: bool = True,
    score: NoiseScore | None = None,
    updates_valid: bool | None = None,
    details: tuple[str, ...] = (),
    maps: NoiseMaps | None = None,
    hidden_policy: bool = False,
) -> NoiseCaseResult:
    """The result of a noisy ``case``; with ``hidden_policy`` a hidden case keeps its verdict and points only."""
    result = NoiseCaseResult(
        name=case.name,
        hidden=case.hidden,
        verdict=verdict,
        points=round(points, 2),
        max_points=config.NOISE_POINTS_PER_CASE,
        taken=taken,
        score=score,
        updates_valid=updates_valid,
        cpu_s=run.cpu_s if run is not None else 0.0,
        wall_s=run.wall_s if run is not None else 0.0,
        message=printable(message),
        details=tuple(printable(text) for text in details),
        output=printable(run.output) if run is not None else "",
        maps=maps,
        isolation=dict(run.isolation) if run is not None and run.isolation is not None else None,
    )
    if hidden_policy and case.hidden:
        return result._replace(
            message=f"{verdict.meaning} (hidden case: only the verdict and points are shown)",
            score=None,
            updates_valid=None,
            details=(),
            output="",
            maps=None,
        )
    return result


def noise_details(
    score: NoiseScore, bands: NoiseBands, updates: UpdateSummary, lines: Sequence[int], updates_valid: bool
) -> tuple[str, ...]:
    """What the student reads of a scored run: its scores, the points band, the movers, the updates."""
    full_at = bands.counting.f1 - config.NOISE_FULL_POINTS_MARGIN
    details = [
        f"noise: precision {score.precision:.3f}, recall {score.recall:.3f}, F1 {score.f1:.3f} "
        f"({score.predicted_occupied} cells occupied, {score.true_occupied} in the truth); full points from "
        f"F1 {full_at:.3f}, none at or below {bands.naive.f1:.3f} (the exact E/C solution's on this noisy run)"
    ]
    movers = (
        f"{score.trail_left_occupied} of the {score.trail_cells} cells a mover passed through left occupied"
        if score.trail_cells
        else "no mover passes through the free space of this case"
    )
    details.append(f"noise: {score.free_mapped_free:.1%} of the true free cells mapped free; {movers}")
    if not updates_valid:
        details.append(f"{updates_text(updates, lines)}; an invalid update scores 0 here, as for C")
    elif score.f1 <= bands.naive.f1:
        details.append(f"noise: the map is no better than the exact E/C solution's: {_HINT}")
    return tuple(details)


def _message(points: float, score: NoiseScore, updates_valid: bool) -> str:
    shown = f"{points_text(points)}/{config.NOISE_POINTS_PER_CASE} points"
    if not updates_valid:
        return f"F1 {score.f1:.3f}, but an update is not valid: {shown}"
    return f"F1 {score.f1:.3f}: {shown}"


def grade_noise_case(
    submission: Submission,
    case: GradingCase,
    settings: GradeSettings,
    cancel: threading.Event | None = None,
    children: ChildPool | None = None,
) -> NoiseCaseResult:
    """Run ``submission``'s ``CountingMapping`` on the noisy ``case`` and score its map against the truth."""
    truth = case.noise
    if truth is None:
        raise ValueError(f"{case.name}: not a case of the noise level (its expected/ holds no truth)")
    policy = not settings.reveal_hidden
    if submission.files is None:
        return noise_case_result(case, Verdict.RTE, submission.problem, hidden_policy=policy)
    if not names_counting_class(submission.files):
        return noise_case_result(case, Verdict.WA, NOT_TAKEN, taken=False, hidden_policy=policy)
    mode = settings.sandbox_mode()
    if refuses_hidden(case.hidden, mode, settings):
        refused = noise_case_result(case, Verdict.JE, REFUSED_HIDDEN)
        return refused._replace(isolation={"mode": mode.value})
    params = case.case.params
    checker = ScanChecker((params.height, params.width))
    run = run_in_sandbox(
        submission.files,
        case.case,
        params.width * params.height,
        checker.add,
        settings.limits,
        mode,
        cancel,
        children.take() if children is not None else None,
        mapping_class=COUNTING_CLASS,
        inflate=False,
    )
    if run.status is RunStatus.FAILED and run.fail is not None and run.fail.kind == "missing":
        return noise_case_result(case, Verdict.WA, NOT_TAKEN, run, taken=False, hidden_policy=policy)
    if run.status is not RunStatus.DONE or run.done is None:
        verdict, message = failure_verdict(run, settings.limits, case.lines, str(submission.folder))
        return noise_case_result(case, verdict, message, run, hidden_policy=policy)
    expected = case.expected
    updates = checker.summary(expected.touched_bounds)
    updates_valid = updates.invalid == 0 and updates.scans == len(expected.touched_bounds)
    final = checker.cells
    if final.shape != truth.truth.shape:
        message = f"update_map returned a {final.shape[1]}x{final.shape[0]} map, not the case's: 0 points"
        return noise_case_result(case, Verdict.WA, message, run, updates_valid=updates_valid, hidden_policy=policy)
    score = score_noisy_map(final, truth.truth, truth.dynamic)
    bands = truth.bands
    points = noise_points(score.f1, bands.naive.f1, bands.counting.f1) if updates_valid else 0.0
    points = round(points, 2)
    verdict = Verdict.AC if points == config.NOISE_POINTS_PER_CASE else Verdict.WA
    lines = [record.line for record in case.case.records]
    return noise_case_result(
        case,
        verdict,
        _message(points, score, updates_valid),
        run,
        points,
        score=score,
        updates_valid=updates_valid,
        details=noise_details(score, bands, updates, lines, updates_valid),
        maps=NoiseMaps(final.copy(), truth.truth, truth.dynamic),
        hidden_policy=policy,
    )
