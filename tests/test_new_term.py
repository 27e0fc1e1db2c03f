"""``python -m scripts.new_term``: adds cases until the audit catches the catalogue, deterministic from the seed."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

import pytest

from conftest import REPO
from mapkit.grader.audit.catalogue import Entry
from mapkit.grader.audit.matrix import CaseColumn, Matrix, Outcome, Row
from scripts.case_specs import CASES
from scripts.make_testcases import compare_trees, course_specs, generate_term
from scripts.new_term import SUMMARY_NAME, Term, TermError, TermSettings, main, write_term
from scripts.term_record import RECORD_NAME, TermRecord, read_record

MISTAKES = ("round_cells", "floor_cells", "square_inflation")
SHORT = (300, 400)  # scans: a case is made in about a second


class FakeAudit:
    """Catches the mistakes ``catching`` gives for a candidate's index (the case name's last part)."""

    def __init__(self, catching: dict[int, set[str]]) -> None:
        self.catching = catching
        self.calls: list[tuple[int, tuple[str, ...]]] = []

    def __call__(self, path: Path, entries: Sequence[Entry]) -> Matrix:
        index = int(path.name.rsplit("_", 1)[1])
        self.calls.append((index, tuple(entry.name for entry in entries[1:])))
        caught = self.catching.get(index, set())

        def row(entry: Entry) -> Row:
            lost = entry.name in caught
            outcome = Outcome("WA" if lost else "AC", 0 if lost else 11, 11, "E" if lost else "", 0.1, "")
            return Row(entry.name, entry.description, entry.step, entry.costs, (outcome,))

        rows = [row(entry) for entry in entries]
        return Matrix((CaseColumn(path.name, path.parent.name, True),), rows[0], tuple(rows[1:]), "fake", 1.0)


def _settings(**changes: object) -> TermSettings:
    # Seed 4's first four short candidates all pass the edge checks, so the indices below are the cases.
    base = TermSettings(4, min_cases=1, max_candidates=6, mistakes=MISTAKES, scans=SHORT, testcases=REPO / "testcases")
    return dataclasses.replace(base, **changes)


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


# Which mistakes each of seed 4's candidates catches, in the fake audit of the two tests below.
CATCHING = {0: {"round_cells"}, 1: set(), 2: {"round_cells", "floor_cells"}, 3: {"square_inflation"}}


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Term, Path, FakeAudit]:
    """The set of seed 4 with the fake audit of CATCHING, made once for the tests that only read it."""
    audit = FakeAudit(CATCHING)
    out = tmp_path_factory.mktemp("term") / "one"
    return write_term(_settings(), out, audit), out, audit


@pytest.mark.slow
def test_cases_are_added_until_every_mistake_is_caught_and_a_rerun_gives_the_same_bytes(made, tmp_path) -> None:
    term, out, audit = made
    assert [kept.candidate.index for kept in term.kept] == [0, 2, 3]
    assert [kept.first_to_catch for kept in term.kept] == [("round_cells",), ("floor_cells",), ("square_inflation",)]
    assert term.findings.uncaught == ()
    assert [(r.index, r.reason) for r in term.refused] == [(1, "catches no mistake the kept cases miss")]
    # The first case is graded on everything; after it only the mistakes still uncaught decide, and a kept
    # case is then graded on the rest.
    assert audit.calls[0] == (0, ("round_cells", "floor_cells", "square_inflation"))
    assert audit.calls[1:3] == [(1, ("floor_cells", "square_inflation")), (2, ("floor_cells", "square_inflation"))]
    assert audit.calls[3] == (2, ("round_cells",))
    assert sorted(p.name for p in (out / "hidden").iterdir() if p.is_dir()) == sorted(
        k.candidate.name for k in term.kept
    )
    for kept in term.kept:
        assert sorted(p.name for p in (out / "hidden" / kept.candidate.name).iterdir()) == [
            "case.json",
            "case.txt",
            "description.txt",
            "expected",
        ]
    summary = json.loads((out / SUMMARY_NAME).read_text(encoding="utf-8"))
    assert summary["seed"] == 4 and summary["candidates_tried"] == 4
    assert summary["cases"][0]["kept_because"] == "it catches a mistake no earlier case caught"
    assert summary["cases"][1]["world"]["trajectory"]["waypoints"]
    audit_json = json.loads((out / "audit.json").read_text("utf-8"))
    assert (out / "audit.md").is_file() and audit_json["findings"]["uncaught"] == []
    write_term(_settings(), tmp_path / "two", FakeAudit(CATCHING))
    assert _files(out) == _files(tmp_path / "two")


@pytest.mark.slow
def test_the_set_keeps_its_recipe_and_make_testcases_regenerates_it_from_there(made, tmp_path) -> None:
    term, out, _ = made
    hidden = out / "hidden"
    record = read_record(hidden / RECORD_NAME)
    assert record == TermRecord(4, SHORT, tuple((kept.candidate.name, kept.candidate.index) for kept in term.kept))
    generate_term(tmp_path / "again" / "hidden", record)
    assert compare_trees(hidden, tmp_path / "again" / "hidden") == []
    # Installed, the set replaces the course's hidden cases in what make testcases regenerates.
    assert course_specs(out) == tuple(spec for spec in CASES if spec.suite == "public")
    assert course_specs(tmp_path / "elsewhere") == CASES


@pytest.mark.slow
def test_at_least_min_cases_are_kept(tmp_path) -> None:
    term = write_term(_settings(min_cases=2), tmp_path / "set", FakeAudit({0: set(MISTAKES)}))
    assert [kept.candidate.index for kept in term.kept] == [0, 1]
    assert term.kept[1].kept_because == "the course grades at least 2 hidden cases"


@pytest.mark.slow
def test_it_gives_up_naming_what_is_uncaught_and_leaves_an_older_set_alone(tmp_path) -> None:
    out = tmp_path / "set"
    (out / "hidden" / "last_term").mkdir(parents=True)
    (out / "hidden" / "last_term" / "case.txt").write_text("old\n", encoding="utf-8")
    with pytest.raises(TermError, match=r"seed 4: after 2 candidates \(1 kept\) no case catches floor"):
        write_term(_settings(max_candidates=2), out, FakeAudit({0: {"round_cells", "square_inflation"}}))
    assert _files(out) == {"hidden/last_term/case.txt": b"old\n"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set"]  # no staging folder left behind


@pytest.mark.slow
def test_the_real_audit_catches_a_small_catalogue_and_reruns_to_the_same_set(tmp_path, capsys) -> None:
    arguments = ["--seed", "5", "--mistakes", *MISTAKES, "--min-cases", "1", "--scans", "300-400"]
    arguments += ["--testcases", str(REPO / "testcases"), "--jobs", "2"]
    assert main([*arguments, "--out", str(tmp_path / "one")]) == 0
    printed = capsys.readouterr().out
    assert "| `floor_cells` | E |" in printed and "catch all 3 mistakes" in printed
    audit = json.loads((tmp_path / "one" / "audit.json").read_text(encoding="utf-8"))
    assert audit["findings"]["uncaught"] == [] and audit["cases"]
    assert main([*arguments, "--out", str(tmp_path / "two")]) == 0
    assert f"install: rm -rf {REPO / 'testcases'}/hidden && cp -r {tmp_path / 'one'}/hidden" in printed
    assert _files(tmp_path / "one") == _files(tmp_path / "two")  # the audit files hold no times


def test_bad_arguments_exit_2(capsys) -> None:
    assert main(["--out", "x"]) == 2
    assert "--seed" in capsys.readouterr().err
    assert main(["--seed", "-1", "--out", "x"]) == 2
    assert main(["--seed", "1", "--out", "x", "--scans", "900-300"]) == 2
    assert "argument --scans: expected MIN-MAX" in capsys.readouterr().err
