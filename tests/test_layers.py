"""The packages' layers (docs/developers.md): no module imports from a layer above its own, nor by name.

Every import statement of the kit's code is read from its source (those
inside functions and under ``TYPE_CHECKING`` too) and placed in its layer;
so is every call that imports by name (``importlib.import_module``,
``__import__``, a module spec from a file path), which would get around the
check: each such call must be one of the few named here, with its reason.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from conftest import REPO

# Bottom up; a package may import from its own layer and the layers below. The longest prefix decides.
LAYERS: tuple[tuple[str, ...], ...] = (
    # config holds numbers only, errors exception classes only, and neither imports anything of the kit.
    ("mapkit.core", "mapkit.grader.config", "mapkit.grader.errors"),
    ("mapping_assignment", "mapkit.grader.sandbox"),
    ("mapkit.grader.judge", "mapkit.grader.levels"),
    ("mapkit.grader.outputs",),
    (
        "mapkit",
        "mapkit.grader",
        "mapkit.reference",
        "mapkit.shipping",
        "mapkit.student_kit",
        "mapkit.gradescope",
        "mapkit.kattis",
        "scripts",
        "bench",
    ),
)
SOURCES = ("mapkit", "mapping_assignment", "scripts", "bench")
# The calls that import by name, and why each is not a way around the layers.
BY_NAME: dict[str, str] = {
    "mapping_assignment/submission.py": "loads the student's file from its path: what a submission is",
    "mapkit/grader/sandbox/child.py": "preloads config.PRELOADED_MODULES (the standard library, numpy) in the jail",
}
BY_NAME_CALLS = {"import_module", "__import__", "spec_from_file_location", "module_from_spec"}


def layer_of(module: str) -> int | None:
    """The layer of ``module`` (its longest listed prefix), or None for a module outside the kit."""
    best: tuple[int, int] | None = None
    for layer, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > best[1]):
                best = (layer, len(prefix))
    return best[0] if best is not None else None


def module_of(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> list[str]:
    """What an import statement of ``module`` loads: ``from X import y`` loads ``X.y`` when that is a module."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:
        package = module.split(".") if is_package else module.split(".")[:-1]
        anchor = package[: len(package) - node.level + 1]
        base = ".".join([*anchor, base] if base else anchor)
    found = []
    for alias in node.names:
        name = f"{base}.{alias.name}"
        path = REPO / Path(*name.split("."))
        is_module = path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()
        found.append(name if is_module else base)
    return found


def kit_sources() -> list[Path]:
    return sorted(path for folder in SOURCES for path in (REPO / folder).rglob("*.py"))


def test_every_source_is_in_a_layer() -> None:
    assert kit_sources()
    assert [path for path in kit_sources() if layer_of(module_of(path)) is None] == []


def test_no_module_imports_from_a_layer_above_its_own() -> None:
    upward = []
    for path in kit_sources():
        module = module_of(path)
        own = layer_of(module)
        assert own is not None
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            for imported in imported_modules(node, module, path.name == "__init__.py"):
                layer = layer_of(imported)
                if layer is not None and layer > own:
                    upward.append(
                        f"{path.relative_to(REPO)}:{node.lineno}: layer {own} imports {imported} (layer {layer})"
                    )
    assert upward == []


def test_no_module_imports_by_name_but_those_named_here() -> None:
    found = set()
    for path in kit_sources():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call):
                called = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
                if called in BY_NAME_CALLS:
                    found.add(str(path.relative_to(REPO)))
    assert found == set(BY_NAME), "import by name only where BY_NAME says why"


@pytest.mark.parametrize(
    ("module", "layer"),
    [
        ("mapkit.core.cells", 0),
        ("mapkit.grader.config", 0),
        ("mapkit.grader.errors", 0),
        ("mapkit.grader.sandbox.jail", 1),
        ("mapping_assignment.runner", 1),
        ("mapkit.grader.judge.suite", 2),
        ("mapkit.grader.outputs.table", 3),
        ("mapkit.grader.cli", 4),
        ("scripts.make_testcases", 4),
        ("numpy", None),
    ],
)
def test_layer_of_takes_the_longest_prefix(module: str, layer: int | None) -> None:
    assert layer_of(module) == layer


def test_an_upward_import_is_found(tmp_path: Path) -> None:
    # The check itself: the core importing the grader's table is refused.
    node = ast.parse("from mapkit.grader.outputs import table\n").body[0]
    assert isinstance(node, ast.ImportFrom)
    [imported] = imported_modules(node, "mapkit.core.cells", False)
    assert (layer_of(imported), layer_of("mapkit.core.cells")) == (3, 0)
