"""What every builder shares: its command line's exit codes, and how its one error type ends a build.

The student kit (``mapkit.student_kit.build``), the Gradescope autograder
(``mapkit.gradescope.build``) and the Kattis package (``mapkit.shipping.kattis_build``)
each parse their options, build, and print one line saying what they wrote.
``run_build`` does the rest the same way for all three: exit code 0 when the
build was written, 1 when the repository fails one of the build's checks
(``BuildError`` of ``mapkit.shipping.errors``, its message on stderr and
nothing written), 2 for bad arguments (argparse's message).

>>> import argparse
>>> parser = argparse.ArgumentParser(prog="build")
>>> _ = parser.add_argument("--out", required=True)
>>> def build(args):
...     if args.out == "bad":
...         raise BuildError("testcases/public: no cases; run make testcases")
...     return f"wrote {args.out}"
>>> run_build(parser, build, ["--out", "kit.zip"])
wrote kit.zip
0
>>> run_build(parser, build, ["--out", "bad"])
1
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from mapkit.shipping.errors import BuildError

__all__ = ["run_build"]


def run_build(
    parser: argparse.ArgumentParser, build: Callable[[argparse.Namespace], str], argv: Sequence[str] | None
) -> int:
    """Parse ``argv``, run ``build`` and print the line it returns; the exit code (0, 1 or 2, as above)."""
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return 0 if stop.code in (0, None) else 2
    try:
        summary = build(args)
    except BuildError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(summary)
    return 0
