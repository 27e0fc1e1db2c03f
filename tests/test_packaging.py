"""Packaging: the license, constraints.txt (the tested versions) and what is pinned from it.

constraints.txt must pin every package pyproject.toml names, on every Python the kit supports, to a
version its requirement accepts, and everything make setup installs at the version installed; the
Gradescope autograder's requirements.txt is made of its lines.
"""

from __future__ import annotations

import importlib.metadata
import re
import sys
from pathlib import Path
from typing import Any

import pytest
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from conftest import REPO
from mapkit.gradescope import build
from mapkit.gradescope.build import read_constraints, requirements_text
from mapkit.shipping.errors import BuildError

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

DISTRIBUTION = "mapping-assignment-kit"
CONSTRAINTS = REPO / "constraints.txt"
# The Pythons the kit supports and CI or Gradescope's images run: python_version markers are checked on each.
PYTHONS = ("3.10", "3.11", "3.12", "3.13", "3.14")
# pyproject's runtime dependencies that the autograder leaves out: only scripts/ (making cases) needs them.
NOT_IN_THE_AUTOGRADER = {"rosbags", "pyyaml"}


def project() -> dict[str, Any]:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def declared() -> list[tuple[Requirement, str]]:
    """Every requirement of pyproject's project table, with its extra ("" for the runtime ones)."""
    table = project()["project"]
    found = [(Requirement(line), "") for line in table["dependencies"]]
    for extra, lines in table["optional-dependencies"].items():
        found += [(Requirement(line), extra) for line in lines]
    return found


def environment(python: str, extra: str = "") -> dict[str, str]:
    return {**default_environment(), "python_version": python, "python_full_version": f"{python}.0", "extra": extra}


def applies(requirement: Requirement, python: str, extra: str = "") -> bool:
    return requirement.marker is None or requirement.marker.evaluate(environment(python, extra))


def constraint_texts() -> list[str]:
    """constraints.txt's lines less comments and blank lines, as written."""
    lines = (line.split("#", 1)[0].strip() for line in CONSTRAINTS.read_text(encoding="utf-8").splitlines())
    return [line for line in lines if line]


def pins_for(python: str) -> dict[str, list[Requirement]]:
    """constraints.txt's lines that apply on ``python``, by package."""
    pins: dict[str, list[Requirement]] = {}
    for line in map(Requirement, constraint_texts()):
        if applies(line, python):
            pins.setdefault(canonicalize_name(line.name), []).append(line)
    return pins


def pinned_version(line: Requirement) -> str:
    (specifier,) = line.specifier
    assert specifier.operator == "==", f"constraints.txt: {line} is not package==version"
    return specifier.version


# --- the license ----------------------------------------------------------------------------


