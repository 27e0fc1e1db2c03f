"""One base exception per package: every public error derives from the base in its package's ``errors.py``.

A package's ``errors.py`` holds its base, and every public exception class
of the kit's code (``mapkit``, ``mapping_assignment``, ``scripts``,
``bench``) derives from the base of the nearest package around it that has
one; a base derives from the next one out, so catching ``GraderError``
catches the sandbox's and the judge's too (docs/developers.md, "Errors").
Private classes (``_LineError``) and timeouts that derive from
``BaseException`` only (``OutOfTime``) are control flow, not errors, and
are left out. The classes are found by reading every source file and
imported to see what they derive from.
"""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

import pytest

from conftest import REPO
from mapkit.student_kit.contents import _RAYTRACE_CHECK_SOURCE, RAYTRACE_CHECK

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

SOURCES = ("mapkit", "mapping_assignment", "scripts", "bench")
# A file a build ships as a module of another package: its errors are that package's.
SHIPPED_AS = {_RAYTRACE_CHECK_SOURCE: RAYTRACE_CHECK}


def module_of(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def never_imported() -> set[Path]:
    """The files loaded as submissions and never imported (they use the course's import names): pytest skips them."""
    options = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["pytest"]["ini_options"]
    return {REPO / option.removeprefix("--ignore=") for option in options["addopts"] if option.startswith("--ignore=")}


def sources_with_classes() -> list[Path]:
    """Every importable source file of the kit that defines a public class at its top level."""
    skipped = never_imported()
    found = []
    for path in sorted(path for folder in SOURCES for path in (REPO / folder).rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        public = [node for node in tree.body if isinstance(node, ast.ClassDef) and not node.name.startswith("_")]
        if public and path not in skipped:
            found.append(path)
    return found


def error_classes(path: Path) -> list[type[Exception]]:
    """The public exception classes ``path`` defines, less the ``BaseException``-only timeouts."""
    module = importlib.import_module(module_of(path))
    return [
        value
        for name, value in vars(module).items()
        if isinstance(value, type)
        and value.__module__ == module.__name__
        and not name.startswith("_")
        and issubclass(value, Exception)
    ]


def package_base(package: str) -> type[Exception] | None:
    """The base in ``package``'s ``errors.py``, or in that of the nearest package around it; None if none has one."""
    parts = package.split(".")
    while parts:
        if (REPO.joinpath(*parts) / "errors.py").is_file():
            module = importlib.import_module(".".join([*parts, "errors"]))
            [name] = module.__all__
            base = getattr(module, name)
            assert isinstance(base, type) and issubclass(base, Exception)
            return base
        parts.pop()
    return None


def expected_base(path: Path) -> type[Exception] | None:
    """The base the errors of ``path`` must derive from: its package's, as the file ships."""
    relative = path.relative_to(REPO).as_posix()
    module = SHIPPED_AS.get(relative, module_of(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    return package_base(package)


def errors_files() -> list[Path]:
    return sorted(path for folder in SOURCES for path in (REPO / folder).rglob("errors.py"))


def misplaced(path: Path, errors: list[type[Exception]]) -> list[str]:
    """``module.Class(its bases): not a Base`` for each of ``errors``, defined in ``path``, lacking the base."""
    base = expected_base(path)
    wrong = []
    for error in errors:
        if base is not None and not issubclass(error, base):
            bases = ", ".join(f"{cls.__module__}.{cls.__name__}" for cls in error.__bases__)
            wrong.append(f"{module_of(path)}.{error.__name__}({bases}): not a {base.__name__}")
    return wrong


def every_misplaced_error() -> list[str]:
    return [line for path in sources_with_classes() for line in misplaced(path, error_classes(path))]


def test_every_error_derives_from_its_packages_base() -> None:
    assert REPO / "mapkit" / "shipping" / "closure.py" in sources_with_classes()
    assert every_misplaced_error() == []


def test_an_error_without_its_packages_base_is_found() -> None:
    # The check itself: a new ValueError in mapkit/shipping/ is refused, a BuildError there is not, and
    # raytrace_check's errors are mapping_assignment's, the package the kit ships it in.
    from mapkit.shipping.errors import BuildError
    from mapping_assignment.errors import AssignmentError

    class NewError(ValueError):
        pass

    class FitsError(BuildError):
        pass

    class SegmentsError(AssignmentError):
        pass

    assert misplaced(REPO / "mapkit" / "shipping" / "stray.py", [NewError, FitsError]) == [
        "mapkit.shipping.stray.NewError(builtins.ValueError): not a BuildError"
    ]
    assert misplaced(REPO / _RAYTRACE_CHECK_SOURCE, [SegmentsError]) == []
    assert misplaced(REPO / "mapkit" / "student_kit" / "other.py", [SegmentsError]) != []


def test_a_base_derives_from_the_base_of_the_package_around_it() -> None:
    chains = {}
    for path in errors_files():
        package = module_of(path).rpartition(".")[0]
        base = package_base(package)
        outer = package_base(package.rpartition(".")[0])
        assert base is not None
        chains[base.__qualname__] = outer.__qualname__ if outer is not None else None
        assert outer is None or issubclass(base, outer), f"{path}: {base.__qualname__} is not a {outer.__qualname__}"
    assert chains["SandboxError"] == chains["JudgeError"] == chains["AuditError"] == "GraderError"
    assert chains["SimulatorError"] == "ScriptError"


@pytest.mark.parametrize("path", errors_files(), ids=lambda path: path.relative_to(REPO).as_posix())
def test_an_errors_module_holds_one_documented_base_and_imports_only_other_bases(path: Path) -> None:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstring = ast.get_docstring(tree)
    assert docstring is not None and ">>> " in docstring and "issubclass(" in docstring, "a docstring with a doctest"
    classes = [node for node in tree.body if isinstance(node, ast.ClassDef)]
    module = importlib.import_module(module_of(path))
    assert [node.name for node in classes] == module.__all__, "one class, the base, and __all__ names it"
    assert ast.get_docstring(classes[0]), "the base says what its errors mean"
    for node in ast.walk(tree):
        # Cheap to import anywhere (the jail, layer 0): the standard library and other errors modules only.
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] in SOURCES:
            assert node.module.endswith(".errors"), f"{path.name} imports {node.module}"
        if isinstance(node, ast.Import):
            assert all(alias.name.split(".")[0] not in SOURCES for alias in node.names)
