"""The reference solution, through the runner, reproduces the course's maps pixel for pixel.

This is the kit's bar: the course's own recordings and expected maps
(``../shared/dd2410``) are the ground truth for the runner, the message
building, the map drawing and the reference solution at once.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import REFERENCE, STAGES
from mapkit.core.render import read_map_png
from mapping_assignment.run_command import main


@pytest.mark.slow
@pytest.mark.parametrize("stage", STAGES)
def test_reference_c_level_matches_course_maps(official, tmp_path, stage):
    out = tmp_path / "maps"
    assert main([str(official / "txt" / f"stage_{stage}.txt"), "--mapping", str(REFERENCE), "--out", str(out)]) == 0
    expected = official / "correct_maps" / f"stage_{stage}"
    np.testing.assert_array_equal(read_map_png(out / "map.png"), read_map_png(expected / "c_map.png"))
    np.testing.assert_array_equal(read_map_png(out / "inflated_map.png"), read_map_png(expected / "c_inflated_map.png"))


@pytest.mark.slow
@pytest.mark.parametrize("stage", STAGES)
def test_reference_e_level_matches_course_maps(official, tmp_path, stage):
    out = tmp_path / "maps"
    log = official / "txt" / f"stage_{stage}.txt"
    assert main([str(log), "--mapping", str(REFERENCE), "--out", str(out), "--optional", "E"]) == 0
    expected = read_map_png(official / "correct_maps" / f"stage_{stage}" / "e_map.png")
    np.testing.assert_array_equal(read_map_png(out / "map.png"), expected)


def test_official_map_pictures_use_only_course_colours(official):
    for stage in STAGES:
        for name in ("e_map", "c_map", "c_inflated_map"):
            cells = read_map_png(official / "correct_maps" / f"stage_{stage}" / f"{name}.png")
            assert cells.shape == (300, 300)
            assert set(np.unique(cells).tolist()) <= {-128, -2, -1, 0}
