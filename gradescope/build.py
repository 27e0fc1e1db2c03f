"""``python -m gradescope.build [--out dist/gradescope_autograder.zip]``: the Gradescope autograder zip.

The zip (Gradescope's autograder specification) holds, at its top level:

* ``setup.sh``: run once, as root, when Gradescope builds the image:
  installs Python 3 and ``requirements.txt`` into a virtual environment;
* ``run_autograder``: run per submission (``gradescope.autograde``);
* ``requirements.txt``: the grader's pip packages (``REQUIREMENTS``);
* ``gradescope/`` (the modules that run there), ``mapping_assignment/``
  and ``grader/`` (their ``.py`` files), without the reference solutions
  (``SECRET_PATHS``): the expected outputs are precomputed, and a student
  who escapes the sandbox must find no solution;
* ``testcases/public`` and ``testcases/hidden``, every file of every case.

The same tree gives the same bytes: entries sorted, every time stamp
1980-01-01 00:00, modes 0644 (0755 for the two scripts), one compression
level. The zip is written atomically; a case without its expected outputs
stops the build (``BuildError``) and leaves no zip behind.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from grader.expected import BOUNDS_NAME, C_MAP_NAME, E_MAP_NAME, INFLATED_NAME
from mapping_assignment.atomic_write import write_bytes_atomically
from student_kit.zip_file import deterministic_zip

__all__ = [
    "DEFAULT_OUT",
    "EXECUTABLES",
    "PACKAGES",
    "REPO_ROOT",
    "REQUIREMENTS",
    "RUNTIME_MODULES",
    "SECRET_PATHS",
    "SUITES",
    "BuildError",
    "BuildSummary",
    "ZipEntry",
    "autograder_entries",
    "build_autograder",
    "main",
]

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = Path("dist/gradescope_autograder.zip")
# The two scripts Gradescope looks for, from gradescope/ to the zip's top level.
EXECUTABLES = ("setup.sh", "run_autograder")
PACKAGES = ("mapping_assignment", "grader")
RUNTIME_MODULES = ("__init__.py", "autograde.py", "deadline.py")
SECRET_PATHS = ("grader/reference", "grader/fast_reference.py", "grader/counting_reference.py")
SUITES = ("public", "hidden")
# pyproject.toml's runtime dependencies less rosbags, which only scripts/ (making cases) needs.
REQUIREMENTS = ("numpy>=1.24", "Pillow>=10")
_EXPECTED_FILES = (E_MAP_NAME, C_MAP_NAME, INFLATED_NAME, BOUNDS_NAME)


class BuildError(Exception):
    """The autograder cannot be built from this tree; the message names the path and what to do."""


class ZipEntry(NamedTuple):
    name: str  # path inside the zip, with /
    data: bytes
    executable: bool = False


class BuildSummary(NamedTuple):
    path: Path
    entries: int
    size: int  # bytes of the zip
    public_cases: int
    hidden_cases: int


def _is_secret(relative: str) -> bool:
    return any(relative == secret or relative.startswith(secret + "/") for secret in SECRET_PATHS)


def _regular_files(folder: Path, repo: Path) -> Iterable[Path]:
    for path in sorted(folder.rglob("*")):
        if path.is_symlink():
            raise BuildError(f"{path}: a symbolic link; the autograder takes regular files only, replace it")
        if path.is_file() and "__pycache__" not in path.relative_to(repo).parts:
            yield path


def _read(path: Path, repo: Path, executable: bool = False, name: str | None = None) -> ZipEntry:
    try:
        data = path.read_bytes()
    except OSError as error:
        raise BuildError(f"{path}: cannot be read ({error.strerror})") from None
    return ZipEntry(name if name is not None else path.relative_to(repo).as_posix(), data, executable)


def _package_entries(repo: Path) -> list[ZipEntry]:
    entries = []
    for package in PACKAGES:
        folder = repo / package
        if not (folder / "__init__.py").is_file():
            raise BuildError(f"{folder}: not a package (no __init__.py); build from the kit's repository")
        for path in _regular_files(folder, repo):
            relative = path.relative_to(repo).as_posix()
            if path.suffix == ".py" and not _is_secret(relative):
                entries.append(_read(path, repo))
    for module in RUNTIME_MODULES:
        entries.append(_read(repo / "gradescope" / module, repo))
    return entries


def _case_entries(repo: Path) -> tuple[list[ZipEntry], dict[str, int]]:
    entries: list[ZipEntry] = []
    counts: dict[str, int] = {}
    for suite in SUITES:
        folder = repo / "testcases" / suite
        cases = sorted(path for path in folder.iterdir() if path.is_dir()) if folder.is_dir() else []
        if not cases:
            raise BuildError(f"{folder}: no cases; run make testcases")
        for case in cases:
            missing = [name for name in ("case.txt",) if not (case / name).is_file()]
            missing += [f"expected/{name}" for name in _EXPECTED_FILES if not (case / "expected" / name).is_file()]
            if missing:
                raise BuildError(f"{case}: missing {', '.join(missing)}; run make testcases")
            entries.extend(_read(path, repo) for path in _regular_files(case, repo))
        counts[suite] = len(cases)
    return entries, counts


def autograder_entries(repo: Path = REPO_ROOT) -> tuple[list[ZipEntry], dict[str, int]]:
    """Every file of the zip, sorted by name, and the number of cases per suite."""
    scripts = [_read(repo / "gradescope" / name, repo, executable=True, name=name) for name in EXECUTABLES]
    requirements = ZipEntry("requirements.txt", "".join(f"{line}\n" for line in REQUIREMENTS).encode())
    cases, counts = _case_entries(repo)
    entries = [*scripts, requirements, *_package_entries(repo), *cases]
    names = [entry.name for entry in entries]
    if len(set(names)) != len(names):
        raise BuildError("two files of the zip have the same name; check gradescope/ for a stray setup.sh")
    return sorted(entries, key=lambda entry: entry.name), counts


def build_autograder(out: Path = DEFAULT_OUT, repo: Path = REPO_ROOT) -> BuildSummary:
    """Write the autograder zip to ``out`` (atomically); raises ``BuildError``."""
    entries, counts = autograder_entries(repo)
    executable = {entry.name for entry in entries if entry.executable}
    data = deterministic_zip(((entry.name, entry.data) for entry in entries), executable)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomically(out, data)
    return BuildSummary(out, len(entries), len(data), counts["public"], counts["hidden"])


def main(argv: list[str] | None = None) -> int:
    """Build the zip; returns the exit code (0, 1 when the tree cannot be built, 2 for bad arguments)."""
    parser = argparse.ArgumentParser(prog="python -m gradescope.build", description="Build the Gradescope autograder.")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the zip to write (default: %(default)s)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return int(stop.code or 0) if not isinstance(stop.code, str) else 2
    try:
        summary = build_autograder(args.out)
    except BuildError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(
        f"wrote {summary.path}: {summary.entries} files, {summary.size / 2**20:.1f} MiB; "
        f"{summary.public_cases} public and {summary.hidden_cases} hidden cases"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
