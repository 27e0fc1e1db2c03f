"""The one file selector of every build: the repository's modules a program imports, found by reading them.

``module_closure`` starts from the modules a build runs (its entries) and
follows every import of the repository's own packages, at any depth and in
functions too (an import inside a function runs when it is called), but not
under ``if TYPE_CHECKING:``. A build then holds exactly the files its
programs load, with their packages' ``__init__.py``. It refuses, naming the
importing file and line:

* a module under ``never_shipped.NEVER_SHIPPED`` (the solutions, the staff's
  tools), unless the build names its prefix in ``allowed`` (the Kattis
  package's accepted submissions are the reference, for the judges only);
* an import of anything that is neither the standard library, one of the
  build's ``third_party`` packages nor the repository's, so a new dependency
  cannot slip into a build unnoticed.

The course's import names (``from grid_map import GridMap``,
``from local.geometry_msgs import ...``) are followed to the modules the
runner registers under them (``COURSE_NAMES``). A module can be given
another source (``substitutes``): the build gets that text under the
module's name, wherever it is imported.

>>> files = module_closure(["mapkit.kattis.case_input"], Path(__file__).resolve().parents[2], ("numpy",))
>>> sorted(str(path) for path in files)[:3]
['mapkit/__init__.py', 'mapkit/core/__init__.py', 'mapkit/core/atomic_write.py']
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path, PurePosixPath

from mapkit.shipping.errors import BuildError
from mapkit.shipping.never_shipped import NEVER_SHIPPED

__all__ = ["COURSE_NAMES", "ClosureError", "module_closure", "module_name", "repository_packages"]

COURSE_NAMES = {"grid_map": "mapping_assignment.grid_map", "local": "mapping_assignment.local"}


class ClosureError(BuildError):
    """A module cannot go into a build; the message names the file, the line and the import."""


def module_name(path: str) -> str:
    """``mapkit/grader/cli.py`` -> ``mapkit.grader.cli``; ``mapkit/grader/__init__.py`` -> ``mapkit.grader``."""
    parts = path.removesuffix(".py").split("/")
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def repository_packages(root: Path) -> frozenset[str]:
    """The top-level packages of the repository at ``root`` (folders with an ``__init__.py``)."""
    return frozenset(path.parent.name for path in root.glob("*/__init__.py"))


def _module_path(name: str, root: Path) -> PurePosixPath | None:
    parts = name.split(".")
    for candidate in (PurePosixPath(*parts).with_suffix(".py"), PurePosixPath(*parts, "__init__.py")):
        if (root / candidate).is_file():
            return candidate
    return None


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _catches_a_missing_module(handler: ast.ExceptHandler) -> bool:
    caught = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
    return any(isinstance(name, ast.Name) and name.id in ("ImportError", "ModuleNotFoundError") for name in caught)


def _imports(tree: ast.AST) -> Iterable[ast.Import | ast.ImportFrom]:
    """Every import statement, except those only a type checker runs and those a build may lack.

    An import in the body of a ``try`` that catches ``ModuleNotFoundError``
    (or ``ImportError``) is optional: the module runs without it, so a build
    neither follows it nor refuses it (the staff's reference, absent from
    every build, is found that way).
    """
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
            continue
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Try) and any(_catches_a_missing_module(handler) for handler in node.handlers):
            stack.extend([*node.handlers, *node.orelse, *node.finalbody])
            continue
        stack.extend(ast.iter_child_nodes(node))


def _course_name(name: str) -> str:
    top, dot, rest = name.partition(".")
    return COURSE_NAMES[top] + dot + rest if top in COURSE_NAMES else name


def _imported_names(node: ast.Import | ast.ImportFrom, module: str, is_package: bool, root: Path) -> list[str]:
    """The modules an import statement of ``module`` may load (a ``from X import y`` may load ``X.y``)."""
    if isinstance(node, ast.Import):
        return [_course_name(alias.name) for alias in node.names]
    base = node.module or ""
    if node.level:
        package = module.split(".") if is_package else module.split(".")[:-1]
        anchor = package[: len(package) - node.level + 1]
        base = ".".join([*anchor, base] if base else anchor)
    base = _course_name(base)
    if base == "__future__":
        return []
    names = [base]
    names += [f"{base}.{alias.name}" for alias in node.names if _module_path(f"{base}.{alias.name}", root) is not None]
    return names


def module_closure(
    entries: Iterable[str],
    root: Path,
    third_party: Iterable[str],
    substitutes: Mapping[str, str] | None = None,
    allowed: tuple[str, ...] = (),
) -> dict[PurePosixPath, str]:
    """The source of every repository module ``entries`` load, keyed by its path relative to ``root``.

    ``third_party`` are the top-level names of the packages the build's
    Python has besides the standard library; ``allowed`` the prefixes of
    ``NEVER_SHIPPED`` this build may hold. Raises ``ClosureError``.
    """
    ours = repository_packages(root)
    outside = frozenset(third_party) | sys.stdlib_module_names
    substitutes = dict(substitutes or {})
    found: dict[PurePosixPath, str] = {}
    pending = [(name, "the build's entries") for name in entries]
    seen: set[str] = set()
    while pending:
        name, importer = pending.pop()
        if name in seen:
            continue
        seen.add(name)
        top = name.split(".")[0]
        if top not in ours:
            if top not in outside:
                raise ClosureError(
                    f"{importer}: imports {name}, which is neither the standard library, "
                    f"{', '.join(sorted(third_party)) or 'a package the build installs'} nor the repository's; "
                    "import it only where the build does not need it, or substitute the module"
                )
            continue
        parts = name.split(".")
        pending.extend((".".join(parts[:depth]), importer) for depth in range(1, len(parts)))  # its packages
        path = _module_path(name, root)
        if path is None and name in substitutes:
            path = PurePosixPath(*parts).with_suffix(".py")
        if path is None:
            raise ClosureError(f"{importer}: imports {name}, and there is no such module under {root}")
        secret = [prefix for prefix in NEVER_SHIPPED if str(path).startswith(prefix) and prefix not in allowed]
        if secret:
            raise ClosureError(f"{importer}: imports {name}, and nothing under {secret[0]} may ship")
        text = substitutes.pop(name) if name in substitutes else (root / path).read_text(encoding="utf-8")
        found[path] = text
        tree = ast.parse(text, filename=str(path))
        for node in _imports(tree):
            for imported in _imported_names(node, name, path.name == "__init__.py", root):
                pending.append((imported, f"{path}:{node.lineno}"))
    return found
