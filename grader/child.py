"""What runs inside the sandbox: load the submission, run one case, report raw facts.

The grader starts this module as a fresh interpreter (``python -I``), in
its jail (``grader.jail``) or as the run's user, often ahead of its run.
It imports what a submission may use, then waits for its settings, one
JSON object on stdin that carries the submission's files and the case's
log and map (never a path to the case: the jail holds none). Before any
of the submission's code exists in the process, it writes the files into
its directory, sets its limits and drops to the run's user
(``grader.child_limits``); then it sends ``hello`` on the private
channel, imports the submission and runs the case with the kit's runner.

After every scan it sends the cells that changed since the previous scan
and the update the scan returned, converted to int8 (so 254 and -2 are one
byte, as ROS would send them); at the end, the inflated map. It never
scores anything and never sees an expected output: a submission that takes
over the process can only report a map it could have built itself.
"""

from __future__ import annotations

import array
import base64
import importlib
import json
import os
import sys
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from mapping_assignment.case import Case, MapParams
from mapping_assignment.course_log import parse_log_text
from mapping_assignment.grid_map import GridMap
from mapping_assignment.runner import new_grid_map, run_case
from mapping_assignment.submission import SubmissionError, load_submission, make_mapping, student_traceback

from .channel import encode_done, encode_fail, encode_hello, encode_phase, encode_scan
from .child_limits import IsolationError, drop_privileges, move_fd_out_of_the_way, set_limits
from .config import PRELOADED_MODULES

__all__ = ["ScanReporter", "WrongMapError", "main", "read_update"]

# Bound now, before a submission could replace GridMap.cells with its own.
_cells_of = GridMap.cells
_LARGEST_FIELD = 2**62
# The settings carry the submission's files and the case's log: a 2000-scan log is about 3 MB.
MAX_SETTINGS_BYTES = 64 * 1024**2


class WrongMapError(Exception):
    """``update_map`` returned something that is not the map."""


def _describe(value: Any) -> str:
    return "None" if value is None else f"a {type(value).__name__}"


def _whole_number(update: Any, name: str) -> int:
    value = getattr(update, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"update.{name} is {_describe(value)} ({value!r:.40}), it must be a whole number")
    value = int(value)
    if abs(value) > _LARGEST_FIELD:
        raise ValueError(f"update.{name} = {value} is far outside any map")
    return value


def _data_bytes(data: Any, max_cells: int) -> bytes:
    """``update.data`` as int8 bytes (values taken modulo 256, as a ROS int8[] would)."""
    if isinstance(data, np.ndarray):
        if data.size == 0:
            return b""
        if data.ndim != 1 or data.dtype.kind not in "iub":
            raise TypeError(f"update.data is a {data.ndim}-d array of {data.dtype}, it must be a flat list of integers")
        if data.size > max_cells:
            raise ValueError(f"update.data holds {data.size} values, more than the map's {max_cells} cells")
        return (data.astype(np.int64) & 0xFF).astype(np.uint8).tobytes()
    if isinstance(data, bytes | bytearray):
        if len(data) > max_cells:
            raise ValueError(f"update.data holds {len(data)} values, more than the map's {max_cells} cells")
        return bytes(data)
    if not isinstance(data, list | tuple):
        raise TypeError(f"update.data is {_describe(data)}, it must be a list of integers")
    if len(data) > max_cells:
        raise ValueError(f"update.data holds {len(data)} values, more than the map's {max_cells} cells")
    # The fast path: numpy int8/uint8 scalars (what grid_map[x, y] gives) are
    # one-byte buffers, as ROS would serialise them; anything wider or not a
    # buffer makes the length differ or raises, and takes the checked paths.
    try:
        joined = b"".join(data)
        if len(joined) == len(data):
            return joined
    except TypeError:
        pass
    try:
        return array.array("b", data).tobytes()  # Python ints in -128..127
    except (OverflowError, TypeError):
        pass
    for position, value in enumerate(data):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise TypeError(f"update.data[{position}] is {_describe(value)} ({value!r:.40}), not an integer")
    try:
        values = np.array([int(value) for value in data], dtype=np.int64)
    except OverflowError:
        raise ValueError("update.data holds an integer too large for any cell") from None
    return (values & 0xFF).astype(np.uint8).tobytes()


def read_update(update: Any, max_cells: int) -> tuple[dict[str, Any], bytes]:
    """The rectangle and data of ``update``, or ``{"error": why}``.

    >>> from mapping_assignment.local.map_msgs import OccupancyGridUpdate
    >>> read_update(OccupancyGridUpdate(x=1, y=2, width=1, height=2, data=[254, -1]), 10)
    ({'x': 1, 'y': 2, 'width': 1, 'height': 2}, b'\\xfe\\xff')
    >>> read_update(None, 10)[0]
    {'error': 'update_map returned None as the update; return an OccupancyGridUpdate'}
    """
    if update is None:
        return {"error": "update_map returned None as the update; return an OccupancyGridUpdate"}, b""
    try:
        fields = {name: _whole_number(update, name) for name in ("x", "y", "width", "height")}
        return fields, _data_bytes(update.data, max_cells)
    except MemoryError:
        raise
    except Exception as error:
        text = str(error) if isinstance(error, TypeError | ValueError) else f"{type(error).__name__}: {error}"
        return {"error": f"the update cannot be read: {text}"}, b""


