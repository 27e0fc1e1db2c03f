"""Build next term's hidden cases from procedural worlds, adding cases until the audit says they catch the catalogue.

    python -m scripts.new_term --seed S --out DIR [--min-cases N] [--max-candidates N] [--mistakes NAME ...]
        [--scans MIN-MAX] [--jobs N] [--sandbox MODE] [--testcases DIR]

Candidate ``k`` is drawn from (seed, k) alone (``scripts.procedural``): a
room, corridor, bend or office around a map window of random resolution,
size, origin and radius, a full-turn, half-turn, odd-beam or rear laser
with odd readings, and a run that leaves the map. A candidate that repeats
a public case's world, waypoints or poses, whose beams miss an edge of the
map or whose robot never leaves it is refused. Each one that is kept is
graded by the audit (``mapkit.grader.audit``) on its own: while the set holds
fewer than ``--min-cases`` cases (default: as many as ``testcases/hidden``
holds) every candidate is kept; after that only one that catches a mistake
no kept case catches. It stops when the kept cases catch every mistake and
are enough, and gives up (exit 1, naming the mistakes left) after
``--max-candidates``.

The output is ``DIR/hidden/<case>/`` (laid out as the shipped hidden cases,
made by ``scripts.make_testcases.generate_case``), ``DIR/new_term.json``
(the seed, the kept cases' specifications and worlds, what each catches
and why it was kept, the refused candidates and why) and
``DIR/audit.md``/``audit.json`` (without times), and in ``DIR/hidden`` the
set's recipe (``scripts.term_record``), so that ``make testcases`` can
regenerate the installed set. The same seed gives the same bytes. DIR is
built beside itself and renamed into place
at the end, so a failed run leaves an older DIR as it was. To install:
replace ``testcases/hidden`` by ``DIR/hidden``.

The audit matrix of the set is assembled from the runs that chose the
cases: each mistake is graded once on each kept case (a grading run
depends on its own case alone), so grading the set again would give the
same matrix and twice the time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.case import load_case
from mapkit.grader.audit.catalogue import Entry, load_entries
from mapkit.grader.audit.errors import AuditError
from mapkit.grader.audit.findings import Findings, find_findings
from mapkit.grader.audit.matrix import Matrix, Outcome, Row, run_matrix
from mapkit.grader.audit.report import matrix_lines, write_audit
from mapkit.grader.judge.suite import count_cases
from mapkit.grader.sandbox.cgroup import available_cores
from mapkit.grader.sandbox.jail import MODE_NAMES
from scripts.case_dirs import build_case_directory
from scripts.errors import ScriptError
from scripts.make_testcases import write_candidate_case
from scripts.procedural import Candidate, EdgeCoverage, Refusal, draw_candidate, edge_coverage
from scripts.procedural.repeats import PublicRuns, case_poses, load_public_runs
from scripts.simulate import WaypointPath, world_from_json
from scripts.term_record import RECORD_NAME, TermRecord, record_text

__all__ = ["TermError", "TermSettings", "build_term", "main", "write_term"]

SUMMARY_NAME = "new_term.json"
SCHEMA = 1
DEFAULT_MIN_CASES = 4  # the course's hidden cases, when there is no testcases/hidden to count

Auditor = Callable[[Path, Sequence[Entry]], Matrix]  # grades the entries (control first) on one case


class TermError(ScriptError, RuntimeError):
    """No set could be made: the message says which mistakes no candidate caught and what to try."""


@dataclasses.dataclass(frozen=True)
class TermSettings:
    seed: int
    min_cases: int = DEFAULT_MIN_CASES
    max_candidates: int = 40
    mistakes: tuple[str, ...] | None = None  # None: the whole catalogue
    scans: tuple[int, int] = (300, 900)
    jobs: int = 1
    sandbox: str | None = None
    testcases: Path = Path("testcases")  # where the public cases (not to repeat) are


class KeptCase(NamedTuple):
    candidate: Candidate
    scans: int
    coverage: EdgeCoverage
    catches: tuple[str, ...]
    first_to_catch: tuple[str, ...]
    kept_because: str


class Term(NamedTuple):
    kept: tuple[KeptCase, ...]
    refused: tuple[Refusal, ...]
    tried: int
    matrix: Matrix
    findings: Findings


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _checked_case(drawn: Candidate, folder: Path, public: PublicRuns) -> tuple[int, EdgeCoverage] | str:
    """Write the candidate's case into ``folder``; its scans and edge coverage, or why it is refused."""
    world = world_from_json(drawn.world, source=drawn.name)
    assert isinstance(world.trajectory, WaypointPath), "a candidate's world file has waypoints"
    repeat = public.world_repeat(world, world.trajectory.points)
    if repeat:
        return repeat
    scans = write_candidate_case(drawn, folder)
    case = load_case(folder)
    coverage = edge_coverage(case)
    problems = coverage.problems()
    repeat = public.pose_repeat(case_poses(case))
    if repeat or problems:
        return repeat or "; ".join(problems)
    return scans, coverage


