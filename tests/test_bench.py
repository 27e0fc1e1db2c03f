"""The benchmarks run: ``--quick`` on tiny inputs writes a well-formed table. No timed assertions."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from bench import report
from bench.class_fixture import CORRECT, SOLUTION, VARIANTS, FixtureError, Variant, class_plan, variant_text
from bench.class_throughput import ClassComparison, ClassThroughput, VariantOutcome
from bench.parse_speed import parse_course_style, same_values
from bench.report import TABLE_HEADER, class_rows, startup_rows
from bench.run import main
from bench.sandbox_modes import BASELINE, JAIL, bubblewrap_problem
from bench.sandbox_startup import ModeStartup, SandboxStartup
from bench.timing import from_runs
from conftest import make_record
from mapkit.core.course_log import format_record, parse_log_text
from mapkit.grader.sandbox.jail import SandboxMode


def table_lines(text: str) -> list[str]:
    """The lines of the first Markdown table of ``text``."""
    lines = text.splitlines()
    start = lines.index("| " + " | ".join(TABLE_HEADER) + " |")
    end = next((n for n in range(start, len(lines)) if not lines[n].startswith("|")), len(lines))
    return lines[start:end]


def cells(line: str) -> list[str]:
    return [cell.strip() for cell in re.split(r"(?<!\\)\|", line)[1:-1]]


@pytest.mark.slow
def test_quick_bench_writes_a_well_formed_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "results.md"
    assert main(["--quick", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# Benchmarks (quick run")
    assert re.search(r"Machine: \d+ cores, .+; CPython \d+\.\d+\.\d+, numpy \d", text)
    assert "Load average (1/5/15 min) before:" in text
    rows = table_lines(text)
    assert all(len(cells(line)) == len(TABLE_HEADER) for line in rows)
    measures = [cells(line)[0] for line in rows[2:]]
    for wanted in (
        "readable reference",
        "vectorized reference",
        "`make run` of the readable reference",
        "… the same writing the bag",
        "bag's cost",
        "course-style parse",
        "`parse_log_text`",
    ):
        assert any(measure.startswith(wanted) for measure in measures), wanted
    assert any(measure.startswith("grader overhead") for measure in measures)
    assert any("(grades as designed)" in measure for measure in measures)
    assert "bit-identical: yes" in text and "same numbers: yes" in text
    # The jail's cost: the baseline's rows always, the jail's figures where bubblewrap runs.
    by_measure = {cells(line)[0]: cells(line) for line in rows[2:]}
    jail_rows = [
        "jail's start-up cost per run",
        "jail's cost in class throughput",
        "… the same run in the bubblewrap jail",
    ]
    for wanted in ["one run, start to teardown, of a submission that does nothing", *jail_rows]:
        assert any(measure.startswith(wanted) for measure in measures), wanted
    jail_cells = [row for measure, row in by_measure.items() if measure.startswith(tuple(jail_rows))]
    if bubblewrap_problem():
        assert all(row[1] == "—" and "bubblewrap cannot run here" in text for row in jail_cells)
    else:
        assert any(re.match(r"… the same \d+ unsandboxed", measure) for measure in measures), measures
        assert any(measure.endswith("(grades as designed)") and "unsandboxed" in measure for measure in measures)
        assert all(re.fullmatch(r"[+-]?\d+\.\d (ms|s|% less|% more)", row[1]) for row in jail_cells), jail_cells
        assert "both modes gave every variant the same grades and verdicts: yes" in text
    # The same table goes to stdout.
    assert table_lines(capsys.readouterr().out) == rows


def _class(mode: SandboxMode, wall_s: float, students: int = 4) -> ClassThroughput:
    outcomes = (VariantOutcome("correct", "C", students, (("C", students),), (("AC", 8 * students),)),)
    return ClassThroughput(mode, students, 8, 2, 2, wall_s, 50_000, 40_000, 1.0, 5.0, 0.15, 0.12, outcomes)


def _startup(jail: bool) -> SandboxStartup:
    baseline = ModeStartup(BASELINE, from_runs([0.130, 0.140, 0.150]), 0.120)
    jail_startup = ModeStartup(JAIL, from_runs([0.150, 0.160, 0.170]), 0.135) if jail else None
    problem = "" if jail else "bubblewrap is not installed; install bubblewrap"
    return SandboxStartup(Path("square_room"), 2, 90_000, baseline, jail_startup, problem, "", True)


def test_jail_rows_give_the_difference_and_the_ratio_against_the_baseline() -> None:
    whole = _class(JAIL, 250.0, students=16)
    klass = ClassComparison(whole, _class(JAIL, 64.0), _class(BASELINE, 60.0), "")
    loss = klass.throughput_loss
    assert loss is not None and math.isclose(loss, 1 - 60 / 64)
    rows = class_rows(klass, quick=False)
    assert rows[0][0].startswith("a class: 16 submissions") and "in the bubblewrap jail" in rows[0][0]
    assert [row[1] for row in rows[-3:-1]] == ["3.8 submissions/min", "4.0 submissions/min"]
    assert rows[-1][1:] == ("6.2 % less", "", "≤ 10 % less", "yes")
    slow = ClassComparison(whole, _class(JAIL, 70.0), _class(BASELINE, 60.0), "")
    assert class_rows(slow, quick=False)[-1][1:] == ("14.3 % less", "", "≤ 10 % less", "**no**")
    assert any("same grades and verdicts: yes" in line for line in report._class_notes(klass))
    assert startup_rows(_startup(jail=True), quick=False)[-1][1:] == ("+20.0 ms", "", "≤ 50 ms", "yes")


def test_jail_rows_say_so_where_bubblewrap_cannot_run() -> None:
    klass = ClassComparison(_class(BASELINE, 60.0), None, None, "bubblewrap is not installed")
    assert klass.throughput_loss is None
    rows = [*class_rows(klass, quick=False), *startup_rows(_startup(jail=False), quick=False)]
    assert "unsandboxed" in rows[0][0]
    jail_rows = [row for row in rows if row[0].startswith(("jail's", "… the same run in the bubblewrap jail"))]
    assert len(jail_rows) == 3
    assert all(row[1] == "—" and row[4] in ("", "—") for row in jail_rows)
    assert all("bubblewrap cannot run here" in row[0] for row in jail_rows if row[3] != "≤ 50 ms")
    notes = report._class_notes(klass) + report._startup_notes(_startup(jail=False))
    assert sum("The jail was not measured" in line or "the jail was not measured" in line for line in notes) == 2


def test_bench_refuses_an_unknown_option() -> None:
    assert main(["--bogus"]) == 2


def test_every_variant_changes_the_solution_once() -> None:
    solution = SOLUTION.read_text(encoding="utf-8")
    texts = {variant.name: variant_text(solution, "s001", variant) for variant in VARIANTS}
    assert texts[CORRECT.name] == "# Student s001 (bench class fixture; variant: correct)\n" + solution
    bodies = {text.split("\n", 1)[1] for text in texts.values()}
    assert len(bodies) == len(VARIANTS)


def test_variant_with_a_missing_snippet_is_refused() -> None:
    stale = Variant("stale", "a snippet no longer in the solution", "F", "no such line", "")
    with pytest.raises(FixtureError, match="'stale' expects its snippet exactly once, found it 0 times"):
        variant_text(SOLUTION.read_text(encoding="utf-8"), "s001", stale)


def test_class_of_one_hundred_mixes_correct_buggy_and_crashing() -> None:
    plan = class_plan(100)
    names = [variant.name for _, variant in plan]
    assert len({student for student, _ in plan}) == 100
    assert names.count("correct") == 76
    assert all(names.count(variant.name) == 4 for variant in VARIANTS[1:6])
    assert names.count("crash_inflate_typo") == names.count("crash_end_cells_off_the_map") == 2


def test_course_style_parse_reads_what_parse_log_text_reads() -> None:
    records = [
        make_record(position=(0.5, -0.25), yaw=0.3, ranges=[1.25, math.inf, math.nan, 0.5], line=1),
        make_record(position=(1.0, 2.0), yaw=-1.0, ranges=[3.0, 0.1], line=2),
    ]
    text = "".join(format_record(record) + "\n" for record in records)
    baseline = parse_course_style(text)
    assert [line.scan_frame for line in baseline] == ["base_scan", "base_scan"]
    assert same_values(baseline, parse_log_text(text))
    shifted = parse_log_text(text.replace("1.25", "1.5"))
    assert not same_values(baseline, shifted)
