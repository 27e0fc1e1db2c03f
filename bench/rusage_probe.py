"""Run the grader's command line in this process, then record this process's resource usage.

    python -m bench.rusage_probe USAGE.json GRADER-ARGUMENTS...

The bench starts the grader this way, in a fresh interpreter, so that
``RUSAGE_SELF`` is the grader's own process and ``RUSAGE_CHILDREN`` the
largest of the sandboxed runs it waited for. USAGE.json gets
``{"exit_code", "self_max_rss_kib", "children_max_rss_kib", "self_cpu_s", "children_cpu_s"}``.
"""

from __future__ import annotations

import json
import resource
import sys
from pathlib import Path

from mapkit.core.atomic_write import write_text_atomically
from mapkit.grader.cli import main as grader_main
from mapkit.grader.staff import staff_tools

__all__ = ["main", "usage_record"]


def usage_record(exit_code: int) -> dict[str, float | int]:
    """This process's and its waited-for children's peak memory (KiB, as Linux counts it) and CPU seconds."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {
        "exit_code": exit_code,
        "self_max_rss_kib": own.ru_maxrss,
        "children_max_rss_kib": children.ru_maxrss,
        "self_cpu_s": round(own.ru_utime + own.ru_stime, 3),
        "children_cpu_s": round(children.ru_utime + children.ru_stime, 3),
    }


def main(argv: list[str] | None = None) -> int:
    """The grader's exit code; 2 when no USAGE.json path is given."""
    arguments = sys.argv[1:] if argv is None else argv
    if not arguments:
        print("usage: python -m bench.rusage_probe USAGE.json GRADER-ARGUMENTS...", file=sys.stderr)
        return 2
    target, grader_arguments = Path(arguments[0]), arguments[1:]
    code = grader_main(grader_arguments, staff=staff_tools())  # as python -m mapkit.grader runs in this checkout
    write_text_atomically(target, json.dumps(usage_record(code)) + "\n")
    return code


if __name__ == "__main__":
    sys.exit(main())
