"""Refuse a RAYTRACE=stub kit that ships a working raytrace under any name.

Students of the RAYTRACE=stub kit write ``Mapping.raytrace``; a function of
the kit that already does it gives the answer away, whatever it is called
and wherever it sits. The line check of ``mapkit.student_kit.leak_check`` finds
only the reference's own lines, so this check runs the code instead:
every top-level function and every method of every shipped ``.py`` file
that can be called with two arguments (``raytrace(start, end)`` without
``self``) is called on a few segments of the specification (``PROBE``
traversals: start, end and the course's cells), and the kit is refused when
one returns the expected cells, in any order, for every one of them.

The calls run in a child process (``sys.executable -I``) on a copy of the
kit's Python files in a temporary folder, its working directory, so a
function that writes files or never returns harms nothing: each call has
``CALL_TIMEOUT_S`` seconds, the whole probe ``PROBE_TIMEOUT_S``. A module
that cannot be imported cannot be checked, and is refused too.
"""

from __future__ import annotations

import ast
import json
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

from mapkit.core.cells import Cell

__all__ = ["CALL_TIMEOUT_S", "PROBE_TIMEOUT_S", "Candidate", "candidates", "working_raytraces"]

CALL_TIMEOUT_S = 2.0
PROBE_TIMEOUT_S = 120.0

# Called before the modules are imported: the student file imports the course's names (grid_map, local.*).
_PREPARE = ("mapping_assignment.course_imports", "install_course_modules")


class Candidate(NamedTuple):
    path: str  # in the kit
    module: str  # its import name
    qualname: str  # "function" or "Class.method"
    line: int
    kind: str  # "function", "method", "staticmethod" or "classmethod"


def _module_name(path: str) -> str:
    parts = path[: -len(".py")].split("/")
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _takes_two(function: ast.FunctionDef, bound: bool) -> bool:
    """Whether ``function`` can be called with two positional arguments (after ``self`` when ``bound``)."""
    arguments = function.args
    positional = [*arguments.posonlyargs, *arguments.args][1 if bound else 0 :]
    required = len(positional) - len(arguments.defaults)
    keywords_needed = any(default is None for default in arguments.kw_defaults)
    return not keywords_needed and required <= 2 and (len(positional) >= 2 or arguments.vararg is not None)


def _decorators(function: ast.FunctionDef) -> set[str]:
    return {node.id for node in function.decorator_list if isinstance(node, ast.Name)}


def candidates(path: str, source: str) -> list[Candidate]:
    """The functions and methods of the module ``source`` (at ``path`` in the kit) that could be a raytrace."""
    tree = ast.parse(source, path)
    module = _module_name(path)
    found = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and _takes_two(node, bound=False):
            found.append(Candidate(path, module, node.name, node.lineno, "function"))
        if not isinstance(node, ast.ClassDef):
            continue
        for member in node.body:
            if not isinstance(member, ast.FunctionDef):
                continue
            decorators = _decorators(member)
            kind = next((name for name in ("staticmethod", "classmethod") if name in decorators), "method")
            if _takes_two(member, bound=kind != "staticmethod"):
                found.append(Candidate(path, module, f"{node.name}.{member.name}", member.lineno, kind))
    return found


# The child: imports each candidate's module from the kit copy and calls it on the traversals. One JSON line a
# candidate goes to the report file (never stdout, which the candidates may print to) before and after its calls.
_PROBE = r"""
import functools, importlib, inspect, json, os, signal, sys

kit, report_path = sys.argv[1], sys.argv[2]
work = json.load(sys.stdin)
sys.path.insert(0, kit)
prepare_module, prepare_function = work["prepare"]
if os.path.isfile(os.path.join(kit, *prepare_module.split(".")) + ".py"):
    getattr(importlib.import_module(prepare_module), prepare_function)()


class OutOfTime(BaseException):
    pass


def expire(signum, frame):
    raise OutOfTime


signal.signal(signal.SIGALRM, expire)


def callable_of(module, qualname, kind):
    owner_name, _, name = qualname.rpartition(".")
    if not owner_name:
        return getattr(module, name)
    owner = getattr(module, owner_name)
    if name.startswith("__") and not name.endswith("__"):
        name = "_" + owner_name.lstrip("_") + name  # Python's name mangling of a private method
    if kind == "staticmethod":
        return inspect.getattr_static(owner, name).__func__
    if kind == "classmethod":
        return getattr(owner, name)
    try:
        instance = owner.__new__(owner)
    except BaseException:
        instance = None
    return functools.partial(inspect.getattr_static(owner, name), instance)


def cells(answer):
    return {(int(x), int(y)) for x, y in answer}


def works(function, traversals):
    for start, end, expected in traversals:
        signal.setitimer(signal.ITIMER_REAL, work["call_timeout"])
        try:
            if cells(function(tuple(start), tuple(end))) != {tuple(cell) for cell in expected}:
                return False
        except BaseException:
            return False
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    return True


with open(report_path, "a", encoding="utf-8") as report:
    for candidate in work["candidates"]:
        path, module_name, qualname, line, kind = candidate
        report.write(json.dumps({"started": candidate}) + "\n")
        report.flush()
        try:
            function = callable_of(importlib.import_module(module_name), qualname, kind)
        except BaseException as error:
            outcome = {"unimportable": f"{type(error).__name__}: {error}"[:300]}
        else:
            outcome = {"works": works(function, work["traversals"])}
        report.write(json.dumps({"done": candidate, **outcome}) + "\n")
        report.flush()
os._exit(0)
"""


