"""What the judge gets as ``mapkit.core.render``: the kit draws no pictures there.

The kit's ``render`` draws PNGs with Pillow, which the judge's Python does
not have. Only the runner's command line draws, and the judge's ``main.py``
never calls it, so the package carries this module under that name instead;
drawing a map is an error saying why.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["write_map_png"]


def write_map_png(path: str | os.PathLike[str], cells: Any) -> None:
    """Always refuses: the judge has no Pillow to draw with."""
    raise RuntimeError(f"cannot draw {path} on the judge: the kit's pictures need Pillow")
