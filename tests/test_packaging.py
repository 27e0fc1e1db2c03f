"""Packaging: the license, as pyproject.toml declares it and the installed metadata carries it."""

from __future__ import annotations

import importlib.metadata
import sys
from typing import Any

from packaging.requirements import Requirement

from conftest import REPO

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

DISTRIBUTION = "mapping-assignment-kit"


def project() -> dict[str, Any]:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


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
