"""The audit (``python -m mapkit.grader audit``) on two tiny cases built here, whose catches are known by construction.

``edge_room`` (public) has a beam that ends in column ``width``, just past
the right edge; ``max_range_reading`` (hidden) has a reading exactly at
``range_max``. Neither has a laser that starts anywhere but angle 0, so
``bearing_without_angle_min`` gets through. Every run goes through the
grader's sandbox, as grading does.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mapkit.core.case import DESCRIPTION_NAME, LOG_NAME, PARAMS_NAME, MapParams, load_case, params_to_json
from mapkit.core.expected import write_expected
from mapkit.grader import cli
from mapkit.grader.audit.catalogue import CONTROL, load_entries
from mapkit.grader.audit.errors import AuditError
from mapkit.grader.audit.findings import find_findings
from mapkit.grader.audit.matrix import audit_case_paths, run_matrix
from mapkit.grader.audit.report import column_labels, write_audit
from mapkit.grader.staff import staff_tools
from mapkit.reference.outputs import compute_expected


def main(argv: list[str]) -> int:
    """The grader's command line as ``python -m mapkit.grader`` runs it in this checkout: with the staff's tools."""
    return cli.main(argv, staff=staff_tools())


PARAMS = MapParams("odom", 0.1, 20, 20, 0.0, 0.0, 0.0, 2)
QUARTER = 1.5707963267948966


def _scan_line(seq: int, x: float, y: float, ranges: list[float], range_max: float = 3.5) -> str:
    odom = f"{seq}, {seq + 1}000000000, odom, {x}, {y}, 0.0, 0.0, 0.0, 0.0, 1.0"
    values = " ".join(str(r) for r in ranges)
    laser = f"{seq}, {seq + 1}002000000, base_scan, 0.0, 6.28, {QUARTER}, 0.0, 0.0, 0.1, {range_max}, [{values}]"
    return f"{odom}; {laser}"


def _write_case(folder: Path, lines: list[str]) -> Path:
    folder.mkdir(parents=True)
    (folder / LOG_NAME).write_text("\n".join(lines) + "\n", encoding="utf-8")
    (folder / PARAMS_NAME).write_text(params_to_json(PARAMS), encoding="utf-8")
    (folder / DESCRIPTION_NAME).write_text("built by tests/test_audit.py\n", encoding="utf-8")
    write_expected(folder / "expected", compute_expected(load_case(folder)))
    return folder


@pytest.fixture(scope="module")
def testcases(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("testcases")
    # Beam 0 ends at x = 2.05 m: cell 20 of a 20-cell row, one past the last.
    _write_case(root / "public" / "edge_room", [_scan_line(0, 1.05, 1.05, [1.0, 0.5, 0.5, 0.5])])
    # Beam 3 reads exactly range_max (0.8 m): no return, but a wall at cell (10, 2) if it were used.
    _write_case(root / "hidden" / "max_range_reading", [_scan_line(0, 1.05, 1.05, [0.5, 0.5, 0.5, 0.8], 0.8)])
    return root


AUDITED = ["right_edge_inclusive", "range_max_inclusive", "square_inflation", "bearing_without_angle_min"]


@pytest.fixture(scope="module")
def audited(testcases: Path):
    matrix = run_matrix(audit_case_paths([testcases]), load_entries(AUDITED), jobs=2)
    return matrix, find_findings(matrix.cases, matrix.rows)


@pytest.mark.slow
def test_audit_matrix_says_what_each_case_costs_each_mistake(audited) -> None:
    matrix, _ = audited
    assert [(case.name, case.hidden) for case in matrix.cases] == [("edge_room", False), ("max_range_reading", True)]
    table = {row.name: [(o.verdict, o.loss, o.lost) for o in row.outcomes] for row in matrix.rows}
    assert table == {
        "right_edge_inclusive": [("RTE", "E", 11), ("AC", "", 0)],
        "range_max_inclusive": [("AC", "", 0), ("WA", "E", 11)],
        "square_inflation": [("WA", "C", 1), ("WA", "C", 1)],
        "bearing_without_angle_min": [("AC", "", 0), ("AC", "", 0)],
    }
    assert matrix.control.name == CONTROL and all(o.verdict == "AC" for o in matrix.control.outcomes)


@pytest.mark.slow
def test_audit_findings_flag_the_uncaught_the_hidden_only_and_the_public_share(audited) -> None:
    _, findings = audited
    assert findings.uncaught == ("bearing_without_angle_min",)
    assert findings.hidden_only == ("range_max_inclusive",)
    assert findings.redundant_cases == ()
    assert findings.wrong_level == ()
    assert findings.public_share == pytest.approx(2 / 4)
    assert findings.failed


@pytest.mark.slow
def test_audit_files_hold_the_matrix_and_the_findings(audited, tmp_path: Path) -> None:
    matrix, findings = audited
    markdown, document = write_audit(tmp_path / "out", matrix, findings)
    text = markdown.read_text(encoding="utf-8")
    assert "| `right_edge_inclusive` | E | 11 RTE | · |" in text
    assert "| `square_inflation` | C | 1 | 1 |" in text
    assert "- P1: public/edge_room" in text and "- H1: hidden/max_range_reading" in text
    assert "Not caught by any case (the audit fails on these): `bearing_without_angle_min`." in text
    record = json.loads(document.read_text(encoding="utf-8"))
    assert record["schema"] == 1 and record["findings"]["failed"] is True
    rows = {row["name"]: row for row in record["mistakes"]}
    assert list(rows) == [row.name for row in matrix.rows]  # the catalogue's order
    assert sorted(rows) == sorted(AUDITED)
    assert rows["right_edge_inclusive"]["caught_by"] == ["edge_room"]
    assert rows["square_inflation"]["outcomes"][1] == {
        "case": "max_range_reading",
        "verdict": "WA",
        "points": 10,
        "max_points": 11,
        "lost": 1,
        "loss": "C",
        "cpu_s": rows["square_inflation"]["outcomes"][1]["cpu_s"],
        "message": rows["square_inflation"]["outcomes"][1]["message"],
    }
    assert column_labels(matrix.cases) == ["P1", "H1"]


def test_audit_command_exits_0_when_the_set_catches_every_mistake(testcases: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "audit"
    code = main(["audit", "--cases", str(testcases), "--mistakes", "right_edge_inclusive", "--out", str(out)])
    assert code == 0
    assert "Verdict: **passed**" in capsys.readouterr().out
    assert (out / "audit.md").is_file() and (out / "audit.json").is_file()


def test_audit_command_exits_1_when_a_mistake_gets_through(testcases: Path, tmp_path: Path) -> None:
    arguments = ["audit", "--cases", str(testcases / "public"), "--mistakes", "bearing_without_angle_min"]
    assert main([*arguments, "--out", str(tmp_path / "audit")]) == 1


def test_audit_refuses_cases_on_which_the_base_solution_loses_points(testcases: Path, tmp_path: Path) -> None:
    broken = tmp_path / "public" / "edge_room"
    broken.mkdir(parents=True)
    for name in (LOG_NAME, PARAMS_NAME, DESCRIPTION_NAME):
        (broken / name).write_bytes((testcases / "public" / "edge_room" / name).read_bytes())
    # The expected maps of another case: no solution can match them.
    other = load_case(testcases / "hidden" / "max_range_reading")
    write_expected(broken / "expected", compute_expected(other))
    with pytest.raises(AuditError, match="the base solution itself loses points on edge_room"):
        run_matrix([broken], load_entries(["square_inflation"]), jobs=1)


def test_audit_names_a_path_that_holds_no_case(tmp_path: Path, capsys) -> None:
    assert main(["audit", "--cases", str(tmp_path), "--out", str(tmp_path / "audit")]) == 2
    assert "neither a case directory" in capsys.readouterr().err


def test_audit_names_an_unknown_mistake(testcases: Path, tmp_path: Path, capsys) -> None:
    assert main(["audit", "--cases", str(testcases), "--mistakes", "no_such_slip", "--out", str(tmp_path)]) == 2
    assert "no mistake 'no_such_slip' in the catalogue" in capsys.readouterr().err


def test_audit_without_the_staffs_tools_says_it_is_the_staffs(tmp_path: Path, capsys) -> None:
    assert cli.main(["audit", "--out", str(tmp_path / "audit")], staff=None) == 2
    assert "only the staff's checkout of the kit holds" in capsys.readouterr().err
    assert not (tmp_path / "audit").exists()
