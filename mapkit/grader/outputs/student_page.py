"""Every student's own feedback: ``feedback.txt`` and ``index.html`` in ``--feedback DIR/<student>/``.

Written for every submission graded, whatever its verdicts (a traceback,
a time limit, an empty submission), and for one whose record was reused
from an earlier run too, from that record. The text is the submission's
table (``mapkit.grader.outputs.table``) as the grader printed it: the
points of every case, the total and the grade or why there is none, then
what each case that lost points says, its messages, tracebacks and what
the program printed. Hidden cases show what the grader kept of them
(their verdict and points, unless the course reveals them). The page
holds the same text and links the pictures and replays its case folders
hold (``mapkit.grader.outputs.feedback``).

>>> page = feedback_page("a<b", "table & notes", [Path("room/replay.html")])
>>> "<title>Feedback: a&lt;b</title>" in page, "table &amp; notes" in page, 'href="room/replay.html"' in page
(True, True, True)
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path

from mapkit.core.atomic_write import write_text_atomically
from mapkit.grader.judge.results import SubmissionResult
from mapkit.grader.outputs.feedback import feedback_root

__all__ = ["FEEDBACK_PAGE", "FEEDBACK_TEXT", "feedback_page", "write_student_feedback"]

FEEDBACK_TEXT = "feedback.txt"
FEEDBACK_PAGE = "index.html"
_LINKED = (".png", ".html")  # what a case folder holds for a person: pictures and the replay


def feedback_page(student: str, text: str, links: Sequence[Path]) -> str:
    """The page of ``text`` (the table) with a link to each of ``links`` (paths in the student's folder)."""
    items = "\n".join(f'<li><a href="{html.escape(link.as_posix())}">{html.escape(link.as_posix())}</a></li>'
                      for link in links)  # fmt: skip
    pictures = f"<h2>Pictures and replays</h2>\n<ul>\n{items}\n</ul>\n" if links else ""
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>Feedback: {html.escape(student)}</title>\n"
        "<style>body { font-family: sans-serif; margin: 2em; } pre { background: #f4f4f4; padding: 1em; "
        "overflow-x: auto; }</style>\n</head>\n<body>\n"
        f"<h1>Feedback: {html.escape(student)}</h1>\n<pre>{html.escape(text)}</pre>\n{pictures}</body>\n</html>\n"
    )


def write_student_feedback(result: SubmissionResult, directory: Path, text: str) -> Path:
    """``feedback.txt`` (``text``) and ``index.html`` in ``result``'s folder of ``directory``; that folder."""
    folder = feedback_root(directory, result.submission)
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomically(folder / FEEDBACK_TEXT, text.rstrip("\n") + "\n")
    links = sorted(path.relative_to(folder) for path in folder.glob("*/*") if path.is_file() and path.suffix in _LINKED)
    write_text_atomically(folder / FEEDBACK_PAGE, feedback_page(result.submission, text, links))
    return folder
