"""The grader's results: one per case, one per submission.

``CaseResult`` carries what is shown and recorded (its text already
follows the hidden-case policy); ``CaseMaps`` the maps behind a failed
public case, for pictures, and ``replay`` its run scan by scan, for the
replay page; neither is ever written to a record. A case of the noise
level has a ``NoiseCaseResult`` instead (its maps for pictures:
``NoiseMaps``), kept in the submission's ``noise``, apart from the E/C
``cases``, so the totals and the grade are the course's alone.

A case's details are ``Detail`` lines, each under the check it explains
(``CheckName``), so a renderer picks a level's lines by key, never by
reading the text:

>>> from mapkit.grader.judge.scoring import Checks
>>> details = (Detail(CheckName.OCCUPIED, "E: 3 cells"), Detail(CheckName.MAP, "map: 3 cells"))
>>> checks = Checks(False, True, True)
>>> case = CaseResult("room", False, Verdict.WA, 0, 0, 0, config.POINTS_PER_CASE, checks, 1.0, 1.0, "", details)
>>> case.detail_lines("E"), case.detail_lines("C"), case.detail_lines()
(('E: 3 cells',), ('map: 3 cells',), ('E: 3 cells', 'map: 3 cells'))
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np

from mapkit.core.verdict import Verdict
from mapkit.grader import config
from mapkit.grader.judge.scoring import Checks
from mapkit.grader.levels.noise_score import NoiseScore

if TYPE_CHECKING:
    from mapping_assignment.replay import ReplayInput

__all__ = [
    "AnyCaseResult",
    "CaseMaps",
    "CaseResult",
    "CheckName",
    "Detail",
    "Level",
    "NoiseCaseResult",
    "NoiseMaps",
    "SubmissionResult",
]

Level = Literal["E", "C"]


class CheckName(str, Enum):
    """What a case is checked for: the E level's occupied cells, then the C level's three checks (``Checks``)."""

    OCCUPIED = "occupied"
    MAP = "map"
    UPDATES = "updates"
    INFLATED = "inflated"

    @property
    def level(self) -> Level:
        """The level whose points the check decides."""
        return "E" if self is CheckName.OCCUPIED else "C"


class Detail(NamedTuple):
    """One line explaining why ``check`` failed."""

    check: CheckName
    text: str


class CaseMaps(NamedTuple):
    expected_map: np.ndarray  # the reference's C-level map
    got_map: np.ndarray
    expected_inflated: np.ndarray
    got_inflated: np.ndarray | None
    focus: tuple[int, int] | None = None  # the cell (x, y) of the first difference, which the zoomed pictures show


class CaseResult(NamedTuple):
    name: str
    hidden: bool
    verdict: Verdict
    e: int
    c: int
    points: int
    max_points: int
    checks: Checks
    cpu_s: float  # CPU seconds of the run, as the kernel counted them
    wall_s: float
    message: str  # one line, or a traceback
    details: tuple[Detail, ...] = ()  # what failed and where (public cases), in the order of ``CheckName``
    output: str = ""  # what the submission printed, or how much and its last lines (public cases)
    maps: CaseMaps | None = None
    isolation: dict[str, object] | None = None  # what the sandbox reported; not part of the record
    replay: ReplayInput | None = None  # a failed public case's run scan by scan; not part of the record

    def detail_lines(self, level: Level | None = None) -> tuple[str, ...]:
        """The text of the details, or of those about ``level``'s checks."""
        return tuple(detail.text for detail in self.details if level is None or detail.check.level == level)

    def check_lines(self, check: CheckName) -> tuple[str, ...]:
        """The text of the details about ``check``."""
        return tuple(detail.text for detail in self.details if detail.check is check)


class NoiseMaps(NamedTuple):
    got_map: np.ndarray  # the final map of the submission's CountingMapping
    truth: np.ndarray  # the C-level reference map of the noise-free twin
    dynamic: np.ndarray  # bool [y, x]: the cells a mover passed through


class NoiseCaseResult(NamedTuple):
    """The result of one case of the noise level (``mapkit.grader.levels.noise_grading``)."""

    name: str
    hidden: bool
    verdict: Verdict
    points: float  # 0 to max_points, rounded to 2 decimals
    max_points: int
    taken: bool  # the submission has a CountingMapping (False: it scores 0 and is told how to take the level on)
    score: NoiseScore | None  # against the truth; None when not scored, or a hidden case
    updates_valid: bool | None  # None when not checked, or a hidden case
    cpu_s: float
    wall_s: float
    message: str
    details: tuple[str, ...] = ()  # the scores and what failed (public cases)
    output: str = ""  # what the submission printed, cut (public cases)
    maps: NoiseMaps | None = None  # for the pictures of a public case; not part of the record
    isolation: dict[str, object] | None = None  # not part of the record


AnyCaseResult = CaseResult | NoiseCaseResult


class SubmissionResult(NamedTuple):
    submission: str  # the student's name
    path: str  # the mapping file graded
    key: str  # hash of the submission, the cases and the grader's settings
    cases: tuple[CaseResult, ...]  # the course's E/C cases
    sandbox: dict[str, object]  # how the runs were isolated (from the first run that started)
    reused: bool = False  # read back from an earlier run's record
    noise: tuple[NoiseCaseResult, ...] = ()  # the cases of the noise level, outside the total and the grade

    @property
    def all_cases(self) -> tuple[CaseResult | NoiseCaseResult, ...]:
        """The E/C cases, then those of the noise level."""
        return (*self.cases, *self.noise)

    @property
    def total(self) -> int:
        return sum(case.points for case in self.cases)

    @property
    def max(self) -> int:
        return sum(case.max_points for case in self.cases)

    @property
    def grade(self) -> str:
        return config.grade_for(self.total, len(self.cases))

    @property
    def noise_total(self) -> float:
        return round(sum(case.points for case in self.noise), 2)

    @property
    def noise_max(self) -> int:
        return sum(case.max_points for case in self.noise)

    @classmethod
    def of_cases(
        cls, submission: str, path: str, key: str, results: Sequence[AnyCaseResult], sandbox: dict[str, object]
    ) -> SubmissionResult:
        """The result of the cases ``results``, in their order, each at its level."""
        course = tuple(result for result in results if isinstance(result, CaseResult))
        noise = tuple(result for result in results if isinstance(result, NoiseCaseResult))
        return cls(submission, path, key, course, sandbox, noise=noise)
