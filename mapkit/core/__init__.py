"""What every part of the kit shares: cells, the case folder format, the course log and the run-facts protocol.

Nothing here imports another part of the kit, so the student package, the
sandbox, the judges and the tools can all build on it.
"""

__all__ = [
    "atomic_write",
    "case",
    "cells",
    "course_log",
    "errors",
    "expected",
    "json_fields",
    "protocol",
    "render",
    "run_facts",
    "safe_text",
    "scan_changes",
    "verdict",
]