def test_the_license_is_an_spdx_string_with_its_file() -> None:
    table = project()
    assert table["project"]["license"] == "BSD-3-Clause"
    assert table["project"]["license-files"] == ["LICENSE"]
    text = (REPO / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("BSD 3-Clause License\n\nCopyright (c) 2026, The mapping assignment kit authors\n")
    assert "Neither the name of the copyright holder nor the names of its" in text
    # SPDX strings and license-files came in setuptools 77.0.0, which has no files on PyPI.
    (setuptools,) = [Requirement(line) for line in table["build-system"]["requires"] if line.startswith("setuptools")]
    assert "77.0.0" not in setuptools.specifier and "77.0.1" in setuptools.specifier


def test_the_installed_metadata_carries_the_license_expression() -> None:
    metadata = importlib.metadata.metadata(DISTRIBUTION)
    assert metadata["License-Expression"] == "BSD-3-Clause"
    assert metadata.get_all("License-File") == ["LICENSE"]


# --- constraints.txt -----------------------------------------------------------------------


@pytest.mark.parametrize("python", PYTHONS)
def test_constraints_pin_every_dependency_of_pyproject_to_a_version_it_accepts(python: str) -> None:
    pins = pins_for(python)
    unpinned, refused = [], []
    for requirement, extra in declared():
        if not applies(requirement, python, extra):
            continue
        lines = pins.get(canonicalize_name(requirement.name), [])
        if not lines:
            unpinned.append(requirement.name)
        refused += [f"{requirement}: {line}" for line in lines if pinned_version(line) not in requirement.specifier]
    assert not unpinned, f"constraints.txt pins no version of {unpinned} on Python {python}; add package==version"
    assert not refused, f"constraints.txt pins versions pyproject.toml refuses on Python {python}: {refused}"


@pytest.mark.parametrize("python", PYTHONS)
def test_constraints_pin_each_package_once_on_each_python(python: str) -> None:
    twice = {name: [str(line) for line in lines] for name, lines in pins_for(python).items() if len(lines) > 1}
    assert not twice, f"on Python {python} these have more than one pin: {twice}"
    assert all(pinned_version(Requirement(line)) for line in constraint_texts())


def test_the_build_reads_the_constraints_line_for_line() -> None:
    pins = read_constraints(CONSTRAINTS)
    assert [pin.text for pin in pins] == constraint_texts()
    assert [(pin.name, pin.version) for pin in pins] == [
        (line.name, pinned_version(line)) for line in map(Requirement, constraint_texts())
    ]


def installed_tree() -> dict[str, str]:
    """Every distribution make setup installed for this Python, by name, with its version.

    Walked from the kit's own metadata (its dev extra included) through each requirement's own, as pip
    resolves them: a tool installed into the venv by hand is not in it.
    """
    python = f"{sys.version_info.major}.{sys.version_info.minor}"
    found: dict[str, str] = {}
    todo = [(DISTRIBUTION, frozenset({"dev"}))]
    while todo:
        name, extras = todo.pop()
        distribution = importlib.metadata.distribution(name)
        if name != DISTRIBUTION:
            found[canonicalize_name(name)] = distribution.version
        for line in distribution.requires or []:
            requirement = Requirement(line)
            if any(applies(requirement, python, extra) for extra in {"", *extras}):
                key = canonicalize_name(requirement.name)
                if key not in found:
                    todo.append((requirement.name, frozenset(requirement.extras)))
    return found


def test_constraints_pin_everything_make_setup_installs_at_the_installed_version() -> None:
    python = f"{sys.version_info.major}.{sys.version_info.minor}"
    pins = pins_for(python)
    installed = installed_tree()
    assert {"numpy", "pytest", "packaging", "pluggy"} <= set(installed)
    unpinned = sorted(set(installed) - set(pins))
    assert not unpinned, f"constraints.txt pins no version of {unpinned} (.venv/bin/pip freeze --exclude-editable)"
    wrong = [
        f"{name} {version}, pinned {pinned_version(pins[name][0])}"
        for name, version in sorted(installed.items())
        if version != pinned_version(pins[name][0])
    ]
    assert not wrong, f"the venv is not at the pinned versions; run make setup (it installs with -c): {wrong}"


def test_make_setup_installs_with_the_constraints() -> None:
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    assert re.search(r"^\$\(INSTALLED\): pyproject\.toml constraints\.txt$", makefile, re.MULTILINE)
    assert "pip install --quiet -c constraints.txt -e '.[dev]'" in makefile


# --- the Gradescope autograder's requirements -------------------------------------------


def test_gradescope_requirements_are_the_constraints_pins_of_the_runtime_packages() -> None:
    runtime = {canonicalize_name(requirement.name) for requirement, extra in declared() if not extra}
    shipped = runtime - NOT_IN_THE_AUTOGRADER
    assert {canonicalize_name(name) for name in build.RUNTIME_PACKAGES} == shipped
    wanted = [line for line in constraint_texts() if canonicalize_name(Requirement(line).name) in shipped]
    lines = requirements_text().splitlines()
    assert lines[0].startswith("# ") and lines[1:] == wanted


def _repo_with_constraints(tmp_path: Path, text: str) -> Path:
    (tmp_path / "constraints.txt").write_text(text, encoding="utf-8")
    return tmp_path


def test_gradescope_requirements_keep_markers_and_leave_out_everything_else(tmp_path: Path) -> None:
    repo = _repo_with_constraints(
        tmp_path,
        "# a comment\n\nnumpy==2.0.1 ; python_version >= '3.11'  # newest\nnumpy==1.26.4; python_version < '3.11'\n"
        "pytest==9.0.0\nPillow==11.0.0\n",
    )
    assert requirements_text(repo).splitlines()[1:] == [
        "numpy==2.0.1 ; python_version >= '3.11'",
        "numpy==1.26.4; python_version < '3.11'",
        "Pillow==11.0.0",
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("numpy==2.0.1\nPillow>=10\n", r"constraints\.txt:2: 'Pillow>=10' is not package==version"),
        ("numpy==2.0.1;\nPillow==11.0.0\n", r"constraints\.txt:1: 'numpy==2\.0\.1;' is not package==version"),
        (
            "numpy==2.0.1\nPillow==11.0.0\nNumPy==1.26.4; python_version < '3.11'\n",
            r"constraints\.txt:3: NumPy is pinned on line 1 too; two lines for one package need a python_version",
        ),
        ("numpy==2.0.1\n", r"constraints\.txt: pins no version of pillow; add package==version"),
    ],
)
def test_a_bad_constraints_file_stops_the_build_naming_its_line(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(BuildError, match=message):
        requirements_text(_repo_with_constraints(tmp_path, text))


def test_a_missing_constraints_file_stops_the_build(tmp_path: Path) -> None:
    with pytest.raises(BuildError, match=r"constraints\.txt: cannot be read \(No such file or directory\)"):
        requirements_text(tmp_path)
