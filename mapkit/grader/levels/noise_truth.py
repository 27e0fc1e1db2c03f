"""What a noisy case holds beside the course's expected outputs: the truth, the movers' cells and the bands.

In a noisy case's ``expected/`` directory (written by
``scripts.make_noise_testcases``, read by the grader):

* ``truth_map.png``: the truth, the C-level reference map of the case's
  noise-free twin (the same poses in the static world, a perfect laser),
  in the course's colours (``mapkit.core.render``).
* ``dynamic_cells.png``: the cells a mover's disc overlapped at some scan,
  drawn occupied; every other cell unknown.
* ``noise_scores.json``: one line, ``{"format":1,"naive":{...},
  "counting":{...},"one_hit":{...}}``, the ``mapkit.grader.levels.noise_score.NoiseScore``
  of the exact reference run on the noisy log (``naive``), of the counting
  reference and of its one-hit variant, each an object of the score's
  fields. The points band of the case is ``naive.f1`` to ``counting.f1``
  less ``config.NOISE_FULL_POINTS_MARGIN``.

The course's ``e_map.png``, ``c_map.png``, ``c_inflated_map.png`` and
``touched_bounds.json`` beside them are the exact reference on the noisy
log, as for every case: the update rectangles a valid update must lie in.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.cells import OCCUPIED, UNKNOWN
from mapkit.core.expected import ExpectedError, read_expected_map
from mapkit.core.json_fields import finite_number, json_object, whole_number
from mapkit.core.render import write_map_png
from mapkit.grader.levels.noise_score import NoiseScore

__all__ = [
    "DYNAMIC_NAME",
    "SCORES_FORMAT",
    "SCORES_NAME",
    "TRUTH_NAME",
    "NoiseBands",
    "NoiseTruth",
    "read_noise_truth",
    "scores_json",
    "write_noise_truth",
]

TRUTH_NAME = "truth_map.png"
DYNAMIC_NAME = "dynamic_cells.png"
SCORES_NAME = "noise_scores.json"
SCORES_FORMAT = 1
_SCORED = ("naive", "counting", "one_hit")


class NoiseBands(NamedTuple):
    """The scores of the three solutions a noisy case is judged by."""

    naive: NoiseScore
    counting: NoiseScore
    one_hit: NoiseScore


class NoiseTruth(NamedTuple):
    truth: np.ndarray  # int8 [y, x]
    dynamic: np.ndarray  # bool [y, x]
    bands: NoiseBands


def scores_json(bands: NoiseBands) -> str:
    """The text of ``noise_scores.json``: floats as Python writes them, so a rerun gives the same bytes."""
    document: dict[str, Any] = {"format": SCORES_FORMAT}
    for name in _SCORED:
        document[name] = getattr(bands, name)._asdict()
    return json.dumps(document, separators=(",", ":")) + "\n"


def write_noise_truth(directory: Path, truth: np.ndarray, dynamic: np.ndarray, bands: NoiseBands) -> None:
    """Write the three files into ``directory`` (created if missing), each atomically."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    write_map_png(directory / TRUTH_NAME, truth)
    write_map_png(directory / DYNAMIC_NAME, np.where(dynamic, OCCUPIED, UNKNOWN).astype(np.int8))
    write_text_atomically(directory / SCORES_NAME, scores_json(bands))


def _read_map(path: Path) -> np.ndarray:
    return read_expected_map(path, "regenerate the noisy cases (make testcases)")


def _score(value: Any, where: str) -> NoiseScore:
    if not isinstance(value, dict) or set(value) != set(NoiseScore._fields):
        raise ExpectedError(f"{where}: expected an object with the keys {', '.join(NoiseScore._fields)}")
    # Counts of cells are whole numbers, the scores finite ones (the fields' annotations say which).
    fields: dict[str, Any] = {
        key: whole_number(number, f"{where}.{key}", ExpectedError)
        if NoiseScore.__annotations__[key] == "int"
        else finite_number(number, f"{where}.{key}", ExpectedError)
        for key, number in value.items()
    }
    return NoiseScore(**fields)


def read_noise_truth(directory: Path) -> NoiseTruth:
    """Read what ``write_noise_truth`` wrote; ``ExpectedError`` naming the file when it is missing or malformed."""
    directory = Path(directory)
    truth = _read_map(directory / TRUTH_NAME)
    dynamic = _read_map(directory / DYNAMIC_NAME)
    if dynamic.shape != truth.shape:
        raise ExpectedError(
            f"{directory / DYNAMIC_NAME}: {dynamic.shape[1]}x{dynamic.shape[0]} cells, but {TRUTH_NAME} has "
            f"{truth.shape[1]}x{truth.shape[0]}; regenerate the noisy cases (make testcases)"
        )
    path = directory / SCORES_NAME
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ExpectedError(f"{path}: missing; regenerate the noisy cases (make testcases)") from None
    except UnicodeDecodeError as err:
        raise ExpectedError(f"{path}: not text ({err}); regenerate the noisy cases (make testcases)") from None
    document = json_object(text, str(path), ExpectedError)
    if document.get("format") != SCORES_FORMAT:
        raise ExpectedError(f"{path}: not a format {SCORES_FORMAT} score file; regenerate it with this kit's version")
    missing = [name for name in _SCORED if name not in document]
    if missing:
        raise ExpectedError(f"{path}: no {', '.join(missing)} scores; regenerate the noisy cases (make testcases)")
    bands = NoiseBands(*(_score(document[name], f"{path}: {name}") for name in _SCORED))
    return NoiseTruth(truth, dynamic == OCCUPIED, bands)
