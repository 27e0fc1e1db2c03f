"""Build the Kattis problem package of the mapping assignment.

    python -m mapkit.shipping.kattis_build [--out dist/kattis/mapping] [--testcases testcases] [--python PATH]

writes, from the graded cases and the kit's own code, a package in the
(legacy) Kattis problem format that ``verifyproblem`` checks:

* ``problem.yaml``: a scoring problem with a custom scoring validator;
  ``problem_statement/problem.en.tex``;
* ``data/sample/``: the first scan of each public case (``SAMPLE_SCANS``;
  problemtools prints every sample in the statement), judged but worth
  nothing; ``data/secret/``: all the cases, ``config.POINTS_PER_CASE``
  points each (``E_POINTS`` + ``C_POINTS``); ``testdata.yaml`` files that
  sum the points, so the most a submission gets follows the case set;
* ``include/python3/``: the judge's ``main.py`` and the kit modules it
  imports, so a submission is the student's ``mapping.py`` alone;
* ``input_validators/mapping/`` and ``output_validators/mapping/``: the
  programs of ``mapkit.kattis.input_validator`` and ``mapkit.kattis.output_validator``,
  with the grader's scoring modules;
* ``submissions/``: ``accepted/fast_reference`` (the vectorized reference,
  every point) and ``accepted/model_answer`` (the readable reference, which
  sets the time limit a plain-Python solution gets), ``partially_accepted/``
  ``e_level`` (occupied cells only) and ``whole_map_update`` (updates of
  the whole map), every E point each, and ``wrong_answer/stub`` (the
  student stub, 0 points).

Beside the package (in its parent folder) it writes ``languages.yaml``, which
``verifyproblem`` reads from there: it runs Python 3 with ``--python`` (this
interpreter by default), which has numpy, instead of problemtools' default
PyPy. It is not part of the package.

Every case's answer is checked against its ``expected/`` files first
(``mapkit.shipping.kattis_cases``), and the packaged ``main.py`` and validators are run
once on the smallest case from a bare copy of the package (no repository on
the path). The package is written to a temporary folder and renamed into
place, so a failed build leaves the old one intact.
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path, PurePosixPath
from typing import NamedTuple

from mapkit.core.atomic_write import write_text_atomically
from mapkit.grader import config
from mapkit.grader.judge.suite import SuiteError, find_case_paths, load_cases
from mapkit.reference.catalogue import CatalogueError, Mistake, Step, by_name, mistake_text
from mapkit.shipping.build_command import run_build
from mapkit.shipping.closure import ClosureError, module_closure
from mapkit.shipping.errors import BuildError
from mapkit.shipping.kattis_cases import ACCEPTED_SOLUTION, CaseFiles, CaseFilesError, case_files

__all__ = [
    "DEFAULT_OUT",
    "LANGUAGE",
    "REPO",
    "PackageSummary",
    "build_package",
    "grade_rules_text",
    "main",
]

REPO = Path(__file__).resolve().parents[2]
DEFAULT_OUT = Path("dist/kattis/mapping")
LANGUAGE = "python3"  # the Kattis language the package targets: its include folder and the check's override
KATTIS = REPO / "mapkit" / "kattis"  # the judge's code, which the package holds, and its templates
TEMPLATES = KATTIS / "templates"
REFERENCE = "mapkit/reference/mapping.py"  # the readable model answer
STUB = "mapping_assignment/mapping.py"  # what students start from
LANGUAGES_NAME = "languages.yaml"  # verifyproblem reads it from the package's parent folder
OUTPUT_MIB = 8
# Every sample is printed in the statement, and a whole case (thousands of lines, some of 20 000
# characters) is more than problem2pdf can set: the samples are the public cases' first scans.
SAMPLE_SCANS = 1
_JUDGE_SUBSTITUTES = {
    "mapkit.core.render": "no_pictures.py",
}
# The judges' partially accepted submissions: the accepted one (the reference's vectorized solution) with
# one snippet replaced. The E level alone marks no free cell; the whole-map update is the catalogue's mistake.
_E_LEVEL_ONLY = Mistake(
    "e_level_only",
    "only the end cells are marked: no free space",
    Step.FREE,
    "C",
    "        cells[free_y, free_x] = self.free_space\n",
    "",
)
_VARIANTS = {
    "partially_accepted/e_level": _E_LEVEL_ONLY,
    "partially_accepted/whole_map_update": by_name("rectangle_whole_map"),
}
JUDGE_THIRD_PARTY = ("numpy",)  # the judge's Python: the standard library and numpy


class PackageSummary(NamedTuple):
    path: Path
    samples: tuple[str, ...]
    secret: tuple[str, ...]
    max_score: int
    submissions: tuple[str, ...]  # e.g. "accepted/fast_reference"


Tree = dict[PurePosixPath, str]  # path in the package: the file's text


def _fill(template: str, values: dict[str, object]) -> str:
    text = (TEMPLATES / template).read_text(encoding="utf-8")
    for key, value in values.items():
        text = text.replace("{{" + key + "}}", str(value))
    if "{{" in text:
        raise BuildError(f"{TEMPLATES / template}: a placeholder is left unfilled: {text[text.index('{{') :][:40]!r}")
    return text


def _program(entry: str, allowed: tuple[str, ...] = ()) -> dict[PurePosixPath, str]:
    """A Python program for the judge: ``entry``'s module as ``main.py`` and every kit module it imports.

    ``allowed``: the never-shipped prefixes it may hold (a judges' accepted submission is the reference).
    """
    substitutes = {name: (KATTIS / file).read_text(encoding="utf-8") for name, file in _JUDGE_SUBSTITUTES.items()}
    try:
        files = module_closure([entry], REPO, JUDGE_THIRD_PARTY, substitutes, allowed)
    except ClosureError as error:
        raise BuildError(f"cannot package {entry} for the judge: {error}") from None
    entry_path = PurePosixPath(*entry.split(".")).with_suffix(".py")
    program = {PurePosixPath("main.py"): files.pop(entry_path)}
    program.update(files)
    return program


def grade_rules_text(case_count: int) -> str:
    """The course's grades over ``case_count`` cases (``config.GRADE_THRESHOLDS``) as the statement's sentence.

    >>> text = grade_rules_text(5)  # C needs every point, E every E point
    >>> f"At least {config.POINTS_PER_CASE * 5} points give grade C" in text, f"{config.E_POINTS * 5} grade E" in text
    (True, True)
    """
    (best, best_per_case), *others = config.GRADE_THRESHOLDS
    parts = [f"At least {best_per_case * case_count} points give grade {best}"]
    parts += [f"at least {per_case * case_count} grade {grade}" for grade, per_case in others]
    return ", ".join(parts) + f"; fewer give grade {config.FAIL_GRADE}."


def _testdata(cases: Sequence[CaseFiles], group: str, flags: str, score_range: str) -> str:
    lines = [f"# {group}: {len(cases)} cases, 0 to {score_range.split()[1]} points."]
    lines += [f"#   {case.name}: {case.description}" for case in cases]
    lines += [f"grader_flags: {flags}", f"range: {score_range}"]
    return "\n".join(lines) + "\n"


def _variant(text: str, mistake: Mistake, name: str) -> str:
    try:
        return mistake_text(text, mistake)
    except CatalogueError as error:
        raise BuildError(f"the {name} submission cannot be made: {error}") from None


def _tree(samples: Sequence[CaseFiles], secret: Sequence[CaseFiles], public: Sequence[str]) -> Tree:
    tree: Tree = {}
    per_case = config.POINTS_PER_CASE
    largest = max(len(case.answer_text) for case in secret) / 2**20
    tree[PurePosixPath("problem.yaml")] = _fill(
        "problem.yaml",
        {
            "MEMORY_MIB": config.AS_LIMIT_BYTES // 2**20,
            "OUTPUT_MIB": OUTPUT_MIB,
            "LARGEST_ANSWER_MIB": f"{largest:.1f}",
            "TIME_MULTIPLIER": f"{config.CPU_FACTOR:g}",
        },
    )
    tree[PurePosixPath("problem_statement/problem.en.tex")] = _fill(
        "problem.en.tex",
        {
            "SECRET_CASES": len(secret),
            "CASE_POINTS": per_case,
            "E_POINTS": config.E_POINTS,
            "C_POINTS": config.C_POINTS,
            "GRADE_RULES": grade_rules_text(len(secret)),
            "SAMPLE_SCANS": "the first scan" if SAMPLE_SCANS == 1 else f"the first {SAMPLE_SCANS} scans",
            "PUBLIC_NAMES": ", ".join(r"\texttt{" + name.replace("_", r"\_") + "}" for name in public),
        },
    )
    total = per_case * len(secret)
    tree[PurePosixPath("data/testdata.yaml")] = (
        "# The score is the secret group's (ignore_sample): the samples are judged but earn nothing.\n"
        "# on_reject: continue judges every case, so a case's failure costs only its own points.\n"
        f"on_reject: continue\ngrader_flags: ignore_sample\nrange: 0 {total}\n"
    )
    # accept_if_any_accepted: a run earning any point is accepted with its score, as the grader sums points.
    flags = "sum accept_if_any_accepted"
    tree[PurePosixPath("data/sample/testdata.yaml")] = _testdata(
        samples, "sample", flags, f"0 {per_case * len(samples)}"
    )
    tree[PurePosixPath("data/secret/testdata.yaml")] = _testdata(secret, "secret", flags, f"0 {total}")
    for group, cases in (("sample", samples), ("secret", secret)):
        for case in cases:
            tree[PurePosixPath(f"data/{group}/{case.name}.in")] = case.input_text
            tree[PurePosixPath(f"data/{group}/{case.name}.ans")] = case.answer_text

    judge = _program("mapkit.kattis.main")
    for path, text in judge.items():
        tree[PurePosixPath(f"include/{LANGUAGE}") / path] = text
    for folder, module in (
        ("input_validators", "mapkit.kattis.input_validator"),
        ("output_validators", "mapkit.kattis.output_validator"),
    ):
        for path, text in _program(module).items():
            tree[PurePosixPath(folder, "mapping") / path] = text
    fast_text = ACCEPTED_SOLUTION.read_text(encoding="utf-8")
    solutions = {
        "accepted/fast_reference": fast_text,
        **{name: _variant(fast_text, mistake, name) for name, mistake in _VARIANTS.items()},
    }
    for name, text in solutions.items():
        tree[PurePosixPath("submissions", name, "mapping.py")] = text
    tree[PurePosixPath("submissions/accepted/model_answer/mapping.py")] = (REPO / REFERENCE).read_text(encoding="utf-8")
    tree[PurePosixPath("submissions/wrong_answer/stub/mapping.py")] = (REPO / STUB).read_text(encoding="utf-8")
    return tree


def _write_tree(tree: Tree, folder: Path) -> None:
    for path, text in sorted(tree.items()):
        target = folder / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")


def _run(command: list[str], stdin: str, cwd: str, what: str, wanted: int, case: str) -> str:
    done = subprocess.run(command, input=stdin, capture_output=True, text=True, cwd=cwd, check=False)
    if done.returncode != wanted:
        raise BuildError(f"self-check: the packaged {what} exited {done.returncode} on {case}:\n{done.stderr[-2000:]}")
    return done.stdout


def _self_check(folder: Path, case: CaseFiles, python: str) -> None:
    """Run the packaged main.py (with the quick model answer) and validators on one case, from a bare copy.

    The interpreter ignores PYTHONPATH and the user's site (-E -s), writes no .pyc (-B) and runs
    outside the repository, so a module missing from the package fails here.
    """
    with tempfile.TemporaryDirectory(prefix="kattis-self-check-") as scratch:
        run = Path(scratch) / "run"
        shutil.copytree(folder / "submissions/accepted/fast_reference", run)
        shutil.copytree(folder / "include" / LANGUAGE, run, dirs_exist_ok=True)
        feedback = Path(scratch) / "feedback"
        feedback.mkdir()
        answer = folder / f"data/secret/{case.name}.ans"
        bare = [python, "-B", "-E", "-s"]
        output = _run([*bare, str(run / "main.py")], case.input_text, scratch, "main.py", 0, case.name)
        if output != case.answer_text:
            raise BuildError(f"self-check: the packaged main.py and quick model answer did not write {answer.name}")
        input_validator = str(folder / "input_validators/mapping/main.py")
        _run([*bare, input_validator], case.input_text, scratch, "input validator", 42, case.name)
        output_validator = [*bare, str(folder / "output_validators/mapping/main.py"), "-", str(answer), f"{feedback}/"]
        _run(output_validator, output, scratch, "output validator", 42, case.name)
        score = (feedback / "score.txt").read_text(encoding="utf-8").strip()
        if score != str(config.POINTS_PER_CASE):
            raise BuildError(f"self-check: the packaged output validator gave the answer {score} points")


def _languages_yaml(python: str) -> str:
    """problemtools' language settings for ``LANGUAGE``, run with ``python`` (JSON strings are YAML strings)."""
    command = shlex.quote(python)
    settings = {
        "name": "Python 3 (CPython with numpy)",
        "compile": command + " -m py_compile {files}",
        "run": command + ' "{mainfile}"',
    }
    lines = [
        "# For checking the package beside this file with verifyproblem, not part of it: the package",
        f"# targets Kattis's {LANGUAGE} with numpy, which problemtools runs with PyPy by default.",
        f"{LANGUAGE}:",
        *(f"  {key}: {json.dumps(value)}" for key, value in settings.items()),
    ]
    return "\n".join(lines) + "\n"


def build_package(
    out: Path = DEFAULT_OUT,
    testcases: Path = REPO / "testcases",
    python: str | None = sys.executable,
) -> PackageSummary:
    """Build the package at ``out`` (replacing it); ``BuildError`` when the cases or the code do not fit."""
    out = Path(out).absolute()
    try:
        # The course's E/C problem: never the noise level's cases, whatever the config says.
        public = load_cases(find_case_paths(None, "public", Path(testcases), noise=False))
        hidden = load_cases(find_case_paths(None, "hidden", Path(testcases), noise=False))
        samples = [case_files(case, SAMPLE_SCANS) for case in public]
        secret = [case_files(case) for case in [*public, *hidden]]
    except (SuiteError, CaseFilesError) as error:
        raise BuildError(str(error)) from None
    names = [case.name for case in secret]
    if len(set(names)) != len(names):
        raise BuildError(f"{testcases}: two cases share a name: {sorted(names)}")
    tree = _tree(samples, secret, [case.name for case in public])
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        staging.chmod(0o755)  # mkdtemp makes it private; the package is for others to read
        _write_tree(tree, staging)
        smallest = min(secret, key=lambda case: len(case.input_text))
        _self_check(staging, smallest, python or sys.executable)
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            out.rename(old / out.name)
        staging.rename(out)
        if old is not None:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if python:
        write_text_atomically(out.parent / LANGUAGES_NAME, _languages_yaml(python))
    submissions = sorted({str(PurePosixPath(*path.parts[1:3])) for path in tree if path.parts[0] == "submissions"})
    return PackageSummary(
        out,
        tuple(case.name for case in samples),
        tuple(names),
        config.POINTS_PER_CASE * len(names),
        tuple(submissions),
    )


def _build(args: argparse.Namespace) -> str:
    summary = build_package(args.out, args.testcases, args.python)
    return (
        f"{summary.path}: {len(summary.samples)} sample and {len(summary.secret)} secret cases "
        f"(max {summary.max_score} points), submissions {', '.join(summary.submissions)}; "
        f"check it with: verifyproblem -j 2 {summary.path} -p config data validators graders submissions"
    )


def main(argv: list[str] | None = None) -> int:
    """Build the package; the exit code of ``mapkit.shipping.build_command.run_build``."""
    parser = argparse.ArgumentParser(
        prog="python -m mapkit.shipping.kattis_build", description="Build the Kattis problem package."
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the package folder (default: %(default)s)")
    parser.add_argument(
        "--testcases", type=Path, default=REPO / "testcases", help="the graded cases (public/, hidden/)"
    )
    parser.add_argument(
        "--python", default=sys.executable, help="the Python 3 with numpy that languages.yaml gives verifyproblem"
    )
    return run_build(parser, _build, argv)


if __name__ == "__main__":
    sys.exit(main())
