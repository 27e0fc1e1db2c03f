"""The cases to grade on, each with its expected outputs.

A case is a directory of ``testcases/`` (``case.txt``, ``case.json``,
``description.txt``, ``expected/``), a directory of such directories
(``testcases/public``), or a raw course log (``.txt``), whose expected
outputs are computed by the ``compute`` the caller gives: the reference's,
which only the staff's checkout has (``mapkit.grader.staff``); without it,
as in the student kit, only case directories are graded. Cases in a directory named in
``config.HIDDEN_SUITES`` are hidden.

A case whose ``expected/`` also holds the truth of a noisy run
(``mapkit.grader.levels.noise_truth``) is a case of the noise level: it is graded
with the submission's ``CountingMapping`` against that truth, apart from the
E/C totals. Its suites (``config.NOISE_SUITES``) are graded with ``--suite
noise``, and with every other suite too when ``config.NOISE_IN_ALL_SUITES``.
The truth stays in the grader's process: a run gets only the log and the
map's parameters (``mapkit.grader.sandbox.run``).

A log's expected outputs are computed on a background thread, one log
after the other, while the runs go on: a run needs them only when it is
scored. Everything that can be wrong with a case (its files, its format,
a grader without the reference) is still found by ``load_cases``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

from mapkit.core.case import EXPECTED_DIR, Case, CaseError, case_folders, find_case, is_case_folder, load_case
from mapkit.core.course_log import LogFormatError
from mapkit.core.expected import Expected, ExpectedError, read_expected
from mapkit.grader import config
from mapkit.grader.judge.errors import JudgeError
from mapkit.grader.levels.noise_score import NoiseBandError, noise_points
from mapkit.grader.levels.noise_truth import TRUTH_NAME, NoiseTruth, read_noise_truth

__all__ = [
    "SUITES",
    "ComputeExpected",
    "GradingCase",
    "SuiteError",
    "count_cases",
    "find_case_paths",
    "load_cases",
    "outputs_ready",
    "suite_folders",
]

SUITES = ("public", "hidden", "all", "noise")

ComputeExpected = Callable[[Case], Expected]


class SuiteError(JudgeError):
    """The cases cannot be loaded; the message names the path and what to fix."""


class GradingCase(NamedTuple):
    name: str
    case: Case
    outputs: Future[Expected]  # already done for a case directory; computed in the background for a log
    hidden: bool
    digest: str  # hash of every file of the case
    noise: NoiseTruth | None = None  # the truth a case of the noise level is scored against

    @property
    def expected(self) -> Expected:
        """The expected outputs; waits for them while they are being computed."""
        return self.outputs.result()

    @property
    def lines(self) -> list[int]:
        return [record.line for record in self.case.records]


def count_cases(folder: Path) -> int:
    """How many case directories ``folder`` holds (0 when it is no folder)."""
    return len(case_folders(folder))


def suite_folders(suite: str, noise: bool | None = None) -> tuple[str, ...]:
    """The folders of ``testcases/`` that ``suite`` grades; ``noise`` (default: the config's switch) adds the noisy.

    >>> suite_folders("all", noise=False), suite_folders("noise"), suite_folders("hidden", noise=True)
    (('public', 'hidden'), ('noise_public', 'noise_hidden'), ('hidden', 'noise_hidden'))
    """
    with_noise = config.NOISE_IN_ALL_SUITES if noise is None else noise
    public, hidden = config.NOISE_SUITES
    if suite == "noise":
        return config.NOISE_SUITES
    course = {"public": ("public",), "hidden": ("hidden",), "all": ("public", "hidden")}[suite]
    noisy = {"public": (public,), "hidden": (hidden,), "all": config.NOISE_SUITES}[suite]
    return course + noisy if with_noise else course


def find_case_paths(paths: Sequence[Path] | None, suite: str, testcases: Path, noise: bool | None = None) -> list[Path]:
    """The case paths named by ``--cases`` or, without it, those of ``suite`` under ``testcases``.

    ``noise`` is ``suite_folders``'s: False keeps to the course's own cases whatever the config says.
    """
    if paths:
        found: list[Path] = []
        for given in paths:
            try:
                path = find_case(given, testcases)  # a public case may be given by its name alone
            except CaseError as error:
                raise SuiteError(str(error)) from None
            if is_case_folder(path) or path.is_file():
                found.append(path)
            elif path.is_dir():
                inner = case_folders(path)
                if not inner:
                    raise SuiteError(f"{path}: holds no case directory (a directory with case.txt)")
                found.extend(inner)
            else:
                raise SuiteError(f"{path}: no such case (give a case directory, a suite directory or a .txt log)")
        return found
    suites = suite_folders(suite, noise)
    found = []
    for name in suites:
        folder = testcases / name
        if folder.is_dir():
            found.extend(case_folders(folder))
    if not found:
        raise SuiteError(
            f"{testcases}: no {suite} cases in {', '.join(str(testcases / s) for s in suites)}; give --cases"
        )
    return found


def _digest(path: Path) -> str:
    hasher = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    for file in files:
        hasher.update(str(file.relative_to(path) if path.is_dir() else file.name).encode() + b"\0")
        hasher.update(file.read_bytes())
    return hasher.hexdigest()


def outputs_ready(expected: Expected) -> Future[Expected]:
    """``expected`` as the ``outputs`` of a ``GradingCase`` (a future that is already done)."""
    future: Future[Expected] = Future()
    future.set_result(expected)
    return future


def _read_outputs(expected_dir: Path, case: Case) -> Future[Expected]:
    expected = read_expected(expected_dir)
    shape = (case.params.height, case.params.width)
    for name in ("e_map", "c_map", "inflated"):
        if getattr(expected, name).shape != shape:
            raise SuiteError(f"{expected_dir}: {name} is not {case.params.width}x{case.params.height}; regenerate it")
    if len(expected.touched_bounds) != len(case.records):
        raise SuiteError(
            f"{expected_dir}: bounds for {len(expected.touched_bounds)} scans, the log has {len(case.records)}; "
            "regenerate the expected outputs"
        )
    return outputs_ready(expected)


def _read_truth(expected_dir: Path, case: Case) -> NoiseTruth:
    truth = read_noise_truth(expected_dir)
    shape = (case.params.height, case.params.width)
    if truth.truth.shape != shape:
        raise SuiteError(f"{expected_dir / TRUTH_NAME}: not {case.params.width}x{case.params.height}; regenerate it")
    bands = truth.bands
    try:
        noise_points(bands.counting.f1, bands.naive.f1, bands.counting.f1)
    except NoiseBandError as error:
        raise SuiteError(f"{expected_dir}: {error}") from None
    return truth


def _load(path: Path, background: ThreadPoolExecutor, compute: ComputeExpected | None) -> GradingCase:
    case = load_case(path)
    expected_dir = path / EXPECTED_DIR
    if path.is_dir() and expected_dir.is_dir():
        outputs = _read_outputs(expected_dir, case)
    elif compute is None:
        raise ExpectedError(
            f"{case.path}: this copy of the grader has no reference solution, so it grades only case "
            "directories that hold their expected outputs (expected/)"
        )
    else:
        outputs = background.submit(compute, case)
    hidden = path.is_dir() and path.parent.name in config.HIDDEN_SUITES
    noise = _read_truth(expected_dir, case) if (expected_dir / TRUTH_NAME).is_file() else None
    return GradingCase(case.name, case, outputs, hidden, _digest(path), noise)


def load_cases(paths: Sequence[Path], compute: ComputeExpected | None = None) -> list[GradingCase]:
    """Load every case; raises ``SuiteError`` naming the first that cannot be read.

    A case without ``expected/`` (a raw log) gets its outputs from ``compute``
    (the reference's, from ``mapkit.grader.staff``), on a background thread.
    """
    cases = []
    background = ThreadPoolExecutor(max_workers=1, thread_name_prefix="expected-outputs")
    try:
        for path in paths:
            try:
                cases.append(_load(path, background, compute))
            except (CaseError, LogFormatError, ExpectedError, ValueError, OSError) as error:
                raise SuiteError(f"cannot read case {path}: {error}") from None
    except BaseException:
        background.shutdown(wait=False, cancel_futures=True)
        raise
    background.shutdown(wait=False)  # its thread ends when the last log's outputs are computed
    seen: dict[str, int] = {}
    renamed = []
    for grading_case in cases:
        count = seen.get(grading_case.name, 0)
        seen[grading_case.name] = count + 1
        if count:
            grading_case = grading_case._replace(name=f"{grading_case.name}-{count + 1}")
        renamed.append(grading_case)
    return renamed
