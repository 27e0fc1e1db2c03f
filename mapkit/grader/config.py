"""The course's grading rules and the grader's default limits, in one place.

Another course changes the numbers here; nothing else in the grader
hard-codes a point value, a threshold or a limit. ``fingerprint()`` hashes
every setting, so a rerun of a class regrades when any of them changed.

Scoring (the course's Kattis rules), per case:

* ``E_POINTS`` when the occupied cells of the final map are those of the
  reference's E-level map or of its C-level map;
* ``C_POINTS`` more when the final map is the C-level map cell for cell,
  every scan's update is valid and the inflated map is the reference's.

A grade needs at least ``points_per_case * number_of_cases`` points, for
the first entry of ``GRADE_THRESHOLDS`` that is met (C every point, E every
E point), else ``FAIL_GRADE``. The number of cases is the case set's: the
suites' folders under ``testcases/`` (and in the student kit, which has no
hidden case, ``testcases/course_cases.json``; see ``mapkit.grader.course_cases``),
never a setting here.

The noise level (an optional extension, ``mapkit.grader.levels.noise_score``) is scored
apart and never changes these totals or grades. Per noisy case the final
map of the submission's ``CountingMapping`` is compared with the truth, the
C-level reference map of the case's noise-free twin:

* a predicted occupied cell is right when a true occupied cell lies within
  ``NOISE_NEAR_CELLS`` cells of it (in x and in y: the 3 x 3 block around it
  for 1), and a true occupied cell is found when a predicted one lies as
  near; precision, recall and F1 follow;
* also reported: the share of true free cells mapped free, and how many
  cells a mover passed through are left occupied.

Points: ``NOISE_POINTS_PER_CASE`` at or above the counting reference's F1
minus ``NOISE_FULL_POINTS_MARGIN``, none at or below the F1 of the exact
(E/C) reference run on the noisy data, linear in between, and none when an
update is not valid (as for C). A case is only fit for the level when its
naive F1 is at least ``NOISE_MIN_F1_GAP`` below the counting reference's.
The noisy cases are graded with ``--suite noise``, and with every suite
when ``NOISE_IN_ALL_SUITES`` is True.

>>> cases = 5
>>> [grade_for(points, cases) for points in (POINTS_PER_CASE * cases, E_POINTS * cases, E_POINTS * cases - 1)]
['C', 'E', 'F']
"""

from __future__ import annotations

import hashlib
import json

__all__ = [
    "AS_LIMIT_BYTES",
    "AUDIT_MIN_PUBLIC_SHARE",
    "CPU_FACTOR",
    "CPU_FLOOR_S",
    "CPU_LIMIT_MARGIN_S",
    "C_POINTS",
    "E_POINTS",
    "FAIL_GRADE",
    "FILE_SIZE_LIMIT_BYTES",
    "FIRST_CELLS_SHOWN",
    "GRADE_THRESHOLDS",
    "HIDDEN_SUITES",
    "JAIL_PACKAGES",
    "JAIL_SHM_BYTES",
    "JAIL_TMP_BYTES",
    "NOFILE_LIMIT",
    "NOISE_FULL_POINTS_MARGIN",
    "NOISE_IN_ALL_SUITES",
    "NOISE_MIN_F1_GAP",
    "NOISE_NEAR_CELLS",
    "NOISE_POINTS_PER_CASE",
    "NOISE_SUITES",
    "NPROC_LIMIT",
    "OUTPUT_KEPT_BYTES",
    "OUTPUT_KILL_BYTES",
    "OUTPUT_LINES_SHOWN",
    "OUTPUT_LINE_CHARS",
    "OUTPUT_TAIL_LINES",
    "POINTS_PER_CASE",
    "PRELOADED_MODULES",
    "PRIVATE_TMP_DIRS",
    "REFERENCE_SECONDS_PER_SCAN",
    "REVEAL_HIDDEN_DETAILS",
    "RUN_MEMORY_BYTES",
    "RUN_PIDS",
    "SANDBOX_UID_RANGE",
    "SCAN_ANSWER_WAIT_S",
    "SCAN_CHECK_EVERY_S",
    "SCAN_FACTOR",
    "SCAN_FLOOR_S",
    "SUBMISSION_MAX_BYTES",
    "WALL_FACTOR",
    "WALL_SLACK_S",
    "default_cpu_limit",
    "default_scan_limit",
    "default_wall_limit",
    "fingerprint",
    "grade_for",
]