def build_term(settings: TermSettings, folder: Path, audit: Auditor | None = None) -> Term:
    """Make the hidden set of ``settings`` in ``folder``/hidden; ``TermError`` when the candidates run out."""
    entries = load_entries(settings.mistakes)
    control, mistakes = entries[0], entries[1:]
    grade = audit or (lambda path, chosen: run_matrix([path], chosen, settings.jobs, settings.sandbox))
    public = load_public_runs(settings.testcases)
    kept: list[KeptCase] = []
    refused: list[Refusal] = []
    columns: dict[str, dict[str, Outcome]] = {}  # case -> entry -> outcome
    runs: dict[str, list[Matrix]] = {}
    caught: set[str] = set()
    tried = 0
    for index in range(settings.max_candidates):
        uncaught = [entry for entry in mistakes if entry.name not in caught]
        if not uncaught and len(kept) >= settings.min_cases:
            break
        tried = index + 1
        drawn = draw_candidate(settings.seed, index, settings.scans)
        if isinstance(drawn, Refusal):
            refused.append(drawn)
            _log(f"candidate {index} ({drawn.name}): refused: {drawn.reason}")
            continue
        case_dir = folder / "hidden" / drawn.name
        checked = _checked_case(drawn, case_dir, public)
        if isinstance(checked, str):
            shutil.rmtree(case_dir, ignore_errors=True)
            refused.append(Refusal(index, drawn.name, checked))
            _log(f"candidate {index} ({drawn.name}): refused: {checked}")
            continue
        scans, coverage = checked
        filler = len(kept) < settings.min_cases
        # Past the minimum only the mistakes still uncaught decide; the rest are graded once it is kept.
        first = mistakes if filler else uncaught
        matrices = [grade(case_dir, (control, *first))]
        catches_new = [row.name for row in matrices[0].rows if row.outcomes[0].lost and row.name not in caught]
        if not filler and not catches_new:
            shutil.rmtree(case_dir)
            refused.append(Refusal(index, drawn.name, "catches no mistake the kept cases miss"))
            _log(f"candidate {index} ({drawn.name}, {scans} scans): catches nothing new; dropped")
            continue
        rest = [entry for entry in mistakes if entry not in first]
        if rest:
            matrices.append(grade(case_dir, (control, *rest)))
        outcomes = {row.name: row.outcomes[0] for matrix in matrices for row in (matrix.control, *matrix.rows)}
        columns[drawn.name], runs[drawn.name] = outcomes, matrices
        catches = tuple(entry.name for entry in mistakes if outcomes[entry.name].lost)
        first_to_catch = tuple(name for name in catches if name not in caught)
        caught.update(catches)
        because = (
            f"it catches {_mistakes(len(first_to_catch))} no earlier case caught"
            if first_to_catch
            else f"the course grades at least {settings.min_cases} hidden cases"
        )
        kept.append(KeptCase(drawn, scans, coverage, catches, first_to_catch, because))
        _log(
            f"candidate {index} ({drawn.name}, {scans} scans): kept, catches {len(catches)} of {len(mistakes)}"
            f" ({len(first_to_catch)} new); {len(mistakes) - len(caught)} left"
        )
    left = [entry.name for entry in mistakes if entry.name not in caught]
    if left or len(kept) < settings.min_cases:
        missing = f"no case catches {', '.join(left)}" if left else f"fewer than {settings.min_cases} cases are fit"
        raise TermError(
            f"seed {settings.seed}: after {tried} candidates ({len(kept)} kept) {missing}; "
            "raise --max-candidates or try another --seed"
        )
    matrix = _combined_matrix(kept, entries, columns, runs)
    return Term(tuple(kept), tuple(refused), tried, matrix, find_findings(matrix.cases, matrix.rows))


