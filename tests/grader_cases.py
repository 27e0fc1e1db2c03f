"""Small cases and submissions for the grader's tests, built in a test's tmp_path."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

from conftest import REFERENCE, make_record
from mapkit.core.case import MapParams, load_case
from mapkit.core.course_log import ScanRecord, write_log
from mapkit.core.expected import write_expected
from mapkit.grader.sandbox.run import Limits
from mapkit.grader.sandbox_check.check import leftover_processes
from mapkit.reference.outputs import compute_expected

GOLDEN = Path(__file__).resolve().parent / "submissions"
# A 60x60 map of 5 cm cells keeps a case to a few milliseconds of work.
SMALL_PARAMS = MapParams("odom", 0.05, 60, 60, -1.5, -1.5, 0.0, 2)
# Small limits keep the hostile submissions fast. The wall limit leaves room
# for a loaded machine: a CPU hog must meet its CPU limit first, and a memory
# bomb its memory limit, however slowly the other tests let them run.
TEST_LIMITS = Limits(cpu_s=1.5, wall_s=12.0, as_bytes=768 * 2**20)


def small_records(count: int = 4, shift: float = 0.0) -> list[ScanRecord]:
    """A robot turning on the spot near the middle, seeing walls at about a metre."""
    return [
        make_record(
            position=(0.1 * index + shift, -0.05 * index),
            yaw=0.4 * index,
            ranges=[1.0 + 0.1 * index, 0.7, math.inf, 1.2, 0.9 - 0.05 * index, 5.0],
            angle_increment=math.pi / 3,
            line=index + 1,
        )
        for index in range(count)
    ]


def write_case(directory: Path, records: list[ScanRecord], params: MapParams = SMALL_PARAMS) -> Path:
    """A case directory as ``testcases/`` holds them, with its expected outputs."""
    directory.mkdir(parents=True, exist_ok=True)
    write_log(directory / "case.txt", records)
    (directory / "case.json").write_text(json.dumps(params._asdict()), encoding="utf-8")
    (directory / "description.txt").write_text(f"{len(records)} scans for the grader's tests\n", encoding="utf-8")
    write_expected(directory / "expected", compute_expected(load_case(directory)))
    return directory


def write_suite(root: Path, public: int = 1, hidden: int = 1) -> Path:
    """A ``testcases/`` folder with ``public`` public and ``hidden`` hidden small cases."""
    for index in range(public):
        write_case(root / "public" / f"public_{index + 1}", small_records(3 + index, shift=0.05 * index))
    for index in range(hidden):
        write_case(root / "hidden" / f"hidden_{index + 1}", small_records(4, shift=-0.1 - 0.05 * index))
    return root


def reference_variant(directory: Path, name: str, replacements: dict[str, str]) -> Path:
    """A copy of the reference solution with some of its lines changed."""
    text = REFERENCE.read_text(encoding="utf-8")
    for old, new in replacements.items():
        assert old in text, f"the reference no longer holds {old!r}"
        text = text.replace(old, new)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    path.write_text(text, encoding="utf-8")
    return path


def wait_until_the_run_left_nothing(isolation: dict[str, object] | None, seconds: float = 5.0) -> list[int]:
    """The run's processes (in its PID namespace, or of its own uid) still alive after ``seconds``, if any.

    Only this run's: another grader on the same machine does not count.
    """
    deadline = time.monotonic() + seconds
    while (alive := leftover_processes(isolation or {}, [])) and time.monotonic() < deadline:
        time.sleep(0.05)
    return alive
