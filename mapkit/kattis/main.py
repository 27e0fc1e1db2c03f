"""The judge's entry point: run a student's ``mapping.py`` on one test case and report what it did.

Kattis runs this file (the package's ``include/python3/main.py``) in the
folder that holds the student's files, with the test case's ``.in`` on
standard input (``mapkit.kattis.case_input``). It loads the submission with the
kit's loader (``mapping.py``, else the one ``.py`` file defining
``class Mapping``), runs every scan through the kit's runner, and writes the
facts the output validator scores on standard output: the frames of
``mapkit.core.run_facts``, made by the same ``ScanReporter`` as in
the grader's sandbox, as text (``mapkit.kattis.report_text``). Everything the
submission prints goes to standard error instead, which the judge ignores,
so a stray ``print`` cannot garble the report.

Run as a script, Python puts this file's folder first on ``sys.path``, so
the kit's packages included beside it (``mapping_assignment`` and
``kattis``, never the grader's) and the student's own modules import as in
the kit.

Exit code 0 when the run reached the end (the validator decides the points),
1 when the submission failed (raised, exited, returned no map: a run-time
error, 0 points, as the grader scores it), 2 when the test case input is
unreadable (the judges' fault).

Trust: the submission's code runs in this very process, so it could write a
report of its own. What it cannot do is score one: the validator compares
the report with the answer file, and a report that earns points must hold the
reference's maps, updates within the reference's bounds and the reference's
inflated map, which only a correct solution can produce. That is the grader's
trust model too (``mapkit.grader.sandbox.child``).
"""

from __future__ import annotations

import os
import sys
import traceback
from pathlib import Path
from typing import TextIO

from mapkit.core.case import LOG_NAME, Case
from mapkit.core.run_facts import encode_done, encode_hello
from mapkit.kattis.case_input import CaseInputError, parse_case_input
from mapkit.kattis.report_text import report_text
from mapping_assignment.runner import new_grid_map, run_case
from mapping_assignment.scan_report import ScanReporter, WrongMapError, read_inflated
from mapping_assignment.submission import (
    MAIN_NAME,
    MainFileError,
    SubmissionError,
    find_main_file,
    load_submission,
    make_mapping,
)

__all__ = ["main", "report_run"]

_ENTRY_NAME = "main.py"
# The report is the same for the same run: no nonce (main.py runs alone) and no timings.
_NONCE = ""


def report_run(case: Case, submission: Path, stream: TextIO) -> None:
    """Run ``submission`` on ``case`` and write its report to ``stream``.

    Raises ``SubmissionError`` or ``WrongMapError`` when the submission
    fails; whatever else it raises (``SystemExit`` too) passes through.
    """
    module = load_submission(submission)
    mapping = make_mapping(module, case.params.radius)
    frames = [encode_hello(_NONCE, len(case.records), ".", 0.0, {})]
    reporter = ScanReporter(frames.append, new_grid_map(case.params).cells())
    result = run_case(mapping, case, submission, on_scan=reporter)
    inflated, error = read_inflated(result.inflated, reporter.case_shape)
    frames.append(encode_done(_NONCE, result.scans, 0.0, 0.0, inflated, error))
    stream.write(report_text(b"".join(frames)))


def _claim_stdout() -> TextIO:
    """A stream on the real standard output; file descriptor 1 becomes standard error."""
    sys.stdout.flush()
    report = os.dup(1)
    os.dup2(2, 1)
    return os.fdopen(report, "w", encoding="ascii", newline="\n", buffering=1 << 16)


def main(argv: list[str] | None = None) -> int:
    """Run the submission beside this file on the case on standard input (exit codes: see the module)."""
    del argv  # the judge passes no arguments
    report = _claim_stdout()
    try:
        text = sys.stdin.buffer.read().decode("utf-8")
        params, records = parse_case_input(text)
    except (CaseInputError, UnicodeDecodeError) as error:
        print(f"judge error: the test case input is unreadable: {error}", file=sys.stderr)
        return 2
    # Tracebacks and messages call the log by the kit's name for it.
    case = Case("case", Path(LOG_NAME), params, records, "")
    submission = Path(MAIN_NAME)
    try:
        submission = find_main_file(Path(__file__).resolve().parent, ignore=(_ENTRY_NAME,))
        report_run(case, submission, report)
        report.flush()
    except MainFileError as error:
        print(f"submit {MAIN_NAME}, or one .py file that defines class Mapping: {error}", file=sys.stderr)
        return 1
    except SubmissionError as error:
        print(f"{submission.name} failed in {error.phase}:\n{error.details}", file=sys.stderr)
        return 1
    except WrongMapError as error:
        print(f"{submission.name} failed: {error}", file=sys.stderr)
        return 1
    except BaseException as error:  # the submission's SystemExit too: the run did not reach the end
        details = "".join(traceback.format_exception(type(error), error, error.__traceback__))
        print(f"{submission.name} failed:\n{details}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