def _mistakes(count: int) -> str:
    return "a mistake" if count == 1 else f"{count} mistakes"


def _combined_matrix(
    kept: Sequence[KeptCase],
    entries: Sequence[Entry],
    columns: dict[str, dict[str, Outcome]],
    runs: dict[str, list[Matrix]],
) -> Matrix:
    cases = tuple(runs[k.candidate.name][0].cases[0] for k in kept)
    rows = []
    for entry in entries:
        outcomes = tuple(columns[k.candidate.name][entry.name] for k in kept)
        rows.append(Row(entry.name, entry.description, entry.step, entry.costs, outcomes))
    first_run = runs[kept[0].candidate.name][0]
    seconds = sum(matrix.seconds for k in kept for matrix in runs[k.candidate.name])
    return Matrix(cases, rows[0], tuple(rows[1:]), first_run.sandbox, round(seconds, 1))


def _case_summary(kept: KeptCase) -> dict[str, Any]:
    candidate, spec = kept.candidate, kept.candidate.spec
    return {
        "name": candidate.name,
        "candidate": candidate.index,
        "kind": candidate.kind,
        "laser": candidate.laser,
        "scans": kept.scans,
        "description": spec.description,
        "kept_because": kept.kept_because,
        "first_to_catch": list(kept.first_to_catch),
        "catches": list(kept.catches),
        "edges": {
            "beams_crossing": dict(zip(("left", "bottom", "right", "top"), kept.coverage.crossing, strict=True)),
            "beams_ending_on": dict(zip(("left", "bottom", "right", "top"), kept.coverage.ending, strict=True)),
            "scans_with_the_robot_outside": kept.coverage.robot_outside,
        },
        "spec": {
            "seed": spec.seed,
            "params": spec.params._asdict(),
            "scan": dataclasses.asdict(spec.scan),
            "duration": spec.duration,
            "odd_ranges": spec.odd_ranges,
        },
        "world": candidate.world,
    }


def term_summary(settings: TermSettings, term: Term) -> dict[str, Any]:
    """``new_term.json``: everything that made the set, and nothing that depends on the machine or the time."""
    return {
        "schema": SCHEMA,
        "seed": settings.seed,
        "settings": {
            "min_cases": settings.min_cases,
            "max_candidates": settings.max_candidates,
            "mistakes": list(settings.mistakes) if settings.mistakes is not None else "the whole catalogue",
            "scans": list(settings.scans),
        },
        "catalogue": [row.name for row in term.matrix.rows],
        "candidates_tried": term.tried,
        "cases": [_case_summary(kept) for kept in term.kept],
        "refused": [{"candidate": r.index, "name": r.name, "reason": r.reason} for r in term.refused],
        "audit": {
            "uncaught": list(term.findings.uncaught),
            "redundant_cases": list(term.findings.redundant_cases),
            "wrong_level": [{"mistake": name, "problem": problem} for name, problem in term.findings.wrong_level],
        },
    }


