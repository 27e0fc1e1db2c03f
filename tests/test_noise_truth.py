"""A noisy case's truth files: what is written reads back, and a bad file is named with what to do."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mapkit.core.expected import ExpectedError
from mapkit.core.render import write_map_png
from mapkit.grader.levels.noise_score import NoiseScore
from mapkit.grader.levels.noise_truth import (
    DYNAMIC_NAME,
    SCORES_NAME,
    TRUTH_NAME,
    NoiseBands,
    read_noise_truth,
    write_noise_truth,
)

SCORE = NoiseScore(0.5, 0.75, 0.6, 0.9, 12, 3, 40, 30)
BANDS = NoiseBands(SCORE, SCORE._replace(f1=0.85), SCORE._replace(f1=0.8))


def written(tmp_path):
    truth = np.full((3, 4), -1, dtype=np.int8)
    truth[1, 2] = -2
    truth[0, :] = 0
    dynamic = np.zeros((3, 4), dtype=bool)
    dynamic[2, 1] = True
    write_noise_truth(tmp_path, truth, dynamic, BANDS)
    return truth, dynamic


def test_truth_files_read_back(tmp_path):
    truth, dynamic = written(tmp_path)
    read = read_noise_truth(tmp_path)
    assert_array_equal(read.truth, truth)
    assert_array_equal(read.dynamic, dynamic)
    assert read.bands == BANDS
    first = (tmp_path / SCORES_NAME).read_bytes()
    written(tmp_path)
    assert (tmp_path / SCORES_NAME).read_bytes() == first and first.count(b"\n") == 1


@pytest.mark.parametrize("name", [TRUTH_NAME, DYNAMIC_NAME, SCORES_NAME])
def test_truth_missing_file_is_named(tmp_path, name):
    written(tmp_path)
    (tmp_path / name).unlink()
    with pytest.raises(ExpectedError, match=re.escape(f"{name}: missing; regenerate")):
        read_noise_truth(tmp_path)


def test_truth_movers_map_of_another_size_is_refused(tmp_path):
    written(tmp_path)
    write_map_png(tmp_path / DYNAMIC_NAME, np.full((2, 4), -1, dtype=np.int8))
    with pytest.raises(ExpectedError, match=re.escape(f"{DYNAMIC_NAME}: 4x2 cells, but {TRUTH_NAME} has 4x3")):
        read_noise_truth(tmp_path)


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("{not json", "not valid JSON"),
        ('{"format": 2}', "not a format 1 score file"),
        ('{"format": 1, "naive": {}}', "no counting, one_hit scores"),
    ],
)
def test_truth_bad_score_file_is_named(tmp_path, text, says):
    written(tmp_path)
    (tmp_path / SCORES_NAME).write_text(text)
    with pytest.raises(ExpectedError, match=says):
        read_noise_truth(tmp_path)


def test_truth_score_with_a_wrong_field_is_named(tmp_path):
    written(tmp_path)
    document = json.loads((tmp_path / SCORES_NAME).read_text())
    document["counting"]["f1"] = "high"
    (tmp_path / SCORES_NAME).write_text(json.dumps(document))
    with pytest.raises(
        ExpectedError, match=re.escape("noise_scores.json: counting.f1 must be a finite number, not 'high'")
    ):
        read_noise_truth(tmp_path)
    del document["counting"]["f1"]
    (tmp_path / SCORES_NAME).write_text(json.dumps(document))
    with pytest.raises(ExpectedError, match=re.escape("noise_scores.json: counting: expected an object with the keys")):
        read_noise_truth(tmp_path)