class ScanReporter:
    """The runner's ``on_scan``: sends what each scan changed and the update it returned."""

    def __init__(self, channel: int, first_cells: np.ndarray) -> None:
        self.channel = channel
        self.previous = first_cells
        self.case_shape = first_cells.shape
        self.phase = "importing the submission"

    def __call__(self, index: int, grid_map: Any, update: Any) -> None:
        if not isinstance(grid_map, GridMap):
            raise WrongMapError(
                f"update_map must return (grid_map, update) with the GridMap it was given first; "
                f"on scan {index} it returned {_describe(grid_map)}"
            )
        cells = _cells_of(grid_map)
        # A smaller map is reported (and scored WA); one that does not fit in the case's is the submission's error.
        if cells.ndim != 2 or cells.shape[0] > self.case_shape[0] or cells.shape[1] > self.case_shape[1]:
            raise WrongMapError(
                f"update_map returned a map of shape {cells.shape} on scan {index}; "
                f"the case's map is {self.case_shape[1]}x{self.case_shape[0]} cells"
            )
        full = cells.shape != self.previous.shape
        if full:
            changed = values = np.empty(0, dtype=np.int8)
        else:
            changed = np.flatnonzero(cells != self.previous)
            values = cells.ravel()[changed]
        fields, data = read_update(update, cells.size)
        send(self.channel, encode_scan(index, cells, full, changed, values, fields, data))
        self.previous = cells
        self.phase = f"update_map on scan {index + 1}"


def send(channel: int, frame: bytes) -> None:
    view = memoryview(frame)
    while view:
        view = view[os.write(channel, view) :]


def _write_files(settings: dict[str, Any]) -> Path:
    """The submission's files in its own directory (made now in the jail's /tmp, or given on the host)."""
    workdir = Path(settings["workdir"])
    workdir.mkdir(mode=0o700, exist_ok=True)
    for name, encoded in settings["files"]:
        if "/" in name or name in ("", ".", ".."):
            raise ValueError(f"not a file name: {name!r}")
        descriptor = os.open(workdir / name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        with os.fdopen(descriptor, "wb") as stream:
            stream.write(base64.b64decode(encoded))
    return workdir


def _case(settings: dict[str, Any]) -> Case:
    case = settings["case"]
    params = MapParams(**case["params"])
    return Case(case["name"], Path(case["source"]), params, parse_log_text(case["log"], case["source"]), "")


def _isolate(settings: dict[str, Any]) -> tuple[Path, dict[str, Any]]:
    """Drop to the run's user, write the files as it, set the limits; what held, for the hello."""
    uid, gid = settings["uid"], settings["gid"]
    if uid is not None:
        if os.path.isdir(settings["workdir"]):
            os.chown(settings["workdir"], uid, gid)  # the host directory the grader made for this run
        drop_privileges(uid, gid)
    workdir = _write_files(settings)
    os.chdir(workdir)
    os.environ.update(HOME=str(workdir), TMPDIR=str(workdir))
    limits = (settings["cpu_s"], settings["as_bytes"], settings["fsize_bytes"], settings["nproc"], settings["nofile"])
    limits_set = set_limits(*limits, shared_user=settings["shared_user"])
    return workdir, {"uid": os.getuid(), "limits": limits_set}


def _cpu_seconds() -> float:
    times = os.times()
    return round(times.user + times.system, 3)


def _preload() -> None:
    for name in PRELOADED_MODULES:
        try:
            importlib.import_module(name)
        except ImportError:
            pass


def _run(settings: dict[str, Any], channel: int) -> int:
    case = _case(settings)
    workdir, isolation = _isolate(settings)
    start = _cpu_seconds()
    send(channel, encode_hello(settings["nonce"], len(case.records), str(workdir), start, isolation))
    memory_frame = encode_fail("memory", "running the submission", "MemoryError")
    path = workdir / settings["submission"]
    reporter = ScanReporter(channel, new_grid_map(case.params).cells())
    sys.path.insert(0, str(workdir))
    try:
        module = load_submission(path)
        reporter.phase = "creating Mapping(...)"
        send(channel, encode_phase(reporter.phase))
        mapping = make_mapping(module, case.params.radius)
        reporter.phase = "update_map on scan 0"
        send(channel, encode_phase(reporter.phase))
        result = run_case(mapping, case, path, on_scan=reporter)
        reporter.phase = "reading the maps"
        if isinstance(result.inflated, GridMap):
            inflated, error = _cells_of(result.inflated), ""
        else:
            inflated, error = None, f"inflate_map returned {_describe(result.inflated)}; it must return the GridMap"
        frame = encode_done(
            settings["nonce"], result.scans, result.update_seconds, result.inflate_seconds, inflated, error
        )
    except MemoryError:
        send(channel, memory_frame)
        return 0
    except SubmissionError as error:
        kind = "memory" if isinstance(error.__context__, MemoryError) else "error"
        frame = encode_fail(kind, error.phase, error.details)
    except WrongMapError as error:
        frame = encode_fail("error", reporter.phase, str(error))
    except SystemExit as error:
        details = f"the submission called sys.exit({error.code!r}) or exit()\n{student_traceback(error, path)}"
        frame = encode_fail("exit", reporter.phase, details)
    except BaseException as error:
        frame = encode_fail("error", reporter.phase, student_traceback(error, path))
    send(channel, frame)
    return 0


def main() -> int:
    """Entry point of the sandboxed child (settings as JSON on stdin)."""
    _preload()  # before the settings: a child started ahead of its run does this while the run before it goes on
    settings = json.loads(sys.stdin.buffer.read(MAX_SETTINGS_BYTES))
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.close(null)
    channel = move_fd_out_of_the_way(settings["channel_fd"], settings["nofile"])
    try:
        return _run(settings, channel)
    except MemoryError:
        send(channel, encode_fail("memory", "starting the sandbox", "MemoryError"))
    except (IsolationError, OSError, ValueError, KeyError, TypeError) as error:
        send(channel, encode_fail("sandbox", "starting the sandbox", f"{type(error).__name__}: {error}"))
    except BaseException:
        send(channel, encode_fail("sandbox", "starting the sandbox", traceback.format_exc()))
    return 0
