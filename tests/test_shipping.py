"""The file selector of every build (``mapkit.shipping.closure``), on small repositories made in ``tmp_path``."""

from __future__ import annotations

from pathlib import Path, PurePosixPath

import pytest

from mapkit.shipping.closure import ClosureError, module_closure
from mapkit.shipping.never_shipped import SOLUTIONS


def make_repository(root: Path, files: dict[str, str]) -> Path:
    for path, text in files.items():
        target = root / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
    return root


BASE = {
    "kit/__init__.py": "",
    "kit/run.py": "import json\nfrom . import shared\n",
    "kit/shared.py": "import numpy as np\n",
    "kit/unused.py": "",
    "mapkit/__init__.py": "",
    "mapkit/reference/__init__.py": "",
    "mapkit/reference/fast.py": "",
}


def test_closure_holds_what_the_entries_import_and_their_packages(tmp_path: Path) -> None:
    repo = make_repository(tmp_path, BASE)
    files = module_closure(["kit.run"], repo, ("numpy",))
    assert sorted(map(str, files)) == ["kit/__init__.py", "kit/run.py", "kit/shared.py"]
    assert files[PurePosixPath("kit/run.py")] == BASE["kit/run.py"]


@pytest.mark.parametrize(
    "source",
    [
        "from mapkit.reference.fast import maps\n",
        "def later():\n    from mapkit.reference import fast\n",
        "def later():\n    import mapkit.reference.fast\n",
    ],
    ids=["at_module_level", "from_inside_a_function", "import_inside_a_function"],
)
def test_closure_refuses_a_solution_wherever_it_is_imported(tmp_path: Path, source: str) -> None:
    repo = make_repository(tmp_path, {**BASE, "kit/run.py": source})
    with pytest.raises(
        ClosureError, match=r"kit/run\.py:\d: imports mapkit\.reference.*nothing under mapkit/reference/ may ship"
    ):
        module_closure(["kit.run"], repo, ())


def test_closure_takes_a_solution_only_where_the_build_allows_it(tmp_path: Path) -> None:
    repo = make_repository(tmp_path, {**BASE, "kit/run.py": "from mapkit.reference import fast\n"})
    files = module_closure(["kit.run"], repo, (), allowed=(SOLUTIONS,))
    assert PurePosixPath("mapkit/reference/fast.py") in files


def test_closure_ignores_imports_only_a_type_checker_runs(tmp_path: Path) -> None:
    source = (
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import mapkit.reference.fast\n    import pandas\n"
    )
    repo = make_repository(tmp_path, {**BASE, "kit/run.py": source})
    assert sorted(map(str, module_closure(["kit.run"], repo, ()))) == ["kit/__init__.py", "kit/run.py"]


def test_closure_refuses_a_package_the_build_does_not_install(tmp_path: Path) -> None:
    repo = make_repository(tmp_path, BASE)
    with pytest.raises(ClosureError, match=r"kit/shared\.py:1: imports numpy, which is neither the standard library"):
        module_closure(["kit.run"], repo, ())


def test_closure_follows_the_course_names_to_the_runners_modules(tmp_path: Path) -> None:
    files = {
        "mapping_assignment/__init__.py": "",
        "mapping_assignment/grid_map.py": "",
        "mapping_assignment/local/__init__.py": "",
        "mapping_assignment/local/std_msgs.py": "",
        "mapping_assignment/mapping.py": "from grid_map import GridMap\nfrom local.std_msgs import Header\n",
    }
    repo = make_repository(tmp_path, files)
    found = sorted(map(str, module_closure(["mapping_assignment.mapping"], repo, ())))
    assert found == sorted(files)


def test_closure_names_the_import_of_a_missing_module(tmp_path: Path) -> None:
    repo = make_repository(tmp_path, {**BASE, "kit/run.py": "\n\nfrom kit import gone\nimport kit.gone\n"})
    with pytest.raises(ClosureError, match=r"kit/run\.py:4: imports kit\.gone, and there is no such module"):
        module_closure(["kit.run"], repo, ())


def test_closure_gives_a_substitute_under_the_modules_name(tmp_path: Path) -> None:
    repo = make_repository(tmp_path, {**BASE, "kit/run.py": "from kit import shared, extra\n"})
    files = module_closure(["kit.run", "kit.extra"], repo, (), {"kit.shared": "", "kit.extra": "import json\n"})
    assert files[PurePosixPath("kit/shared.py")] == ""
    assert files[PurePosixPath("kit/extra.py")] == "import json\n"


def test_closure_leaves_out_an_optional_import_without_refusing_it(tmp_path: Path) -> None:
    source = (
        "try:\n    from mapkit.reference import fast\nexcept ModuleNotFoundError:\n    fast = None\n"
        "try:\n    import kit.unused\nexcept ValueError:\n    pass\n"
    )
    repo = make_repository(tmp_path, {**BASE, "kit/run.py": source})
    files = module_closure(["kit.run"], repo, ())
    # The import a ModuleNotFoundError handler covers is not followed; one under another handler is.
    assert sorted(map(str, files)) == ["kit/__init__.py", "kit/run.py", "kit/unused.py"]