# --- points and grades ------------------------------------------------------

E_POINTS = 10
C_POINTS = 1
POINTS_PER_CASE = E_POINTS + C_POINTS
# (grade, points needed per case), best grade first: C needs every point,
# E every E point.
GRADE_THRESHOLDS: tuple[tuple[str, int], ...] = (("C", POINTS_PER_CASE), ("E", E_POINTS))
FAIL_GRADE = "F"

# --- the audit of a case set (python -m mapkit.grader audit) -----------------------

# The share of the catalogue of known mistakes the public cases must catch, so
# that students learn of most mistakes from public feedback; the graded set as
# a whole must catch every one.
AUDIT_MIN_PUBLIC_SHARE = 0.9

# --- the noise level (an extension, outside the totals and grades above) ---

NOISE_POINTS_PER_CASE = 10
NOISE_NEAR_CELLS = 1
NOISE_FULL_POINTS_MARGIN = 0.02
NOISE_MIN_F1_GAP = 0.15
# The suite directories of the noisy cases, public first.
NOISE_SUITES: tuple[str, ...] = ("noise_public", "noise_hidden")
# True: every suite (public, hidden, all) takes its noisy cases along, the
# Gradescope autograder ships and grades them, and the student kit's make
# test runs them. False: only --suite noise grades them.
NOISE_IN_ALL_SUITES = False

# --- feedback ---------------------------------------------------------------

# Cases in a suite directory of this name are hidden: students see their
# verdict and points only, unless the grader is run with --reveal-hidden.
HIDDEN_SUITES: tuple[str, ...] = ("hidden", "noise_hidden")
REVEAL_HIDDEN_DETAILS = False
FIRST_CELLS_SHOWN = 5  # coordinates listed when cells differ
# What a run printed: all of it when it is at most OUTPUT_LINES_SHOWN lines (and kept whole), else how
# many lines it printed and the last OUTPUT_TAIL_LINES, each cut to OUTPUT_LINE_CHARS characters.
OUTPUT_LINES_SHOWN = 40
OUTPUT_TAIL_LINES = 20
OUTPUT_LINE_CHARS = 240

# --- limits of one run of a submission on one case --------------------------

# CPU seconds: CPU_FACTOR times what the readable reference needs, never
# less than CPU_FLOOR_S. REFERENCE_SECONDS_PER_SCAN is what the readable
# reference takes a scan on the course's maps, with a margin over what
# bench/results.md measures, so a 600-scan case allows 90 s.
REFERENCE_SECONDS_PER_SCAN = 0.015
CPU_FACTOR = 10.0
CPU_FLOOR_S = 10.0
# The grader stops a run at its CPU limit itself, measured as the run's
# resource usage reports it, so the time shown is never below the limit
# quoted; the kernel's limit (RLIMIT_CPU) is set this much above it, behind.
CPU_LIMIT_MARGIN_S = 1.0
# Wall seconds: the CPU limit times WALL_FACTOR plus WALL_SLACK_S, so a
# submission that sleeps or waits is stopped too.
WALL_FACTOR = 2.0
WALL_SLACK_S = 5.0
# One scan: a scan that runs SCAN_FACTOR times longer than the reference's
# scan, and never less than SCAN_FLOOR_S CPU seconds, is runaway code (an
# endless loop): the grader asks the run where its code is, waits up to
# SCAN_ANSWER_WAIT_S for the answer, and stops it. It looks every
# SCAN_CHECK_EVERY_S seconds. The wall time of one scan is limited as the
# case's is (WALL_FACTOR, WALL_SLACK_S). Students' make test uses it;
# staff grading (make grade, Gradescope) keeps the course's rule, the CPU
# limit of the whole case, alone.
SCAN_FACTOR = 100.0
SCAN_FLOOR_S = 2.0
SCAN_ANSWER_WAIT_S = 1.0
SCAN_CHECK_EVERY_S = 0.1
AS_LIMIT_BYTES = 2 * 1024**3  # address space (RLIMIT_AS)
FILE_SIZE_LIMIT_BYTES = 16 * 1024**2  # largest file it may write (RLIMIT_FSIZE)
NPROC_LIMIT = 16  # processes and threads of the sandbox user (RLIMIT_NPROC)
NOFILE_LIMIT = 256  # open files (RLIMIT_NOFILE)
OUTPUT_KEPT_BYTES = 16 * 1024  # the first and the last of the submission's stdout and stderr, kept for feedback
OUTPUT_KILL_BYTES = 16 * 1024**2  # more output than this stops the run
SUBMISSION_MAX_BYTES = 4 * 1024**2  # the Python files of one submission, together

