"""The RAYTRACE=stub student file: the kit's ``mapping.py`` with ``raytrace`` left for the student.

``stub_raytrace`` rewrites only the method ``Mapping.raytrace`` of the
repository's stub: its ``def`` line and the first part of its docstring stay
as they are, the docstring gains the course's algorithm in prose as a specification,
and the body becomes a ``raise NotImplementedError`` that says what to do.
Every other line of the file is kept byte for byte, so the two variants of
the kit never drift apart.

Raising rather than returning ``[]``: an empty list would give maps with
every occupied cell and no free cell, which look nearly right and earn the
E points while hiding the cause; the exception stops the first
``update_map`` that calls ``raytrace`` with a traceback that ends in this
method, and the raytrace check prints "not written yet". A student who works
on the E level first never calls ``raytrace`` and is not disturbed.
"""

from __future__ import annotations

import ast

from mapkit.student_kit.errors import StudentKitError

__all__ = ["NOT_WRITTEN_MESSAGE", "SPECIFICATION", "RaytraceStubError", "stub_raytrace"]

# The message, in the pieces the stub's source spells it in (no quotes or backslashes in them).
_MESSAGE_PARTS = (
    "raytrace(start, end) is not written yet: write it in mapping.py ",
    "(its docstring describes the course's algorithm); make test checks it",
)
NOT_WRITTEN_MESSAGE = "".join(_MESSAGE_PARTS)

# Appended to the docstring, indented like it: the course's algorithm (../shared/dd2410/README.md) in prose,
# which says what to write without being code to copy (the check's segments are data, not a traversal).
SPECIFICATION = """\
Write this method yourself: it is part of the assignment. `make test`
compares it with the course's traversals of thousands of segments and
prints the first ones where your cells differ.

The course's algorithm walks from cell to cell along the line from
start to end, one step at a time, either in x or in y, always towards
end: dx + dy steps in all, where dx and dy are how many cells end lies
from start in x and in y. Before each step it adds the cell it stands on
to the list. It chooses the step with an error term, which starts as dx
minus dy: while the error term is greater than zero the walk steps in x
and the error term shrinks by twice dy; otherwise it steps in y and the
error term grows by twice dx.

When the error term is exactly zero, the line runs through the corner of
two cells: before stepping in y the walk then also adds the cell one
step further in x (the extra cell of a tie, above).

The list begins with start, never holds end, and is empty when
start == end. Any order of the cells is fine; return a list of (x, y)
tuples of ints."""


class RaytraceStubError(StudentKitError):
    """The student file is not shaped as expected; the message names the file, the line and what to fix."""


def _raytrace_method(tree: ast.Module, filename: str) -> ast.FunctionDef:
    classes = [node for node in tree.body if isinstance(node, ast.ClassDef) and node.name == "Mapping"]
    if len(classes) != 1:
        raise RaytraceStubError(f"{filename}: expected one class Mapping at the top level, found {len(classes)}")
    methods = [node for node in classes[0].body if isinstance(node, ast.FunctionDef) and node.name == "raytrace"]
    if len(methods) != 1:
        raise RaytraceStubError(f"{filename}:{classes[0].lineno}: class Mapping must define raytrace exactly once")
    return methods[0]


def stub_raytrace(source: str, filename: str = "mapping_assignment/mapping.py") -> str:
    r"""``source`` (the student file) with ``Mapping.raytrace`` turned into a specified stub.

    >>> quotes = '"' * 3
    >>> method = f"    def raytrace(self, start, end):\n        {quotes}Cells.{quotes}\n        return []\n"
    >>> text = "class Mapping:\n" + method
    >>> stub = stub_raytrace(text)
    >>> stub.splitlines()[2].strip().strip(quotes), "return []" in stub, "raise NotImplementedError(" in stub
    ('Cells.', False, True)
    """
    tree = ast.parse(source, filename)
    method = _raytrace_method(tree, filename)
    first = method.body[0]
    if ast.get_docstring(method) is None:
        raise RaytraceStubError(f"{filename}:{method.lineno}: raytrace has no docstring to extend")
    lines = source.splitlines(keepends=True)
    docstring = ast.get_source_segment(source, first) or ""
    if not (docstring.startswith('"""') and docstring.endswith('"""')) or method.end_lineno is None:
        raise RaytraceStubError(f'{filename}:{first.lineno}: the docstring of raytrace must be a """ string')
    indent = " " * first.col_offset
    opened = lines[first.lineno - 1][: first.col_offset]
    if opened.strip():
        raise RaytraceStubError(f"{filename}:{first.lineno}: the docstring of raytrace must start its own line")
    text = docstring[:-3].rstrip()
    specification = "".join(f"{indent}{line}".rstrip() + "\n" for line in SPECIFICATION.splitlines())
    message = "".join(f'{indent}    "{part}"\n' for part in _MESSAGE_PARTS)
    body = f'{indent}{text}\n\n{specification}{indent}"""\n{indent}raise NotImplementedError(\n{message}{indent})\n'
    result = "".join(lines[: first.lineno - 1]) + body + "".join(lines[method.end_lineno :])
    _check_result(result, filename)
    return result


def _check_result(result: str, filename: str) -> None:
    """The rewritten file must parse and keep the signature of raytrace."""
    try:
        tree = ast.parse(result, filename)
    except SyntaxError as error:
        raise RaytraceStubError(f"{filename}:{error.lineno}: the raytrace stub does not parse: {error.msg}") from None
    method = _raytrace_method(tree, filename)
    names = [argument.arg for argument in method.args.args]
    if names != ["self", "start", "end"]:
        raise RaytraceStubError(f"{filename}:{method.lineno}: raytrace must take (self, start, end), not {names}")
