"""Exactly what goes into the student kit: the programs it runs, their imports, and the kit's own files.

The kit is one folder, ``mapping_assignment_kit/``, holding:

Python files
    Those the kit's programs load (``KIT_PROGRAMS``: the runner, the
    student file, the grader and its sandboxed child), found by
    ``mapkit.shipping.closure`` following their imports. ``mapping.py`` gets the
    docstrings of its hint level (HINTS=course: ``mapkit.student_kit.hint_levels``;
    full: as it is). In the RAYTRACE=stub variant it gets ``raytrace`` as a
    stub specified in prose (``mapkit.student_kit.raytrace_stub``) and the package
    gains ``raytrace_check.py`` (from ``student_kit/``) with the data it
    checks against, ``raytrace_segments.json``, which the build writes
    (``mapkit.student_kit.raytrace_cases``). The selector refuses any
    import of a solution, so nothing shipped can reach one, not even inside
    a function. Beside them, the data files the modules read
    (``KIT_PACKAGE_DATA``: the replay viewer's page).
``testcases/public/<case>/``
    Every public case with the files of ``CASE_FILES``: the log, the map
    parameters, the description and the expected maps and update bounds.
``testcases/noise_public/<case>/``
    Every public case of the noise level with the files of
    ``NOISE_CASE_FILES``: the same but the reference's changes, and the
    truth (``truth_map.png``), the movers' cells and the score bands.
``testcases/course_cases.json``
    How many cases each hidden suite holds, for the total under the
    table (``mapkit.grader.course_cases``): written by ``mapkit.student_kit.build``, which
    counts them, like ``raytrace_segments.json``; no case's name.
``README.md``, ``Makefile``, ``requirements.txt``, ``.gitignore``
    The kit's own files, from ``mapkit/student_kit/kit_files/`` (README and
    Makefile filled in for the variant by ``mapkit.student_kit.template``).

Never in the kit (checked on the source and the kit path of every file on
every build): anything under ``mapkit.shipping.never_shipped.NEVER_SHIPPED`` (the
solutions in ``reference/``, the staff's ``scripts/``, ``tests/`` and
``bench/``), ``testcases/hidden`` and ``testcases/noise_hidden``. Nor is anything no program imports:
the repository's README, Makefile and pyproject, ``maps/``, the other build
sources (``kattis/``, ``gradescope/``) and of ``student_kit/`` all but
``kit_files/`` and ``raytrace_check.py``.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import NamedTuple

from mapkit.core.case import DESCRIPTION_NAME, EXPECTED_DIR, LOG_NAME, PARAMS_NAME, case_folders
from mapkit.core.expected import BOUNDS_NAME, C_MAP_NAME, E_MAP_NAME, INFLATED_NAME
from mapkit.core.scan_changes import CHANGES_NAME
from mapkit.grader.levels.noise_truth import DYNAMIC_NAME, SCORES_NAME, TRUTH_NAME
from mapkit.shipping.closure import ClosureError, module_closure
from mapkit.student_kit.errors import StudentKitError
from mapkit.student_kit.template import Raytrace

__all__ = [
    "CASE_FILES",
    "KIT_FOLDER",
    "KIT_PACKAGE_DATA",
    "KIT_PROGRAMS",
    "KIT_THIRD_PARTY",
    "NOISE_CASE_FILES",
    "NOISE_PUBLIC_SUITE",
    "PUBLIC_SUITE",
    "RAYTRACE_CHECK",
    "STUDENT_FILE",
    "ContentsError",
    "KitFile",
    "Transform",
    "kit_entries",
]

KIT_FOLDER = "mapping_assignment_kit"
STUDENT_FILE = "mapping_assignment/mapping.py"

# The modules the kit runs: every other Python file is one they import.
KIT_PROGRAMS: tuple[str, ...] = (
    "mapping_assignment.__main__",
    "mapping_assignment.mapping",
    "mapkit.grader.__main__",
    "mapkit.grader.sandbox.child",
)
# What the kit's requirements.txt installs, as imported, and rosbags, which it leaves out: only the runner's
# --bag needs it, and that checks it is installed first and otherwise says to pip install it.
KIT_THIRD_PARTY: tuple[str, ...] = ("numpy", "PIL", "rosbags")
RAYTRACE_CHECK = "mapping_assignment.raytrace_check"  # the stub variant's, from mapkit/student_kit/raytrace_check.py
# Files the kit's modules read at run time, which no import names.
KIT_PACKAGE_DATA: tuple[str, ...] = ("mapping_assignment/replay_template.html",)

PUBLIC_SUITE = "testcases/public"
_EXPECTED_FILES = (INFLATED_NAME, C_MAP_NAME, E_MAP_NAME, BOUNDS_NAME)
CASE_FILES: tuple[str, ...] = (
    LOG_NAME,
    PARAMS_NAME,
    DESCRIPTION_NAME,
    *(f"{EXPECTED_DIR}/{name}" for name in (*_EXPECTED_FILES, CHANGES_NAME)),
)
NOISE_PUBLIC_SUITE = "testcases/noise_public"
NOISE_CASE_FILES: tuple[str, ...] = (
    LOG_NAME,
    PARAMS_NAME,
    DESCRIPTION_NAME,
    *(f"{EXPECTED_DIR}/{name}" for name in (*_EXPECTED_FILES, TRUTH_NAME, DYNAMIC_NAME, SCORES_NAME)),
)

_KIT_FILES_DIR = "mapkit/student_kit/kit_files"
_RAYTRACE_CHECK_SOURCE = "mapkit/student_kit/raytrace_check.py"


class ContentsError(StudentKitError):
    """A file the kit needs is missing from the repository, or imports what it must not; the message names it."""


class Transform(str, Enum):
    COPY = "copy"  # byte for byte
    TEMPLATE = "template"  # README and Makefile: mapkit.student_kit.template for the variant
    STUDENT = "student file"  # mapping.py: the hint level's docstrings, and in the stub variant no raytrace


class KitFile(NamedTuple):
    kit_path: str  # inside KIT_FOLDER
    source: str  # in the repository, relative to its root
    transform: Transform = Transform.COPY


def _public_cases(repo: Path, name: str = PUBLIC_SUITE) -> list[str]:
    suite = repo / name
    cases = [case.name for case in case_folders(suite)]
    if not cases:
        raise ContentsError(f"{suite}: no public case (a directory with case.txt); run make testcases")
    return cases


def kit_entries(repo: Path, raytrace: Raytrace) -> list[KitFile]:
    """Every file of the kit for ``raytrace``, sorted by its path in the kit.

    Raises ``ContentsError`` naming the first file the repository at
    ``repo`` lacks, or the import that would take the kit past what it may
    ship or install.
    """
    programs = [*KIT_PROGRAMS, *((RAYTRACE_CHECK,) if raytrace == "stub" else ())]
    substitutes = (
        {RAYTRACE_CHECK: (repo / _RAYTRACE_CHECK_SOURCE).read_text(encoding="utf-8")} if raytrace == "stub" else {}
    )
    try:
        modules = module_closure(programs, repo, KIT_THIRD_PARTY, substitutes)
    except (ClosureError, OSError) as error:
        raise ContentsError(f"the kit's Python files cannot be chosen: {error}") from None
    entries = []
    for path in map(str, modules):
        if path == STUDENT_FILE:
            entries.append(KitFile(STUDENT_FILE, STUDENT_FILE, Transform.STUDENT))
        elif path == f"{RAYTRACE_CHECK.replace('.', '/')}.py":
            entries.append(KitFile(path, _RAYTRACE_CHECK_SOURCE))
        else:
            entries.append(KitFile(path, path))
    entries += [KitFile(path, path) for path in KIT_PACKAGE_DATA]
    for suite, files in ((PUBLIC_SUITE, CASE_FILES), (NOISE_PUBLIC_SUITE, NOISE_CASE_FILES)):
        for case in _public_cases(repo, suite):
            entries += [KitFile(f"{suite}/{case}/{name}", f"{suite}/{case}/{name}") for name in files]
    entries += [
        KitFile("README.md", f"{_KIT_FILES_DIR}/README.md", Transform.TEMPLATE),
        KitFile("Makefile", f"{_KIT_FILES_DIR}/Makefile", Transform.TEMPLATE),
        KitFile("requirements.txt", f"{_KIT_FILES_DIR}/requirements.txt"),
        KitFile(".gitignore", f"{_KIT_FILES_DIR}/gitignore"),
    ]
    for entry in entries:
        if not (repo / entry.source).is_file():
            raise ContentsError(f"{repo / entry.source}: missing; the kit needs it as {KIT_FOLDER}/{entry.kit_path}")
    return sorted(entries)
