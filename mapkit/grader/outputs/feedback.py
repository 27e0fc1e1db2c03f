"""What a student gets beside the table: pictures and replays of the cases a submission failed.

The texts of a result (its message and details) were written by its level
(``mapkit.grader.levels``). Pictures (``--feedback DIR``) are the level's
too, drawn by it into ``DIR/<submission>/<case>/``: the course's level
draws the expected map, the submission's and their difference, the noise
level the final map against the truth. A failed public case also gets
``replay.html``, its run scan by scan beside the reference's
(``mapping_assignment.replay``), whatever its level.
The table a student reads first is ``mapkit.grader.outputs.table``'s.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from mapkit.core.safe_text import safe_file_name
from mapkit.grader.judge.results import CaseResult, SubmissionResult
from mapkit.grader.levels.registry import level_named
from mapping_assignment.replay import REPLAY_NAME, write_replay

__all__ = ["Drawn", "feedback_folder", "write_pictures", "write_replays"]


class Drawn(NamedTuple):
    """The pictures of one case."""

    case: CaseResult
    paths: list[Path]


def feedback_folder(directory: Path, submission: str, case: str) -> Path:
    """``directory/<submission>/<case>``, each a safe file name of its own (a name is the student's data).

    >>> feedback_folder(Path("out"), "..", "square_room").parent.parent
    PosixPath('out')
    """
    return directory / safe_file_name(submission) / safe_file_name(case)


def write_replays(result: SubmissionResult, directory: Path) -> list[Path]:
    """``replay.html`` of every failing public case under ``directory/<submission>/<case>/``."""
    written = []
    for case in result.all_cases:
        if case.replay is None or case.hidden:
            continue
        folder = feedback_folder(directory, result.submission, case.name)
        folder.mkdir(parents=True, exist_ok=True)
        write_replay(folder / REPLAY_NAME, case.replay)
        written.append(folder / REPLAY_NAME)
    return written


def write_pictures(result: SubmissionResult, directory: Path) -> list[Drawn]:
    """The pictures of every public case that has them, drawn by its level in ``directory/<submission>/<case>/``."""
    drawn = []
    for case in result.all_cases:
        if case.maps is None or case.hidden:
            continue
        paths = level_named(case.level).draw(case, feedback_folder(directory, result.submission, case.name))
        if paths:
            drawn.append(Drawn(case, paths))
    return drawn
