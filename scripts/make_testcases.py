"""Generate the graded cases of ``testcases/`` from the simulator and the reference, and the noisy ones.

    python -m scripts.make_testcases [--out testcases] [--check]

Each case is a directory ``<out>/<suite>/<name>/`` holding the course log
(``case.txt``), the map's parameters (``case.json``), what it tests
(``description.txt``) and the reference's outputs (``expected/``: E map,
C map, inflated map and per scan the bounds of the cells the reference
wrote; for a public case also ``scan_changes.json``, the cells each scan
of the reference changed, which the student's replay and first-difference
messages read; hidden cases ship nothing of the kind). Everything is a function of the specifications below and their
seeds: a rerun writes the same bytes. ``--check`` regenerates into a
temporary folder and reports every file that differs from ``--out``.
Where a term made by ``scripts.new_term`` is installed (``hidden/term.json``),
its hidden set is regenerated from that record instead of the course's
hidden cases below.
The noise level's cases (``scripts.make_noise_testcases``, in
``<out>/noise_public`` and ``<out>/noise_hidden``) are made and checked
with them.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.case import COURSE_PARAMS, DESCRIPTION_NAME, EXPECTED_DIR, LOG_NAME, PARAMS_NAME, MapParams, load_case
from mapkit.core.course_log import write_log
from mapkit.core.expected import write_expected
from mapkit.core.render import read_map_png
from mapkit.core.scan_changes import CHANGES_NAME, ChangesError, read_changes
from mapkit.reference.outputs import compute_expected
from scripts.recording import Recording, ScanSample, pair_scans
from scripts.reference_changes import reference_changes
from scripts.simulate import ScanConfig, WaypointPath, load_world, simulate
from scripts.simulate.world import find_world

from .case_dirs import build_case_directory, params_json
from .make_noise_testcases import NOISE_CASES, generate_noise_all

__all__ = [
    "CASES",
    "CaseSpec",
    "compare_trees",
    "course_specs",
    "generate_all",
    "generate_case",
    "generate_course",
    "main",
]

Suite = Literal["public", "hidden"]
TERM_RECORD_NAME = "term.json"  # scripts.term_record.RECORD_NAME: an installed term's hidden set


class CaseSpec(NamedTuple):
    """How one graded case is made."""

    name: str
    suite: Suite
    description: str
    world: str  # a ready world of scripts/worlds
    seed: int
    params: MapParams = COURSE_PARAMS
    scan: ScanConfig = ScanConfig()
    waypoints: tuple[tuple[float, float], ...] | None = None  # None: the world's own trajectory
    laps: int = 1  # the waypoints driven this many times
    duration: float | None = None  # seconds; None: until the trajectory ends
    odd_ranges: float = 0.0  # share of beams replaced by the edge values of ``odd_range_values``


def odd_range_values(scan: ScanSample) -> tuple[float, ...]:
    """Readings every solution must skip: no return, too short, on the limits, zero."""
    range_min, range_max = float(scan.range_min), float(scan.range_max)
    return (0.0, range_min / 2, range_min, range_max, math.inf, math.nan)


CASES: tuple[CaseSpec, ...] = (
    CaseSpec(
        "square_room",
        "public",
        "The course's setting: a square room, one loop along the walls, the course's map and laser.",
        "square_room",
        seed=1,
    ),
    CaseSpec(
        "corridor_past_the_map_edge",
        "public",
        "The map is a window on a corridor: the robot drives in past the left edge and out past the right, "
        "and beams end on and cross all four edges (bounds checks).",
        "corridor",
        seed=2,
        params=COURSE_PARAMS._replace(origin_x=-2.5, origin_y=-1.0, width=200, height=120),
    ),
    CaseSpec(
        "odd_ranges_half_turn",
        "public",
        "A 180-degree laser from -90 degrees with inf, nan, 0, too-short and exactly range_min/range_max readings.",
        "office",
        seed=3,
        scan=ScanConfig(beams=181, angle_min=-math.pi / 2, angle_max=math.pi / 2, dropout=0.02, nan_rate=0.02),
        odd_ranges=0.05,
        duration=60.0,
    ),
    CaseSpec(
        "coarse_map_thin_walls",
        "public",
        "Thin partitions and revisits on a 0.05 m, 140x130-cell map with its origin off-centre and radius 3.",
        "cluttered_lab",
        seed=4,
        params=MapParams("odom", 0.05, 140, 130, -3.6, -3.3, 0.0, 3),
        scan=ScanConfig(noise=0.01),
    ),
    CaseSpec(
        "long_office_tour",
        "hidden",
        "A long run: the office tour twice, over 1500 scans, with a little range noise.",
        "office",
        seed=11,
        scan=ScanConfig(noise=0.005),
        laps=2,
    ),
    CaseSpec(
        "robot_leaves_the_map",
        "hidden",
        "The map covers a corner of the room only: the robot itself drives out of the map; odd readings too.",
        "square_room",
        seed=12,
        params=COURSE_PARAMS._replace(origin_x=-0.6, origin_y=-0.4, width=160, height=150),
        odd_ranges=0.03,
    ),
    CaseSpec(
        "fine_map_wide_radius",
        "hidden",
        "A 0.02 m, 380x360-cell map with radius 8 and a 180-beam laser in the cluttered lab.",
        "cluttered_lab",
        seed=13,
        params=MapParams("odom", 0.02, 380, 360, -3.5, -3.4, 0.0, 8),
        scan=ScanConfig(beams=180, noise=0.01, dropout=0.01),
        duration=60.0,
    ),
    CaseSpec(
        "rear_laser_revisits",
        "hidden",
        "A laser from -2.0 to 1.0 rad, corridor there and back: free beams cross cells that were walls.",
        "corridor",
        seed=14,
        scan=ScanConfig(beams=120, angle_min=-2.0, angle_max=1.0, noise=0.02, nan_rate=0.01),
        odd_ranges=0.02,
    ),
)


def _with_odd_ranges(recording: Recording, share: float, rng: np.random.Generator) -> Recording:
    scans = []
    for scan in recording.scans:
        ranges = np.array(scan.ranges, dtype=np.float32)
        picked = np.flatnonzero(rng.random(ranges.size) < share)
        values = np.array(odd_range_values(scan), dtype=np.float32)
        ranges[picked] = values[rng.integers(0, values.size, picked.size)]
        scans.append(scan._replace(ranges=ranges))
    return recording._replace(scans=scans)


def simulate_case(spec: CaseSpec) -> Recording:
    """The recorded run of ``spec``, deterministic from its seed."""
    world = load_world(find_world(spec.world))
    trajectory = None
    if spec.waypoints is not None or spec.laps > 1:
        points = spec.waypoints if spec.waypoints is not None else world.trajectory.points
        trajectory = WaypointPath(tuple(points) * spec.laps)
    recording = simulate(world, trajectory, spec.scan, seed=spec.seed, duration=spec.duration)
    if spec.odd_ranges:
        # A generator of its own, so the simulated readings stay those of the seed.
        recording = _with_odd_ranges(recording, spec.odd_ranges, np.random.default_rng([spec.seed, 1]))
    return recording


def generate_case(spec: CaseSpec, directory: Path) -> int:
    """Write the case of ``spec`` into ``directory`` (created); returns its number of scans."""
    directory.mkdir(parents=True, exist_ok=True)
    records = pair_scans(simulate_case(spec))
    write_log(directory / LOG_NAME, records)
    write_text_atomically(directory / PARAMS_NAME, params_json(spec.params))
    write_text_atomically(directory / DESCRIPTION_NAME, spec.description + "\n")
    case = load_case(directory)
    expected = compute_expected(case)
    if spec.suite == "public":
        # Only the public cases: a hidden case's changes would draw its map scan by scan.
        changes = reference_changes(case.records, case.params)
        final = changes.changes.map_after(changes.changes.scans - 1)
        if changes.bounds != expected.touched_bounds or not np.array_equal(final, expected.c_map):
            raise RuntimeError(f"{spec.name}: the per-scan changes disagree with the reference's maps; a bug")
        expected = expected._replace(changes=changes)
    (directory / EXPECTED_DIR).mkdir(exist_ok=True)
    write_expected(directory / EXPECTED_DIR, expected)
    return len(records)


def generate_all(out: Path, specs: Sequence[CaseSpec] = CASES, progress: bool = False) -> None:
    """Regenerate every case under ``out``, each replacing its old directory only once it is complete."""
    for spec in specs:
        scans = build_case_directory(
            out / spec.suite / spec.name, lambda staging, spec=spec: generate_case(spec, staging)
        )
        if progress:
            print(f"{spec.suite}/{spec.name}: {scans} scans", file=sys.stderr)


def compare_trees(wanted: Path, actual: Path) -> list[str]:
    """The relative paths that differ between two case trees (PNG files by their pixels, changes by their content).

    Both are compressed, and another zlib may compress the same content to other bytes.
    """

    def files(root: Path) -> set[str]:
        return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() and not p.name.startswith(".")}

    wanted_files, actual_files = files(wanted), files(actual)
    differences = [f"{name}: missing" for name in sorted(wanted_files - actual_files)]
    differences += [f"{name}: not made by the generator" for name in sorted(actual_files - wanted_files)]
    for name in sorted(wanted_files & actual_files):
        if name.endswith(".png"):
            same = np.array_equal(read_map_png(wanted / name), read_map_png(actual / name))
        elif Path(name).name == CHANGES_NAME:
            same = _same_changes(wanted / name, actual / name)
        else:
            same = (wanted / name).read_bytes() == (actual / name).read_bytes()
        if not same:
            differences.append(f"{name}: differs")
    return differences


def _same_changes(wanted: Path, actual: Path) -> bool:
    try:
        one, other = read_changes(wanted), read_changes(actual)
    except ChangesError:
        return False
    return one.bounds == other.bounds and all(
        np.array_equal(getattr(one.changes, field), getattr(other.changes, field)) for field in one.changes._fields
    )


def course_specs(testcases: Path) -> tuple[CaseSpec, ...]:
    """The specifications of ``CASES`` that make the graded cases of ``testcases``.

    A term installed by ``scripts.new_term`` (``hidden/term.json``) brings
    its own hidden cases, so the course's hidden specifications are left out.
    """
    if (testcases / "hidden" / TERM_RECORD_NAME).is_file():
        return tuple(spec for spec in CASES if spec.suite != "hidden")
    return CASES


def generate_course(out: Path, testcases: Path, progress: bool = False) -> None:
    """Regenerate the graded cases of ``testcases`` under ``out``: ``CASES``, or the installed term's hidden set."""
    # The procedural cases are made of this module's CaseSpec, so their module is imported once this one is.
    from scripts.term_record import generate_term, installed_record

    record = installed_record(testcases / "hidden")
    generate_all(out, course_specs(testcases), progress)
    if record is not None:
        generate_term(out / "hidden", record, progress)


def main(argv: list[str] | None = None) -> int:
    from scripts.term_record import TermRecordError

    parser = argparse.ArgumentParser(prog="python -m scripts.make_testcases", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("testcases"), help="the cases' folder (default: %(default)s)")
    parser.add_argument("--check", action="store_true", help="regenerate elsewhere and compare with --out")
    args = parser.parse_args(argv)
    try:
        if not args.check:
            generate_course(args.out, args.out, progress=True)
            generate_noise_all(args.out, progress=True)
            return 0
        with tempfile.TemporaryDirectory() as scratch:
            generate_course(Path(scratch), args.out)
            generate_noise_all(Path(scratch))
            checked_in = {spec.suite for spec in (*CASES, *NOISE_CASES)}
            differences = [
                f"{suite}/{line}"
                for suite in sorted(checked_in)
                for line in compare_trees(Path(scratch) / suite, args.out / suite)
            ]
    except TermRecordError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    for line in differences:
        print(line, file=sys.stderr)
    print(f"{len(differences)} differences between {args.out} and a regeneration")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
