"""``python -m mapkit.gradescope.build [--out dist/gradescope_autograder.zip]``: the Gradescope autograder zip.

The zip (Gradescope's autograder specification) holds, at its top level:

* ``setup.sh``: run once, as root, when Gradescope builds the image:
  installs Python 3 and ``requirements.txt`` into a virtual environment;
* ``run_autograder``: run per submission (``mapkit.gradescope.autograde``);
* ``requirements.txt``: the grader's pip packages (``RUNTIME_PACKAGES``) at
  the versions CI tests: their lines of the repository's ``constraints.txt``,
  markers and all (``requirements_text``), so no version is written twice;
* the Python files the autograder's programs load (``PROGRAMS``: the
  autograder, the grader and its sandboxed child), chosen by
  ``mapkit.shipping.closure``, which refuses any solution: the expected outputs are
  precomputed, and a student who escapes the sandbox must find none;
* ``testcases/public`` and ``testcases/hidden``, every file of every case;
  and, when the course grades the noise level in every suite
  (``mapkit.grader.config.NOISE_IN_ALL_SUITES``), ``testcases/noise_public`` and
  ``testcases/noise_hidden`` with their truths, so the autograder (which
  grades ``--suite all``) gives each noisy case its own test. With the
  switch off (the default) the zip holds no noisy case.

The same tree gives the same bytes: entries sorted, every time stamp
1980-01-01 00:00, modes 0644 (0755 for the two scripts), one compression
level. The zip is written atomically; a case without its expected outputs
stops the build (``BuildError``) and leaves no zip behind.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from mapkit.core.atomic_write import write_bytes_atomically
from mapkit.core.case import EXPECTED_DIR, LOG_NAME, is_case_folder
from mapkit.core.expected import BOUNDS_NAME, C_MAP_NAME, E_MAP_NAME, INFLATED_NAME
from mapkit.grader import config
from mapkit.grader.levels.noise_truth import DYNAMIC_NAME, SCORES_NAME, TRUTH_NAME
from mapkit.shipping.build_command import run_build
from mapkit.shipping.closure import ClosureError, module_closure
from mapkit.shipping.errors import BuildError
from mapkit.shipping.zip_file import deterministic_zip

__all__ = [
    "CONSTRAINTS",
    "DEFAULT_OUT",
    "EXECUTABLES",
    "PROGRAMS",
    "REPO_ROOT",
    "RUNTIME_PACKAGES",
    "SUITES",
    "BuildSummary",
    "Pin",
    "ZipEntry",
    "autograder_entries",
    "build_autograder",
    "main",
    "normalized_name",
    "read_constraints",
    "requirements_text",
]

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_OUT = Path("dist/gradescope_autograder.zip")
# The two scripts Gradescope looks for, from gradescope/ to the zip's top level.
EXECUTABLES = ("setup.sh", "run_autograder")
PROGRAMS = ("mapkit.gradescope.autograde", "mapkit.grader.__main__", "mapkit.grader.sandbox.child")
THIRD_PARTY = ("numpy", "PIL")  # what RUNTIME_PACKAGES install, as imported
SUITES = ("public", "hidden")
# pyproject.toml's runtime dependencies less rosbags and PyYAML, which only scripts/ (making cases) needs.
RUNTIME_PACKAGES = ("numpy", "Pillow")
# At the repository's root: the versions make setup installs and CI tests, one package==version a line.
CONSTRAINTS = "constraints.txt"
# name==version, then optionally ; and an environment marker (pip freeze's names and versions).
_PIN = re.compile(r"(?P<name>[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?)==(?P<version>[A-Za-z0-9.!+_-]+)")
_EXPECTED_FILES = (E_MAP_NAME, C_MAP_NAME, INFLATED_NAME, BOUNDS_NAME)
_NOISE_FILES = (TRUTH_NAME, DYNAMIC_NAME, SCORES_NAME)


class ZipEntry(NamedTuple):
    name: str  # path inside the zip, with /
    data: bytes
    executable: bool = False


class Pin(NamedTuple):
    name: str  # as the file spells it
    version: str
    marker: str  # the environment marker after ";", or ""
    line: int  # 1-based
    text: str  # the line without its comment and outer spaces


class BuildSummary(NamedTuple):
    path: Path
    entries: int
    size: int  # bytes of the zip
    public_cases: int
    hidden_cases: int
    noise_cases: int = 0  # of the noise level, public and hidden


def normalized_name(name: str) -> str:
    """A package's name as pip compares them (PEP 503).

    >>> normalized_name("Typing_Extensions"), normalized_name("ruamel.yaml")
    ('typing-extensions', 'ruamel-yaml')
    """
    return re.sub(r"[-_.]+", "-", name).lower()


def read_constraints(path: Path) -> list[Pin]:
    """Every pin of a constraints file (``#`` comments and blank lines skipped); raises ``BuildError``.

    A package may have several lines only when each has a marker (a release for older Pythons beside the
    newer one's).
    """
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        reason = error.strerror if isinstance(error, OSError) else "not UTF-8 text"
        raise BuildError(f"{path}: cannot be read ({reason}); it pins the versions the autograder installs") from None
    pins: list[Pin] = []
    for number, raw in enumerate(lines, start=1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        requirement, _, marker = (part.strip() for part in text.partition(";"))
        match = _PIN.fullmatch(requirement)
        if match is None or (";" in text and not marker):
            raise BuildError(
                f"{path}:{number}: {text!r} is not package==version, optionally followed by ; and a marker"
            )
        pins.append(Pin(match["name"], match["version"], marker, number, text))
    seen: dict[str, Pin] = {}
    for pin in pins:
        first = seen.setdefault(normalized_name(pin.name), pin)
        if first is not pin and not (first.marker and pin.marker):
            raise BuildError(
                f"{path}:{pin.line}: {pin.name} is pinned on line {first.line} too; "
                "two lines for one package need a python_version marker each"
            )
    return pins


def requirements_text(repo: Path = REPO_ROOT) -> str:
    """The zip's requirements.txt: the lines of ``CONSTRAINTS`` that pin ``RUNTIME_PACKAGES``, in its order."""
    path = repo / CONSTRAINTS
    pins = read_constraints(path)
    wanted = {normalized_name(name) for name in RUNTIME_PACKAGES}
    unpinned = sorted(wanted - {normalized_name(pin.name) for pin in pins})
    if unpinned:
        raise BuildError(f"{path}: pins no version of {', '.join(unpinned)}; add package==version (pip freeze)")
    header = f"# {' and '.join(RUNTIME_PACKAGES)} at the versions CI tests: their lines of the kit's {CONSTRAINTS}."
    return "".join(f"{line}\n" for line in [header, *(pin.text for pin in pins if normalized_name(pin.name) in wanted)])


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
    try:
        modules = module_closure(PROGRAMS, repo, THIRD_PARTY)
    except ClosureError as error:
        raise BuildError(f"the autograder's Python files cannot be chosen: {error}") from None
    return [ZipEntry(str(path), text.encode("utf-8")) for path, text in modules.items()]


def _case_entries(repo: Path, noise: bool) -> tuple[list[ZipEntry], dict[str, int]]:
    entries: list[ZipEntry] = []
    counts: dict[str, int] = {}
    for suite in (*SUITES, *(config.NOISE_SUITES if noise else ())):
        folder = repo / "testcases" / suite
        # Every folder of a suite ships, so one without its log is an error, not something to pass over.
        cases = sorted(path for path in folder.iterdir() if path.is_dir()) if folder.is_dir() else []
        if not cases:
            raise BuildError(f"{folder}: no cases; run make testcases")
        needed = (*_EXPECTED_FILES, *(_NOISE_FILES if suite in config.NOISE_SUITES else ()))
        for case in cases:
            missing = [] if is_case_folder(case) else [LOG_NAME]
            missing += [f"{EXPECTED_DIR}/{name}" for name in needed if not (case / EXPECTED_DIR / name).is_file()]
            if missing:
                raise BuildError(f"{case}: missing {', '.join(missing)}; run make testcases")
            entries.extend(_read(path, repo) for path in _regular_files(case, repo))
        counts[suite] = len(cases)
    return entries, counts


def autograder_entries(repo: Path = REPO_ROOT, noise: bool | None = None) -> tuple[list[ZipEntry], dict[str, int]]:
    """Every file of the zip, sorted by name, and the number of cases per suite.

    ``noise`` (default: ``config.NOISE_IN_ALL_SUITES``) ships the noise level's suites too.
    """
    scripts = [_read(repo / "mapkit" / "gradescope" / name, repo, executable=True, name=name) for name in EXECUTABLES]
    cases, counts = _case_entries(repo, config.NOISE_IN_ALL_SUITES if noise is None else noise)
    requirements = ZipEntry("requirements.txt", requirements_text(repo).encode())
    entries = [*scripts, requirements, *_package_entries(repo), *cases]
    names = [entry.name for entry in entries]
    if len(set(names)) != len(names):
        raise BuildError("two files of the zip have the same name; check gradescope/ for a stray setup.sh")
    return sorted(entries, key=lambda entry: entry.name), counts


def build_autograder(out: Path = DEFAULT_OUT, repo: Path = REPO_ROOT, noise: bool | None = None) -> BuildSummary:
    """Write the autograder zip to ``out`` (atomically); raises ``BuildError``. ``noise``: ``autograder_entries``'s."""
    entries, counts = autograder_entries(repo, noise)
    executable = {entry.name for entry in entries if entry.executable}
    data = deterministic_zip(((entry.name, entry.data) for entry in entries), executable)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomically(out, data)
    noisy = sum(counts.get(suite, 0) for suite in config.NOISE_SUITES)
    return BuildSummary(out, len(entries), len(data), counts["public"], counts["hidden"], noisy)


def _build(args: argparse.Namespace) -> str:
    summary = build_autograder(args.out)
    return (
        f"wrote {summary.path}: {summary.entries} files, {summary.size / 2**20:.1f} MiB; "
        f"{summary.public_cases} public and {summary.hidden_cases} hidden cases"
        + (f", {summary.noise_cases} of the noise level" if summary.noise_cases else "")
    )


def main(argv: list[str] | None = None) -> int:
    """Build the zip; the exit code of ``mapkit.shipping.build_command.run_build``."""
    parser = argparse.ArgumentParser(
        prog="python -m mapkit.gradescope.build", description="Build the Gradescope autograder."
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the zip to write (default: %(default)s)")
    return run_build(parser, _build, argv)


if __name__ == "__main__":
    sys.exit(main())
