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
import functools
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.case import DESCRIPTION_NAME, EXPECTED_DIR, LOG_NAME, PARAMS_NAME, load_case
from mapkit.core.course_log import write_log
from mapkit.core.expected import write_expected
from mapkit.core.render import read_map_png
from mapkit.core.scan_changes import CHANGES_NAME, ChangesError, read_changes
from mapkit.reference.outputs import compute_expected
from scripts.procedural import Candidate, Refusal, draw_candidate
from scripts.recording import Recording, pair_scans
from scripts.reference_changes import reference_changes
from scripts.simulate import WaypointPath, load_world, simulate
from scripts.simulate.world import find_world
from scripts.term_record import RECORD_NAME, TermRecord, TermRecordError, installed_record, record_text

from .case_dirs import build_case_directory, params_json
from .case_specs import CASES, CaseSpec, odd_range_values
from .make_noise_testcases import NOISE_CASES, generate_noise_all

__all__ = [
    "compare_trees",
    "course_specs",
    "generate_all",
    "generate_case",
    "generate_course",
    "generate_term",
    "generate_term_case",
    "main",
    "write_candidate_case",
]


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
        if spec.waypoints is not None:
            points = spec.waypoints
        elif isinstance(world.trajectory, WaypointPath):
            points = world.trajectory.points
        else:
            raise ValueError(f"{spec.name}: laps repeat waypoints, and the world {spec.world} has none")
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
        scans = build_case_directory(out / spec.suite / spec.name, functools.partial(generate_case, spec))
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


def write_candidate_case(drawn: Candidate, directory: Path) -> int:
    """Write the case of the candidate ``drawn`` into ``directory``; its number of scans.

    Its world goes through a file, as every case's does, for the time it is simulated.
    """
    with tempfile.TemporaryDirectory(prefix="term-world-") as worlds:
        world_file = Path(worlds) / f"{drawn.name}.json"
        world_file.write_text(json.dumps(drawn.world, indent=1) + "\n", encoding="utf-8")
        return generate_case(drawn.with_world_file(world_file), directory)


def generate_term_case(seed: int, index: int, scans: tuple[int, int], directory: Path) -> int:
    """Write candidate ``index`` of ``seed`` into ``directory``; its scans (``TermRecordError`` if it is refused)."""
    drawn = draw_candidate(seed, index, scans)
    if isinstance(drawn, Refusal):
        raise TermRecordError(f"candidate {index} of seed {seed} is refused by this generator: {drawn.reason}")
    return write_candidate_case(drawn, directory)


def generate_term(hidden: Path, record: TermRecord, progress: bool = False) -> None:
    """Regenerate the set of ``record`` into the folder ``hidden``, each case replacing its old one once complete."""
    for name, index in record.cases:
        make = functools.partial(generate_term_case, record.seed, index, record.scans)
        scans = build_case_directory(hidden / name, make)
        if progress:
            print(f"{hidden.name}/{name}: {scans} scans (term seed {record.seed}, candidate {index})", file=sys.stderr)
    write_text_atomically(hidden / RECORD_NAME, record_text(record))


def course_specs(testcases: Path) -> tuple[CaseSpec, ...]:
    """The specifications of ``CASES`` that make the graded cases of ``testcases``.

    A term installed by ``scripts.new_term`` (``hidden/term.json``) brings
    its own hidden cases, so the course's hidden specifications are left out.
    """
    if (testcases / "hidden" / RECORD_NAME).is_file():
        return tuple(spec for spec in CASES if spec.suite != "hidden")
    return CASES


def generate_course(out: Path, testcases: Path, progress: bool = False) -> None:
    """Regenerate the graded cases of ``testcases`` under ``out``: ``CASES``, or the installed term's hidden set."""
    record = installed_record(testcases / "hidden")
    generate_all(out, course_specs(testcases), progress)
    if record is not None:
        generate_term(out / "hidden", record, progress)


def main(argv: list[str] | None = None) -> int:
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
            checked_in = {spec.suite for spec in CASES} | {spec.suite for spec in NOISE_CASES}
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