def working_raytraces(files: Mapping[str, bytes], traversals: Sequence[tuple[Cell, Cell, Sequence[Cell]]]) -> list[str]:
    """Why the kit ``files`` (kit path -> content) ship a raytrace, as ``file:line: what``; [] when none.

    ``traversals`` are the specification's segments with their expected
    cells; a function passes when it returns those cells for every one.
    """
    sources = {path: content for path, content in files.items() if path.endswith(".py")}
    found = [c for path, content in sorted(sources.items()) for c in candidates(path, content.decode("utf-8"))]
    if not found:
        return []
    with tempfile.TemporaryDirectory(prefix="kit_probe_") as folder:
        kit = Path(folder) / "kit"
        for path, content in sources.items():
            (kit / path).parent.mkdir(parents=True, exist_ok=True)
            (kit / path).write_bytes(content)
        report = Path(folder) / "report.jsonl"
        report.touch()
        work = {
            "candidates": [list(candidate) for candidate in found],
            "traversals": [
                [list(start), list(end), [list(cell) for cell in cells]] for start, end, cells in traversals
            ],
            "call_timeout": CALL_TIMEOUT_S,
            "prepare": list(_PREPARE),
        }
        problem = _run_probe(kit, report, json.dumps(work))
        lines = [json.loads(line) for line in report.read_text(encoding="utf-8").splitlines() if line.strip()]
    return _problems(lines, problem)


def _run_probe(kit: Path, report: Path, work: str) -> str:
    """Run the child; "" when it finished, else what went wrong."""
    command = [sys.executable, "-I", "-c", _PROBE, str(kit), str(report)]
    child = subprocess.Popen(
        command,
        cwd=kit,
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: whatever a candidate started is stopped with it
    )
    try:
        _, errors = child.communicate(work, timeout=PROBE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)
        child.communicate()
        return f"did not finish in {PROBE_TIMEOUT_S:g} s"
    finally:
        try:
            os.killpg(child.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    if child.returncode != 0:
        return f"stopped with exit code {child.returncode}: {errors.strip()[-300:]}"
    return ""


def _named(entry: dict[str, object], key: str) -> Candidate | None:
    """The candidate the probe's report line ``entry`` names under ``key`` ("started", "done"); None if no such key."""
    if key not in entry:
        return None
    value = entry[key]
    if isinstance(value, list) and len(value) == len(Candidate._fields):
        path, module, qualname, line, kind = value
        if isinstance(line, int) and all(isinstance(text, str) for text in (path, module, qualname, kind)):
            return Candidate(path, module, qualname, line, kind)
    raise ValueError(f"the probe's report names no candidate under {key!r}: {value!r}")


def _problems(lines: list[dict[str, object]], problem: str) -> list[str]:
    leaks: list[str] = []
    done: set[Candidate] = set()
    for entry in lines:
        finished = _named(entry, "done")
        if finished is None:
            continue
        done.add(finished)
        path, qualname = finished.path, finished.qualname
        where = f"{path}:{finished.line}: {qualname}"
        if entry.get("works"):
            leaks.append(
                f"{where} returns the course's cells for every segment of the raytrace specification: it is a "
                "working raytrace, and the RAYTRACE=stub kit must not ship one (remove it, or move it out of the kit)"
            )
        elif "unimportable" in entry:
            leaks.append(
                f"{path}: cannot be imported to check {qualname} for a working raytrace: {entry['unimportable']}"
            )
    if problem:
        named = (_named(entry, "started") for entry in lines)
        started = [candidate for candidate in named if candidate is not None and candidate not in done]
        last = f" while calling {started[-1].path}:{started[-1].line}: {started[-1].qualname}" if started else ""
        leaks.append(f"the check for a working raytrace {problem}{last}; the kit cannot be shown to ship none")
    return leaks
