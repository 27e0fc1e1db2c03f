"""The noise level's cases: noisy simulated runs, each judged against the map of its noise-free twin.

Made and checked by ``python -m scripts.make_testcases`` with the course's
cases. Each case is a directory ``<out>/<suite>/<name>/`` (suites
``noise_public`` and ``noise_hidden``) holding, as every case does, the
noisy run's course log (``case.txt``), ``case.json``, ``description.txt``
and in ``expected/`` the exact reference's outputs on the noisy log
(``mapkit.core.expected``); and beside them in ``expected/`` the truth, the
movers' cells and the scores of the naive, counting and one-hit solutions
(``mapkit.grader.levels.noise_truth``).

The twin (the same trajectory in the static world with a noise-free laser,
``scripts.simulate.simulate_twin``) is not kept: ``twin_log`` remakes it
from the case's spec, byte for byte. Its log goes through the course's
text format before the reference maps it, as every graded log does.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.case import (
    COURSE_PARAMS,
    DESCRIPTION_NAME,
    EXPECTED_DIR,
    LOG_NAME,
    PARAMS_NAME,
    Case,
    MapParams,
    load_case,
)
from mapkit.core.course_log import ScanRecord, format_record, parse_log_text, write_log
from mapkit.core.expected import write_expected
from mapkit.grader.levels.noise_score import score_noisy_map
from mapkit.grader.levels.noise_truth import NoiseBands, write_noise_truth
from mapkit.reference.counting import ONE_HIT_RULE, classify, count_beams
from mapkit.reference.outputs import compute_expected
from scripts.recording import pair_scans
from scripts.simulate import DEFAULT_START_NS, ScanConfig, load_world, simulate_twin
from scripts.simulate.movers import footprint_cells
from scripts.simulate.world import find_world

from .case_dirs import build_case_directory, params_json

__all__ = [
    "NOISE_CASES",
    "NoiseCaseSpec",
    "NoiseRun",
    "generate_noise_all",
    "generate_noise_case",
    "noise_bands",
    "simulate_noise_case",
    "twin_log",
]

NoiseSuite = Literal["noise_public", "noise_hidden"]


class NoiseCaseSpec(NamedTuple):
    """How one noisy case is made: a ready world (with its glass, mirrors and movers) and a noisy laser."""

    name: str
    suite: NoiseSuite
    description: str
    world: str  # a ready world of scripts/worlds
    seed: int
    scan: ScanConfig
    duration: float | None = None  # seconds; None: until the world's trajectory ends
    params: MapParams = COURSE_PARAMS


# The course's laser with Gaussian range noise of about a cell (0.025 m on the
# course's map), beam jitter of 2 cm across at 1 m, and a few dropouts and nan.
_NOISY_LIDAR = ScanConfig(noise=0.02, angle_noise=0.02, dropout=0.02, nan_rate=0.01)

NOISE_CASES: tuple[NoiseCaseSpec, ...] = (
    NoiseCaseSpec(
        "noisy_glass_office",
        "noise_public",
        "The office with glass fronts and a mirror; 2.5 cm range noise, 0.025 rad jitter, dropouts and nan.",
        "glass_office",
        seed=21,
        scan=ScanConfig(noise=0.025, angle_noise=0.025, dropout=0.02, nan_rate=0.01),
        duration=70.0,
    ),
    NoiseCaseSpec(
        "person_in_the_hall",
        "noise_public",
        "A person walks a triangle through a hall while the robot circles it with a noisy laser.",
        "busy_hall",
        seed=22,
        scan=_NOISY_LIDAR,
        duration=70.0,
    ),
    NoiseCaseSpec(
        "mirror_at_the_corridor_end",
        "noise_public",
        "The corridor with a mirror at its end and a glass bay front; 2.5 cm range noise, 0.02 rad jitter.",
        "mirror_corridor",
        seed=23,
        scan=ScanConfig(noise=0.025, angle_noise=0.02, dropout=0.02, nan_rate=0.01),
        duration=70.0,
    ),
    NoiseCaseSpec(
        "second_robot_in_the_lab",
        "noise_hidden",
        "The cluttered lab with a second robot looping round a bench; 3 cm range noise and 0.025 rad jitter.",
        "lab_with_robot",
        seed=31,
        scan=ScanConfig(noise=0.03, angle_noise=0.025, dropout=0.02, nan_rate=0.01),
        duration=65.0,
    ),
    NoiseCaseSpec(
        "visitor_behind_glass",
        "noise_hidden",
        "The glass office turned a quarter turn, a visitor pacing a room seen through glass; 3 cm noise, dropouts.",
        "glass_office_visitor",
        seed=32,
        scan=ScanConfig(noise=0.03, angle_noise=0.02, dropout=0.03, nan_rate=0.01),
        duration=70.0,
    ),
    NoiseCaseSpec(
        "people_in_the_glass_atrium",
        "noise_hidden",
        "An atrium with a glass facade, a mirrored pillar and two people walking; the robot loops with a noisy laser.",
        "glass_atrium",
        seed=33,
        scan=_NOISY_LIDAR,
        duration=75.0,
    ),
)


class NoiseRun(NamedTuple):
    noisy: list[ScanRecord]  # as the course's log holds them
    twin: list[ScanRecord]
    dynamic: np.ndarray  # bool [y, x]: the cells a mover overlapped at some scan


def _through_the_log(records: Sequence[ScanRecord]) -> list[ScanRecord]:
    return parse_log_text("".join(format_record(record) + "\n" for record in records))


def simulate_noise_case(spec: NoiseCaseSpec) -> NoiseRun:
    """The noisy run of ``spec``, its twin and its movers' cells, deterministic from its seed."""
    world = load_world(find_world(spec.world))
    runs = simulate_twin(world, None, spec.scan, spec.seed, duration=spec.duration)
    noisy = _through_the_log(pair_scans(runs.noisy))
    twin = _through_the_log(pair_scans(runs.twin))
    # The movers' clock is the run's: seconds since the first odometry message.
    times = (np.array([record.scan_stamp_ns for record in noisy], dtype=np.int64) - DEFAULT_START_NS) / 1e9
    return NoiseRun(noisy, twin, footprint_cells(world.movers, times, spec.params))