# Each run gets a fresh user id from this range when the grader is root
# (outside the jail, the jail's uid maps to it; in the dedicated-uid mode
# the submission runs as it): no file on the machine belongs to it, runs
# cannot signal or trace each other, and RLIMIT_NPROC counts only that run.
SANDBOX_UID_RANGE = (200_000, 2_000_000)

# The whole run together (every process it starts), where the grader can
# make a cgroup for it; elsewhere only the per-process limits above hold,
# so a run holds at most NPROC_LIMIT x AS_LIMIT_BYTES.
RUN_MEMORY_BYTES = 2 * 1024**3
RUN_PIDS = NPROC_LIMIT

# The jail's writable space: size-limited tmpfs, gone with the jail.
JAIL_TMP_BYTES = 64 * 1024**2  # /tmp, which holds the submission's directory
JAIL_SHM_BYTES = 16 * 1024**2  # /dev/shm
# Third-party packages the jail holds (the kit's runtime imports them); a
# submission may import these, the standard library and its own files.
JAIL_PACKAGES: tuple[str, ...] = ("numpy", "PIL")

# Where a dedicated-uid run may leave files and shared memory that outlive
# it (there is no private tmpfs in that mode): cleaned after every run.
PRIVATE_TMP_DIRS: tuple[str, ...] = ("/tmp", "/var/tmp", "/dev/shm", "/run/lock")

# Imported by the child before it is given its run (a child started ahead
# does this while the run before it goes on) and before it drops to the
# run's user. In the
# dedicated-uid mode the interpreter's files may be unreadable to the run's
# uid (a pyenv under /root): the submission can import these and its own
# files, and anything else only when that uid can read it.
PRELOADED_MODULES: tuple[str, ...] = (
    "array",
    "bisect",
    "cmath",
    "collections",
    "collections.abc",
    "copy",
    "csv",
    "dataclasses",
    "decimal",
    "enum",
    "fractions",
    "functools",
    "heapq",
    "io",
    "itertools",
    "json",
    "math",
    "numbers",
    "numpy",
    "numpy.fft",
    "numpy.linalg",
    "numpy.ma",
    "numpy.polynomial",
    "numpy.random",
    "operator",
    "queue",
    "random",
    "socket",
    "statistics",
    "string",
    "struct",
    "time",
    "traceback",
    "typing",
)


def grade_for(total: int, case_count: int) -> str:
    """The grade of ``total`` points over ``case_count`` cases."""
    for grade, per_case in GRADE_THRESHOLDS:
        if case_count > 0 and total >= per_case * case_count:
            return grade
    return FAIL_GRADE


def default_cpu_limit(scans: int) -> float:
    """CPU seconds allowed on a case of ``scans`` scans.

    >>> default_cpu_limit(10), default_cpu_limit(600)
    (10.0, 90.0)
    """
    return max(CPU_FLOOR_S, round(CPU_FACTOR * REFERENCE_SECONDS_PER_SCAN * scans, 3))


def default_scan_limit() -> float:
    """CPU seconds one scan may use before the grader stops it as runaway code (when it watches scans).

    >>> default_scan_limit()
    2.0
    """
    return max(SCAN_FLOOR_S, round(SCAN_FACTOR * REFERENCE_SECONDS_PER_SCAN, 3))


def default_wall_limit(cpu_limit: float) -> float:
    """Wall seconds allowed for a run with ``cpu_limit`` CPU seconds.

    >>> default_wall_limit(10.0)
    25.0
    """
    return cpu_limit * WALL_FACTOR + WALL_SLACK_S


def fingerprint() -> str:
    """A hash of every setting above: a changed rule or limit changes it."""
    settings = {
        name: value
        for name, value in sorted(globals().items())
        if name.isupper() and isinstance(value, int | float | str | tuple | bool)
    }
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:16]
