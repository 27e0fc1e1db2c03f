"""``python -m scripts.readme_pictures``: the documents' picture of the noise level, made from a committed case.

``docs/noise_naive_vs_counting.png``, shown in ``docs/students.md``, holds
side by side, two pixels a cell, three maps of the public noisy case
``person_in_the_hall``: the exact E/C solution's (``expected/c_map.png``,
which trusts every reading), the counting reference's
(``mapkit.reference.counting``) and the truth (the noise-free twin's C
map). The same case always gives the same bytes, and
``tests/test_readme_pictures.py`` checks the committed file against a
regeneration. Exit code 0 when written, 1 when the case cannot be read.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mapkit.core.case import EXPECTED_DIR, CaseError, load_case
from mapkit.core.expected import C_MAP_NAME
from mapkit.core.render import cells_to_rgb, read_map_png, scale_up, write_rgb_png
from mapkit.grader.levels.noise_truth import TRUTH_NAME
from mapkit.reference.counting import build_counting_map

__all__ = ["CASE", "PICTURE", "main", "noise_picture"]

REPO = Path(__file__).resolve().parents[1]
CASE = REPO / "testcases" / "noise_public" / "person_in_the_hall"
PICTURE = REPO / "docs" / "noise_naive_vs_counting.png"
_SCALE = 2
_GAP = 8  # white pixels between the maps


def noise_picture(case_dir: Path = CASE) -> np.ndarray:
    """The RGB picture: the exact solution's map, the counting reference's and the truth, left to right."""
    case = load_case(case_dir)
    maps = [
        read_map_png(case_dir / EXPECTED_DIR / C_MAP_NAME),
        build_counting_map(case.records, case.params),
        read_map_png(case_dir / EXPECTED_DIR / TRUTH_NAME),
    ]
    pictures = [scale_up(cells_to_rgb(cells), _SCALE) for cells in maps]
    gap = np.full((pictures[0].shape[0], _GAP, 3), 255, dtype=np.uint8)
    return np.concatenate([pictures[0], gap, pictures[1], gap, pictures[2]], axis=1)


def main(argv: list[str] | None = None) -> int:
    del argv  # no options: the picture is docs/students.md's
    try:
        picture = noise_picture()
    except (CaseError, OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    PICTURE.parent.mkdir(parents=True, exist_ok=True)
    write_rgb_png(PICTURE, picture)
    print(f"wrote {PICTURE.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
