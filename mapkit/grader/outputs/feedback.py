"""What a student gets beside the table: pictures and replays of the cases a submission failed.

The texts of a result (its message and details) were written by the judge
(``mapkit.grader.judge.score_texts``). Pictures (``--feedback DIR``) are
drawn in the course's colours, ``picture_scale`` pixels a cell: the expected
map, the submission's map, and the difference, where the cells that differ
are coloured by kind over a faded copy of the submission's map, with a
legend and a zoomed crop around the first difference
(``mapkit.grader.outputs.difference_pictures``). A submission's map that is not the
expected size is not drawn (its size came from the sandbox, and the details
already say it); the expected one still is. A failed public case also gets
``replay.html``, its run scan by scan beside the reference's
(``mapping_assignment.replay``).
The table a student reads first is ``mapkit.grader.outputs.table``'s.
"""

from __future__ import annotations

from pathlib import Path

from mapkit.core.render import picture_scale, write_map_png
from mapkit.core.safe_text import safe_file_name
from mapkit.grader.judge.results import SubmissionResult
from mapkit.grader.outputs.difference_pictures import write_difference_pictures
from mapping_assignment.replay import REPLAY_NAME, write_replay

__all__ = ["feedback_folder", "write_pictures", "write_replays"]


def feedback_folder(directory: Path, submission: str, case: str) -> Path:
    """``directory/<submission>/<case>``, each a safe file name of its own (a name is the student's data).

    >>> feedback_folder(Path("out"), "..", "square_room").parent.parent
    PosixPath('out')
    """
    return directory / safe_file_name(submission) / safe_file_name(case)


def write_replays(result: SubmissionResult, directory: Path) -> list[Path]:
    """``replay.html`` of every failing public case under ``directory/<submission>/<case>/``."""
    written = []
    for case in result.cases:
        if case.replay is None or case.hidden:
            continue
        folder = feedback_folder(directory, result.submission, case.name)
        folder.mkdir(parents=True, exist_ok=True)
        write_replay(folder / REPLAY_NAME, case.replay)
        written.append(folder / REPLAY_NAME)
    return written


def write_pictures(result: SubmissionResult, directory: Path) -> list[Path]:
    """Pictures of every failing public case under ``directory/<submission>/<case>/``."""
    written = []
    for case in result.cases:
        if case.maps is None or case.hidden:
            continue
        folder = feedback_folder(directory, result.submission, case.name)
        folder.mkdir(parents=True, exist_ok=True)
        maps = case.maps
        pairs = [("map", maps.expected_map, maps.got_map), ("inflated_map", maps.expected_inflated, maps.got_inflated)]
        for name, expected, got in pairs:
            scale = picture_scale(expected.shape)
            write_map_png(folder / f"expected_{name}.png", expected, scale)
            written.append(folder / f"expected_{name}.png")
            # The shape is checked before anything is drawn: a map of 0 x 10**15 cells has no bytes but no
            # picture either, and the case's own size is the only one known to be drawable.
            if got is None or got.shape != expected.shape:
                continue
            write_map_png(folder / f"{name}.png", got, scale)
            written.append(folder / f"{name}.png")
            written += write_difference_pictures(folder, name, expected, got, maps.focus)
    return written