def write_term(settings: TermSettings, out: Path, audit: Auditor | None = None) -> Term:
    """Build the set into a folder beside ``out`` and put it in ``out``'s place once it is whole."""

    def make(staging: Path) -> Term:
        term = build_term(settings, staging, audit)
        summary = json.dumps(term_summary(settings, term), indent=2) + "\n"
        write_text_atomically(staging / SUMMARY_NAME, summary)
        cases = tuple((kept.candidate.name, kept.candidate.index) for kept in term.kept)
        record = TermRecord(settings.seed, settings.scans, cases)
        write_text_atomically(staging / "hidden" / RECORD_NAME, record_text(record))
        # No times: the same seed gives the same bytes, audit files included.
        write_audit(staging, term.matrix, term.findings, timed=False)
        return term

    return build_case_directory(out, make)


def _count_hidden(testcases: Path) -> int:
    return count_cases(testcases / "hidden") or DEFAULT_MIN_CASES


def _whole(least: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
        if value < least:
            raise argparse.ArgumentTypeError(f"must be at least {least}, not {value}")
        return value

    return parse


def _scan_range(text: str) -> tuple[int, int]:
    low, dash, high = text.partition("-")
    if not dash or not low.isdigit() or not high.isdigit() or not 10 <= int(low) <= int(high):
        raise argparse.ArgumentTypeError(f"expected MIN-MAX scans with 10 <= MIN <= MAX, e.g. 300-900, not {text!r}")
    return int(low), int(high)


def _exit_on_sigterm(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m scripts.new_term", description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=_whole(0), required=True, help="the term's seed: the same seed, the same set")
    parser.add_argument("--out", type=Path, required=True, help="the folder to write (replaced once complete)")
    parser.add_argument("--min-cases", type=_whole(1), help="at least this many cases (default: as testcases/hidden)")
    parser.add_argument("--max-candidates", type=_whole(1), default=40, help="give up after this many (default 40)")
    parser.add_argument("--mistakes", nargs="+", metavar="NAME", help="only these mistakes of the catalogue")
    parser.add_argument("--scans", type=_scan_range, default=(300, 900), help="a case's scans, MIN-MAX (300-900)")
    parser.add_argument("--jobs", type=_whole(1), default=available_cores(), help="parallel grading runs")
    parser.add_argument("--sandbox", choices=MODE_NAMES, default=None, help="how runs are isolated (as grade)")
    parser.add_argument("--testcases", type=Path, default=Path("testcases"), help="the public and hidden cases now")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return int(stop.code or 0)
    settings = TermSettings(
        seed=args.seed,
        min_cases=args.min_cases or _count_hidden(args.testcases),
        max_candidates=args.max_candidates,
        mistakes=tuple(args.mistakes) if args.mistakes else None,
        scans=args.scans,
        jobs=args.jobs,
        sandbox=args.sandbox,
        testcases=args.testcases,
    )
    # Ctrl-C raises KeyboardInterrupt; a kill becomes SystemExit as well, so no staging folder is left beside --out.
    previous = signal.signal(signal.SIGTERM, _exit_on_sigterm)
    try:
        term = write_term(settings, args.out)
    except AuditError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except TermError as error:
        print(f"error: {error}; nothing was written", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
    print("\n".join(matrix_lines(term.matrix)))
    print(
        f"\n{len(term.kept)} cases from {term.tried} candidates of seed {settings.seed} catch all "
        f"{term.findings.mistakes} mistakes; written: {args.out}/hidden, {args.out}/{SUMMARY_NAME}, "
        f"{args.out}/audit.md and audit.json"
    )
    print(f"install: rm -rf {args.testcases}/hidden && cp -r {args.out}/hidden {args.testcases}/hidden")
    return 0


if __name__ == "__main__":
    sys.exit(main())
