"""Exactly what goes into the student kit: an allow-list, file by file.

The kit is one folder, ``mapping_assignment_kit/``, holding:

``mapping_assignment/``
    The student's package as the repository has it (``MAPPING_ASSIGNMENT_FILES``:
    the runner, ``GridMap``, the ROS message stand-ins, the course log
    reader), with ``mapping.py`` the student stub. In the RAYTRACE=stub
    variant ``mapping.py`` gets ``raytrace`` as a specified stub
    (``student_kit.raytrace_stub``) and the package gains
    ``raytrace_check.py`` (from ``student_kit/``).
``grader/``
    The part of the grader that scores a submission on cases that come
    with their expected outputs (``GRADER_FILES``): command line, rules,
    scoring, sandbox, feedback and reports. ``expected.py`` is needed to
    *read* ``expected/``; it imports ``grader.fast_reference`` only inside
    ``compute_expected``, which runs for a case without ``expected/``,
    never for the public cases (``ACCEPTED_LAZY_IMPORTS``).
``testcases/public/<case>/``
    Every public case with the files of ``CASE_FILES``: the log, the map
    parameters, the description and the expected maps and update bounds.
``README.md``, ``Makefile``, ``requirements.txt``, ``.gitignore``
    The kit's own files, from ``student_kit/kit_files/`` (README and
    Makefile filled in for the variant by ``student_kit.template``).

Never in the kit, whatever the lists say (``NEVER_SHIPPED``, checked on the
source and the kit path of every file on every build): the reference
solution ``grader/reference/``, the vectorised reference
``grader/fast_reference.py`` (a solution too), ``testcases/hidden``,
``scripts/`` (the simulator, the bag tools, and ``make_testcases``, which
regenerates expected outputs from a solution) and ``tests/`` (the staff's
tests). Nor is anything the lists do not name: the repository's README,
Makefile and pyproject, ``maps/``, the other build sources (``kattis/``,
``gradescope/``, ``bench/``) and of ``student_kit/`` all but ``kit_files/``
and ``raytrace_check.py``.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import NamedTuple

from .template import Raytrace

__all__ = [
    "ACCEPTED_LAZY_IMPORTS",
    "CASE_FILES",
    "GRADER_FILES",
    "KIT_FOLDER",
    "MAPPING_ASSIGNMENT_FILES",
    "NEVER_SHIPPED",
    "PUBLIC_SUITE",
    "STUDENT_FILE",
    "ContentsError",
    "KitFile",
    "Transform",
    "kit_entries",
]

KIT_FOLDER = "mapping_assignment_kit"
STUDENT_FILE = "mapping_assignment/mapping.py"

MAPPING_ASSIGNMENT_FILES: tuple[str, ...] = (
    "__init__.py",
    "__main__.py",
    "atomic_write.py",
    "case.py",
    "course_imports.py",
    "course_log.py",
    "first_difference.py",
    "grid_map.py",
    "local/__init__.py",
    "local/geometry_msgs.py",
    "local/map_msgs.py",
    "local/nav_msgs.py",
    "local/sensor_msgs.py",
    "local/std_msgs.py",
    "messages.py",
    "render.py",
    "replay.py",
    "replay_template.html",
    "runner.py",
    "scan_changes.py",
    "scan_geometry.py",
    "submission.py",
)
GRADER_FILES: tuple[str, ...] = (
    "__init__.py",
    "__main__.py",
    "batch.py",
    "cgroup.py",
    "channel.py",
    "child.py",
    "child_limits.py",
    "child_pool.py",
    "cli.py",
    "config.py",
    "expected.py",
    "feedback.py",
    "gradescope_results.py",
    "grading.py",
    "jail.py",
    "limits.py",
    "monitor.py",
    "protocol.py",
    "report.py",
    "results.py",
    "sandbox.py",
    "sandbox_check.py",
    "sandbox_probes.py",
    "scoring.py",
    "submissions.py",
    "suite.py",
    "uid_sandbox.py",
    "verdict.py",
)

PUBLIC_SUITE = "testcases/public"
CASE_FILES: tuple[str, ...] = (
    "case.txt",
    "case.json",
    "description.txt",
    "expected/c_inflated_map.png",
    "expected/c_map.png",
    "expected/e_map.png",
    "expected/touched_bounds.json",
    "expected/scan_changes.json",
)

# (importing file in the kit, module it imports inside a function) -> why
# that function never runs in the kit. Any other import of a module the kit
# does not ship fails the build.
ACCEPTED_LAZY_IMPORTS: dict[tuple[str, str], str] = {
    ("grader/expected.py", "grader.fast_reference"): (
        "compute_expected() runs only for a case without expected/; the kit's cases all have it"
    ),
}

NEVER_SHIPPED: tuple[str, ...] = (
    "grader/reference/",
    "grader/fast_reference.py",
    "testcases/hidden/",
    "scripts/",
    "tests/",
)

_KIT_FILES_DIR = "student_kit/kit_files"


class ContentsError(ValueError):
    """A file the kit needs is missing from the repository; the message names it."""


class Transform(str, Enum):
    COPY = "copy"  # byte for byte
    TEMPLATE = "template"  # README and Makefile: student_kit.template for the variant
    RAYTRACE_STUB = "raytrace stub"  # the student stub with raytrace left to write


class KitFile(NamedTuple):
    kit_path: str  # inside KIT_FOLDER
    source: str  # in the repository, relative to its root
    transform: Transform = Transform.COPY


def _public_cases(repo: Path) -> list[str]:
    suite = repo / PUBLIC_SUITE
    cases = sorted(path.name for path in suite.iterdir() if (path / "case.txt").is_file()) if suite.is_dir() else []
    if not cases:
        raise ContentsError(f"{suite}: no public case (a directory with case.txt); run make testcases")
    return cases


def kit_entries(repo: Path, raytrace: Raytrace) -> list[KitFile]:
    """Every file of the kit for ``raytrace``, sorted by its path in the kit.

    Raises ``ContentsError`` naming the first file of the lists that the
    repository at ``repo`` lacks.
    """
    stub = Transform.RAYTRACE_STUB if raytrace == "stub" else Transform.COPY
    entries = [KitFile(STUDENT_FILE, STUDENT_FILE, stub)]
    entries += [
        KitFile(f"mapping_assignment/{name}", f"mapping_assignment/{name}") for name in MAPPING_ASSIGNMENT_FILES
    ]
    entries += [KitFile(f"grader/{name}", f"grader/{name}") for name in GRADER_FILES]
    for case in _public_cases(repo):
        entries += [KitFile(f"{PUBLIC_SUITE}/{case}/{name}", f"{PUBLIC_SUITE}/{case}/{name}") for name in CASE_FILES]
    entries += [
        KitFile("README.md", f"{_KIT_FILES_DIR}/README.md", Transform.TEMPLATE),
        KitFile("Makefile", f"{_KIT_FILES_DIR}/Makefile", Transform.TEMPLATE),
        KitFile("requirements.txt", f"{_KIT_FILES_DIR}/requirements.txt"),
        KitFile(".gitignore", f"{_KIT_FILES_DIR}/gitignore"),
    ]
    if raytrace == "stub":
        entries.append(KitFile("mapping_assignment/raytrace_check.py", "student_kit/raytrace_check.py"))
    for entry in entries:
        if not (repo / entry.source).is_file():
            raise ContentsError(f"{repo / entry.source}: missing; the kit needs it as {KIT_FOLDER}/{entry.kit_path}")
    return sorted(entries)
