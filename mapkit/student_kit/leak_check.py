"""Check that no file of the kit carries a solution or a hidden case.

The secrets are the solutions (``mapkit.shipping.never_shipped.SOLUTION_SOURCES``)
and every file under ``testcases/hidden`` and ``testcases/noise_hidden``
(``HIDDEN_SUITES``). A kit file leaks

* a solution when it holds a line of one (stripped, at least
  ``MIN_LINE_LENGTH`` characters, not an import, and not a line of the
  student stub, which is public and shares the course's given methods);
* a hidden case when it is byte for byte one of its files (of at least
  ``MIN_COPY_BYTES``: a ``case.json`` of ``{}`` says nothing about a case), or
  names one of the hidden cases.

The student file is compared with itself, so it gets a check of its own
(``unsolved_problems``): the methods students write (``update_map``,
``inflate_map``, and ``raytrace`` in the stub variant) must hold no loop and
no comprehension, which every solution needs and the course's stub,
straight-line code around "Fill in your solution here", has not. Nor may
any method of the noise level's ``CountingMapping``, whose stub only hands
each scan to ``Mapping.update_map``.

>>> secret = {"ref.py": "x = 1\\ncells = [trace(a, b) for a, b in pairs_of_cells]\\n"}
>>> find_leaks({"kit.py": b"cells = [trace(a, b) for a, b in pairs_of_cells]\\n"}, secret, set(), {})
['kit.py:1: holds line 2 of ref.py (cells = [trace(a, b) for a, b in pairs_of_cells]); the kit must not ship it']
"""

from __future__ import annotations

import ast
import hashlib
import re
from collections.abc import Collection, Mapping
from pathlib import Path

from mapkit.shipping.never_shipped import SOLUTION_SOURCES

__all__ = [
    "HIDDEN_SUITES",
    "MIN_COPY_BYTES",
    "MIN_LINE_LENGTH",
    "find_leaks",
    "hidden_case_files",
    "secret_lines",
    "unsolved_problems",
]

HIDDEN_SUITES: tuple[str, ...] = ("testcases/hidden", "testcases/noise_hidden")
MIN_LINE_LENGTH = 30
MIN_COPY_BYTES = 64
_STUB = "mapping_assignment/mapping.py"
_COUNTING_CLASS = "CountingMapping"  # every one of its methods is the student's to write
_LOOPS = (ast.For, ast.AsyncFor, ast.While, ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp)
_IMPORT = re.compile(r"^(from\s+\S+\s+)?import\s")


def secret_lines(repo: Path) -> dict[str, str]:
    """The text of each secret source of ``repo`` that exists, by its path."""
    return {name: (repo / name).read_text(encoding="utf-8") for name in SOLUTION_SOURCES if (repo / name).is_file()}


def hidden_case_files(repo: Path) -> dict[str, bytes]:
    """The files under the ``HIDDEN_SUITES`` of ``repo``, by their path."""
    files = []
    for suite in HIDDEN_SUITES:
        folder = repo / suite
        files += sorted(path for path in folder.rglob("*") if path.is_file()) if folder.is_dir() else []
    return {path.relative_to(repo).as_posix(): path.read_bytes() for path in files}


def _distinctive(secret: str, common: Collection[str]) -> dict[str, int]:
    """The lines of ``secret`` that identify it, with their line numbers."""
    found: dict[str, int] = {}
    for number, line in enumerate(secret.splitlines(), start=1):
        text = line.strip()
        if len(text) >= MIN_LINE_LENGTH and not _IMPORT.match(text) and text not in common:
            found.setdefault(text, number)
    return found


def find_leaks(
    files: Mapping[str, bytes], secrets: Mapping[str, str], hidden_cases: Collection[str], hidden: Mapping[str, bytes]
) -> list[str]:
    """Every leak in ``files`` (kit path -> content), as ``file:line: what``.

    ``secrets`` are the secret sources by path (see ``secret_lines``),
    ``hidden_cases`` the names of the hidden cases and ``hidden`` their files.
    """
    stub = files.get(_STUB, b"").decode("utf-8", "replace")
    stub_lines = {line.strip() for line in stub.splitlines()}
    signatures = {name: _distinctive(text, stub_lines) for name, text in secrets.items()}
    hidden_digests = {
        hashlib.sha256(content).hexdigest(): path for path, content in hidden.items() if len(content) >= MIN_COPY_BYTES
    }
    names = [(name, re.compile(rf"\b{re.escape(name)}\b")) for name in sorted(hidden_cases)]
    leaks = []
    for path, content in sorted(files.items()):
        copy = hidden_digests.get(hashlib.sha256(content).hexdigest())
        if copy is not None:
            leaks.append(f"{path}: is a copy of {copy}, a hidden case's file")
        try:
            text = content.decode("utf-8")
        except UnicodeDecodeError:
            continue  # a picture: only a copy of a hidden one could leak, checked above
        for number, line in enumerate(text.splitlines(), start=1):
            stripped = line.strip()
            for name, lines in signatures.items():
                if stripped in lines:
                    where = f"line {lines[stripped]} of {name}"
                    leaks.append(f"{path}:{number}: holds {where} ({stripped}); the kit must not ship it")
            leaks.extend(
                f"{path}:{number}: names the hidden case {name}" for name, pattern in names if pattern.search(line)
            )
    return leaks


def _looping_methods(path: str, cls: ast.ClassDef, methods: Collection[str] | None) -> list[str]:
    """A problem for each method of ``cls`` (of ``methods``, or every one for None) that holds a loop."""
    problems = []
    for method in cls.body:
        if not isinstance(method, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        if methods is not None and method.name not in methods:
            continue
        loops = [node for node in ast.walk(method) if isinstance(node, _LOOPS)]
        if loops:
            name = method.name if cls.name == "Mapping" else f"{cls.name}.{method.name}"
            problems.append(
                f"{path}:{loops[0].lineno}: {name} holds a loop or a comprehension; the kit must ship the unsolved stub"
            )
    return problems


def unsolved_problems(source: str, path: str, methods: Collection[str]) -> list[str]:
    """Why the student file at ``path`` may hold a solution: a loop in one of ``methods`` of ``Mapping``,
    or in any method of ``CountingMapping``.

    >>> solved = "class Mapping:\\n    def inflate_map(self, m):\\n        return [c for c in m]\\n"
    >>> unsolved_problems(solved, "m.py", ["inflate_map"])
    ['m.py:3: inflate_map holds a loop or a comprehension; the kit must ship the unsolved stub']
    >>> counting = "class Mapping:\\n    pass\\nclass CountingMapping(Mapping):\\n    def hits(self):\\n"
    >>> counting += "        while 1: pass\\n"
    >>> unsolved_problems(counting, "m.py", ["update_map"])
    ['m.py:5: CountingMapping.hits holds a loop or a comprehension; the kit must ship the unsolved stub']
    """
    tree = ast.parse(source, path)
    classes = {node.name: node for node in tree.body if isinstance(node, ast.ClassDef)}
    if "Mapping" not in classes:
        return [f"{path}: defines no class Mapping; the kit must ship the student stub"]
    problems = _looping_methods(path, classes["Mapping"], methods)
    if _COUNTING_CLASS in classes:
        problems += _looping_methods(path, classes[_COUNTING_CLASS], None)
    return problems
