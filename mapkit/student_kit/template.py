"""Fill in the kit's text files (README, Makefile) for one variant of the kit.

Two things are recognised, each checked so that a typo fails the build
instead of reaching students:

* a line ``@@if raytrace=stub`` (or ``=given``, or ``@@if hints=course``
  or ``=full``) opens a block that is kept only in that variant, up to a
  line ``@@end``; blocks do not nest, and the directive lines themselves
  are dropped;
* ``{{name}}`` is replaced by the value of ``name``; an unknown name is an
  error.

>>> stub = KitVariant("stub", "course")
>>> print(render_template("a\\n@@if raytrace=stub\\nb {{n}}\\n@@end\\nc\\n", "T", stub, {"n": "1"}), end="")
a
b 1
c
>>> render_template("a\\n@@if raytrace=stub\\nb\\n@@end\\n@@if hints=full\\nd\\n@@end\\n", "T", stub, {})
'a\\nb\\n'
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Literal, NamedTuple

from mapkit.student_kit.errors import StudentKitError

__all__ = ["HINT_LEVELS", "VARIANTS", "Hints", "KitVariant", "Raytrace", "TemplateError", "render_template"]

Raytrace = Literal["given", "stub"]
VARIANTS: tuple[Raytrace, ...] = ("given", "stub")
# course: the course's wording of the tasks and the rules cell-exact grading needs; full: step by step.
Hints = Literal["course", "full"]
HINT_LEVELS: tuple[Hints, ...] = ("course", "full")


class KitVariant(NamedTuple):
    raytrace: Raytrace
    hints: Hints


_CHOICES: dict[str, tuple[str, ...]] = {"raytrace": VARIANTS, "hints": HINT_LEVELS}
_IF = "@@if "
_END = "@@end"
_PLACEHOLDER = re.compile(r"\{\{([a-z_]+)\}\}")


class TemplateError(StudentKitError):
    """A template is malformed; the message names its file and line."""


def render_template(text: str, source: str, variant: KitVariant, values: Mapping[str, str]) -> str:
    """``text`` (the template at ``source``) for ``variant``, with ``values`` filled in."""
    chosen = variant._asdict()
    kept: list[str] = []
    block: tuple[str, str] | None = None  # the (key, value) of the open block
    opened = 0
    for number, line in enumerate(text.splitlines(keepends=True), start=1):
        directive = line.strip()
        if directive.startswith(_IF):
            key, _, wanted = directive[len(_IF) :].partition("=")
            if block is not None:
                raise TemplateError(f"{source}:{number}: @@if inside the @@if of line {opened}; blocks do not nest")
            if key not in _CHOICES:
                raise TemplateError(f"{source}:{number}: unknown choice {key!r}; use @@if raytrace=... or hints=...")
            if wanted not in _CHOICES[key]:
                known = ", ".join(_CHOICES[key])
                raise TemplateError(f"{source}:{number}: unknown {key} {wanted!r}; use one of {known}")
            block, opened = (key, wanted), number
            continue
        if directive == _END:
            if block is None:
                raise TemplateError(f"{source}:{number}: @@end without an @@if")
            block = None
            continue
        if directive.startswith("@@"):
            raise TemplateError(
                f"{source}:{number}: unknown directive {directive!r}; use @@if raytrace=..., @@if hints=... or @@end"
            )
        if block is None or chosen[block[0]] == block[1]:
            kept.append(_fill(line, values, source, number))
    if block is not None:
        raise TemplateError(f"{source}:{opened}: this @@if has no @@end")
    return "".join(kept)


def _fill(line: str, values: Mapping[str, str], source: str, number: int) -> str:
    def value(match: re.Match[str]) -> str:
        name = match.group(1)
        if name not in values:
            raise TemplateError(f"{source}:{number}: unknown placeholder {{{{{name}}}}}; known: {', '.join(values)}")
        return values[name]

    return _PLACEHOLDER.sub(value, line)
