r"""Student-controlled text made harmless where staff read it: a terminal, a spreadsheet, a folder.

A submission's name comes from its folder or file name, and its path,
file names, messages and output from the student too. Printed as they are,
terminal escapes in them rewrite the staff's screen; in a gradebook, a
cell that starts with ``=``, ``+``, ``-``, ``@``, a tab or a carriage
return is a formula to a spreadsheet (OWASP's CSV injection); as a folder
name, ``..`` (a file named ``...py`` has that stem) leaves the folder.

* ``shown``: one line, every character that is not printable escaped
  (``\x1b``, ``\n``, ``\u202e``), so it is seen, not obeyed;
* ``csv_cell``: a text cell that a spreadsheet would read as a formula,
  quoted as text with a leading ``'``;
* ``safe_file_name``: one safe path component, unique per name (a name
  that had to change gets a short hash of the original).

>>> shown("alice\x1b[2J\n")
'alice\\x1b[2J\\n'
>>> csv_cell("=HYPERLINK(\"http://x\")"), csv_cell("bob"), csv_cell(11)
('\'=HYPERLINK("http://x")', 'bob', 11)
>>> safe_file_name("bob"), safe_file_name("..")[:4], safe_file_name("..") != safe_file_name("._")
('bob', '_.._', True)
"""

from __future__ import annotations

import hashlib
import re

__all__ = ["csv_cell", "safe_file_name", "shown"]

_FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def shown(text: str) -> str:
    """``text`` on one line, each character that is not printable written as its escape."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def csv_cell(value: object) -> object:
    """A gradebook cell: text a spreadsheet would take for a formula starts with ``'`` (and is escaped)."""
    if not isinstance(value, str):
        return value
    return "'" + shown(value) if value.startswith(_FORMULA_STARTS) else shown(value)


def safe_file_name(name: str) -> str:
    """One path component for ``name``: letters, digits, ``.``, ``_``, ``-``; never ``.``, ``..`` or hidden.

    A name that had to change gets ``_`` and a hash of the original, so two
    names never share a folder.
    """
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", name)
    if safe.startswith("."):
        safe = "_" + safe
    if safe == name and safe:
        return safe
    return f"{safe[:80]}_{hashlib.sha256(name.encode('utf-8', 'surrogateescape')).hexdigest()[:8]}"
