"""The limits of one run, as the grader is told them.

The child sets the CPU, memory, file-size, process and file limits on
itself (``mapkit.grader.sandbox.child_limits``, from the settings the sandbox sends it);
the grader's side enforces the wall time and the amount of output
(``mapkit.grader.sandbox.monitor``), and, when ``scan_s`` is set, the time of each scan
(``mapkit.grader.sandbox.scan_watch``). A CPU or wall limit of None scales with the case's
number of scans (``mapkit.grader.config``); a ``scan_s`` of None watches no scan,
as the course's rules do.

>>> Limits(cpu_s=2.0).cpu_for(500), Limits(cpu_s=2.0, wall_s=9.0).wall_for(500)
(2.0, 9.0)
>>> Limits(scan_s=2.0).scan_wall(), Limits().scan_wall()
(9.0, None)
"""

from __future__ import annotations

from typing import NamedTuple

from mapkit.grader import config

__all__ = ["Limits"]


class Limits(NamedTuple):
    """The limits of one run; ``cpu_s``/``wall_s`` of None mean the defaults for the case's size."""

    cpu_s: float | None = None
    wall_s: float | None = None
    as_bytes: int = config.AS_LIMIT_BYTES
    fsize_bytes: int = config.FILE_SIZE_LIMIT_BYTES
    nproc: int = config.NPROC_LIMIT
    nofile: int = config.NOFILE_LIMIT
    output_kept: int = config.OUTPUT_KEPT_BYTES
    output_kill: int = config.OUTPUT_KILL_BYTES
    scan_s: float | None = None  # CPU seconds of one scan; None: only the whole case is limited

    def cpu_for(self, scans: int) -> float:
        return self.cpu_s if self.cpu_s is not None else config.default_cpu_limit(scans)

    def wall_for(self, scans: int) -> float:
        return self.wall_s if self.wall_s is not None else config.default_wall_limit(self.cpu_for(scans))

    def scan_wall(self) -> float | None:
        """Wall seconds of one scan, from its CPU limit as the case's wall limit comes from the case's."""
        return config.default_wall_limit(self.scan_s) if self.scan_s is not None else None
