"""The package's output validator: score one run's report with the grader's rules.

Kattis runs it as ``main.py INPUT ANSWER FEEDBACK_DIR`` (the package's
``output_validators/mapping/main.py``) with the submission's output, the
report of the judge's ``main.py``, on standard input. It scores the report
against the answer file (``mapkit.kattis.judging``) and ends as the problem format
asks of a validator for a scoring problem:

* exit 42 (accepted) with the case's points, 1 to ``config.POINTS_PER_CASE``, in ``score.txt``;
* exit 43 (wrong answer) when the case earns no point, or the output is not
  a report, is cut short or contradicts itself;
* any other exit code (a judge error) when the answer file is unreadable.

``judgemessage.txt`` says what failed, for the judges.
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["ACCEPTED", "JUDGE_ERROR", "REPORT_START", "WRONG_ANSWER", "main", "validate"]

ACCEPTED = 42
WRONG_ANSWER = 43
JUDGE_ERROR = 1
# Output that does not start as a report does is refused before numpy and the grader's modules are
# imported, which take most of a run's time: problemtools feeds a validator over a hundred junk files.
REPORT_START = b"mapping-report 2\n"  # mapkit.kattis.report_text.MAGIC, which imports nothing heavy either


def validate(output: bytes, answer_text: bytes) -> tuple[int, str]:
    """The points a report earns (0 when it is refused) and the judge message.

    Raises ``ReportError`` when the answer file itself is not a reference's
    report.
    """
    from mapkit.kattis.judging import describe_score, expected_from_answer, score_report
    from mapkit.kattis.report_text import ReportError

    answer = expected_from_answer(answer_text)
    try:
        score = score_report(output, answer)
    except ReportError as error:
        return 0, f"the output is not a valid report: {error}\n"
    return score.e + score.c, describe_score(score)


def _write(folder: Path, name: str, text: str) -> None:
    (folder / name).write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    """Validate standard input against the answer file (exit codes: see the module)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 3:
        print("usage: main.py INPUT ANSWER FEEDBACK_DIR < OUTPUT", file=sys.stderr)
        return JUDGE_ERROR
    answer_path, feedback = Path(args[1]), Path(args[2])
    output = sys.stdin.buffer.read()
    if not output.startswith(REPORT_START):
        _write(feedback, "judgemessage.txt", "the output does not start as a report of the judge's main.py does\n")
        return WRONG_ANSWER
    from mapkit.kattis.report_text import ReportError

    try:
        points, message = validate(output, answer_path.read_bytes())
    except (OSError, ReportError) as error:
        print(f"judge error: the answer file {answer_path} is not a reference report: {error}", file=sys.stderr)
        return JUDGE_ERROR
    _write(feedback, "judgemessage.txt", message)
    if points <= 0:
        return WRONG_ANSWER
    _write(feedback, "score.txt", f"{points}\n")
    return ACCEPTED


if __name__ == "__main__":
    sys.exit(main())
