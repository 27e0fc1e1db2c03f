"""The package's input validator: is a test case's ``.in`` exactly what the builder writes?

Kattis runs it (``input_validators/mapping/main.py``) with a ``.in`` file on
standard input. It exits 42 when the file is ASCII text in the canonical
spelling of ``mapkit.kattis.case_input`` (the map parameters, then a course log as
``write_log`` writes it, with at least one scan), else 43 with what is wrong
on standard error.
"""

from __future__ import annotations

import sys

from mapkit.kattis.case_input import CaseInputError, parse_case_input

__all__ = ["INVALID", "VALID", "main"]

VALID = 42
INVALID = 43


def main(argv: list[str] | None = None) -> int:
    """Check standard input; the exit code says whether it is a valid case input."""
    del argv  # the package passes no input validator flags
    try:
        parse_case_input(sys.stdin.buffer.read().decode("ascii"), source="the input", strict=True)
    except UnicodeDecodeError as error:
        print(f"the input is not ASCII text (byte {error.start})", file=sys.stderr)
        return INVALID
    except (CaseInputError, ValueError) as error:  # the log parser's own errors are ValueErrors too
        print(str(error), file=sys.stderr)
        return INVALID
    return VALID


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