def twin_log(spec: NoiseCaseSpec) -> str:
    """The course log of the twin of ``spec``'s run."""
    return "".join(format_record(record) + "\n" for record in simulate_noise_case(spec).twin)


def noise_bands(
    noisy: Sequence[ScanRecord], params: MapParams, naive: np.ndarray, truth: np.ndarray, dynamic: np.ndarray
) -> NoiseBands:
    """The scores of ``naive`` (the exact reference on ``noisy``), the counting reference and its one-hit variant."""
    counts = count_beams(noisy, params)
    return NoiseBands(
        score_noisy_map(naive, truth, dynamic),
        score_noisy_map(classify(counts), truth, dynamic),
        score_noisy_map(classify(counts, ONE_HIT_RULE), truth, dynamic),
    )


def generate_noise_case(spec: NoiseCaseSpec, directory: Path) -> int:
    """Write the case of ``spec`` into ``directory`` (created); returns its number of scans."""
    directory.mkdir(parents=True, exist_ok=True)
    run = simulate_noise_case(spec)
    write_log(directory / LOG_NAME, run.noisy)
    write_text_atomically(directory / PARAMS_NAME, params_json(spec.params))
    write_text_atomically(directory / DESCRIPTION_NAME, spec.description + "\n")
    case = load_case(directory)
    expected = compute_expected(case)
    write_expected(directory / EXPECTED_DIR, expected)
    truth = compute_expected(Case(f"{spec.name} (twin)", directory, spec.params, run.twin, "")).c_map
    bands = noise_bands(case.records, spec.params, expected.c_map, truth, run.dynamic)
    write_noise_truth(directory / EXPECTED_DIR, truth, run.dynamic, bands)
    return len(run.noisy)


def generate_noise_all(out: Path, specs: Sequence[NoiseCaseSpec] = NOISE_CASES, progress: bool = False) -> None:
    """Regenerate every noisy case under ``out``, each replacing its old directory only once it is complete."""
    for spec in specs:
        scans = build_case_directory(out / spec.suite / spec.name, functools.partial(generate_noise_case, spec))
        if progress:
            print(f"{spec.suite}/{spec.name}: {scans} scans", file=sys.stderr)
