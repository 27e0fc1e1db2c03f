"""The wire format between the sandboxed child and the grader."""

from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
import time

import numpy as np
import pytest

from mapkit.core.expected import Expected
from mapkit.core.protocol import Collector
from mapkit.core.run_facts import (
    MAX_HEADER_BYTES,
    ChannelError,
    DoneFrame,
    FailFrame,
    FrameReader,
    HelloFrame,
    PhaseFrame,
    ScanFrame,
    encode_done,
    encode_fail,
    encode_hello,
    encode_phase,
    encode_scan,
)
from mapkit.core.verdict import Verdict
from mapkit.grader.judge.scoring import ScanChecker, score_maps
from mapkit.grader.sandbox.limits import Limits
from mapkit.grader.sandbox.monitor import Monitor, RunStatus


def a_run() -> bytes:
    cells = np.full((2, 3), -1, np.int8)
    cells[1, 2] = -2
    update = {"x": 2, "y": 1, "width": 1, "height": 1, "length": 1, "differing": 0, "first": None}
    return b"".join(
        (
            encode_hello("n0", 2, "/tmp/submission", 0.1, {"user": "uid 7"}),
            encode_phase("creating Mapping(...)"),
            encode_scan(0, cells, False, np.array([5]), np.array([-2], np.int8), update),
            encode_scan(1, cells, True, np.empty(0), np.empty(0, np.int8), {"error": "no update"}),
            encode_done("n0", 2, 0.5, 0.1, cells),
        )
    )


def test_frames_survive_a_stream_cut_anywhere() -> None:
    stream = a_run()
    reader = FrameReader(max_cells=100)
    frames = []
    for position in range(len(stream)):
        frames += reader.feed(stream[position : position + 1])
    kinds = [type(frame) for frame in frames]
    assert kinds == [HelloFrame, PhaseFrame, ScanFrame, ScanFrame, DoneFrame]
    assert not reader.pending
    scan, full = frames[2], frames[3]
    assert (scan.update.length, scan.update.differing, scan.update.first) == (1, 0, None)
    assert full.full is not None and full.update.error == "no update"
    assert frames[4].inflated.tolist() == [[-1, -1, -1], [-1, -1, -2]]


def test_fail_frame_keeps_the_traceback() -> None:
    [frame] = FrameReader(10).feed(encode_fail("error", "update_map on scan 3", "Traceback ...\nValueError"))
    assert frame == FailFrame("error", "update_map on scan 3", "Traceback ...\nValueError")


# A 2x2 map's scan frame whose update covers its bottom row; the test adds the data's facts.
UPDATE = b'{"t":"scan","i":0,"shape":[2,2],"full":false,"changed":0,"update":{"x":0,"y":0,"width":2,"height":1,'


@pytest.mark.parametrize(
    ("line", "problem"),
    [
        (b"not json\n", "not JSON"),
        (b'{"t":"done","nonce":"n","scans":1,"update_s":NaN,"inflate_s":0,"inflated":{"error":"x"}}\n', "NaN"),
        (b'{"t":"pickle"}\n', "no known type"),
        (b'{"t":"fail","kind":"error","phase":"p","details":"d","extra":1}\n', "unknown key"),
        (b'{"t":"fail","kind":"root","phase":"p","details":"d"}\n', "unknown kind"),
        (b'{"t":"scan","i":0,"shape":[1000,1000],"full":true,"changed":0,"update":{"error":""}}\n', "larger"),
        (b'{"t":"scan","i":true,"shape":[1,1],"full":false,"changed":0,"update":{"error":""}}\n', "'i'"),
        (b'{"t":"scan","i":0,"shape":[2,2],"full":false,"changed":9,"update":{"error":""}}\n', "'changed'"),
        (UPDATE + b'"length":2,"differing":null,"first":null}}\n', "could be compared with the map but was not"),
        (UPDATE.replace(b'"x":0', b'"x":1') + b'"length":2,"differing":0,"first":null}}\n', "outside the map"),
        (UPDATE + b'"length":2,"differing":0,"first":[0,1]}}\n', "no value differs"),
        (UPDATE + b'"length":2,"differing":1,"first":[2,1]}}\n', "not an offset into the data"),
        (UPDATE + b'"length":2,"differing":3,"first":[0,1]}}\n', "'differing'"),
        (UPDATE + b'"length":3,"differing":null,"first":[0,1]}}\n', "not compared"),
    ],
)
def test_reader_refuses_malformed_frames(line: bytes, problem: str) -> None:
    with pytest.raises(ChannelError, match=problem):
        FrameReader(max_cells=100).feed(line)


def test_reader_refuses_a_header_without_end() -> None:
    with pytest.raises(ChannelError, match="longer than"):
        FrameReader(max_cells=100).feed(b"{" + b" " * (MAX_HEADER_BYTES + 1))


def test_reader_reports_a_frame_cut_short() -> None:
    reader = FrameReader(max_cells=100)
    reader.feed(a_run()[:-3])
    assert reader.pending


# --- a hostile child: whatever it writes, the reader raises ChannelError and nothing else ---------------------------

HELLO = b'{"t":"hello","nonce":"n0","scans":2,"workdir":"/w","cpu_start_s":0.1,"isolation":'


def test_header_nested_30000_deep_is_a_channel_error() -> None:
    with pytest.raises(ChannelError, match="nested more than 8 levels"):
        FrameReader(max_cells=100).feed(b"[" * 30000 + b"\n")


def test_header_nested_30000_deep_inside_hello_is_a_channel_error() -> None:
    with pytest.raises(ChannelError, match="nested more than 8 levels"):
        FrameReader(max_cells=100).feed(HELLO + b"[" * 30000 + b"]" * 30000 + b"}\n")


def test_header_nested_8_deep_is_read_and_9_deep_is_not() -> None:
    seven = b'{"a":' * 6 + b"[1]" + b"}" * 6  # 7 levels inside the header's own object
    [hello] = FrameReader(max_cells=100).feed(HELLO + seven + b"}\n")
    assert isinstance(hello, HelloFrame)
    with pytest.raises(ChannelError, match="nested more than 8 levels"):
        FrameReader(max_cells=100).feed(HELLO + b'{"a":' + seven + b"}}\n")


def test_brackets_and_escaped_quotes_inside_a_string_are_no_nesting() -> None:
    details = 'x\\"' + "[" * 10000 + '\\\\" {'
    [frame] = FrameReader(max_cells=100).feed(encode_fail("error", "update_map on scan 0", details))
    assert frame.details == details


def test_integer_of_5000_digits_is_a_channel_error() -> None:
    line = b'{"t":"scan","i":' + b"9" * 5000 + b',"shape":[1,1],"full":true,"changed":0,"update":{"error":""}}\n'
    with pytest.raises(ChannelError, match="more than 20 digits"):
        FrameReader(max_cells=100).feed(line)


@pytest.mark.parametrize("number", [b"1e999", b"-1e999", b"1" + b"0" * 400 + b".0", b"NaN", b"Infinity", b"-Infinity"])
def test_number_that_is_not_a_finite_float_is_a_channel_error(number: bytes) -> None:
    line = b'{"t":"done","nonce":"n","scans":1,"update_s":' + number + b',"inflate_s":0,"inflated":{"error":"x"}}\n'
    with pytest.raises(ChannelError, match=r"not a finite float|not allowed"):
        FrameReader(max_cells=100).feed(line)


@pytest.mark.parametrize(
    "line",
    [
        b'{"t":"scan","i":0,"shape":[0,1000000000000000],"full":true,"changed":0,"update":{"error":""}}\n',
        b'{"t":"scan","i":0,"shape":[1000000000000000,0],"full":false,"changed":0,"update":{"error":""}}\n',
        b'{"t":"scan","i":0,"shape":[0,101],"full":true,"changed":0,"update":{"error":""}}\n',
        b'{"t":"done","nonce":"n","scans":1,"update_s":0,"inflate_s":0,"inflated":{"shape":[0,1000000000000000]}}\n',
    ],
)
def test_shape_with_a_side_beyond_max_cells_is_a_channel_error_even_with_no_cell(line: bytes) -> None:
    with pytest.raises(ChannelError, match="larger than the grader accepts"):
        FrameReader(max_cells=100).feed(line)


def test_a_refused_value_is_quoted_on_one_short_line() -> None:
    line = b'{"t":"scan","i":"' + b"\\n" * 5000 + b'","shape":[1,1],"full":true,"changed":0,"update":{"error":""}}\n'
    with pytest.raises(ChannelError) as refused:
        FrameReader(max_cells=100).feed(line + b"\x00")
    assert "\n" not in str(refused.value) and len(str(refused.value)) < 200


def frames_of(stream: bytes) -> list[tuple[dict, bytes]]:
    """The (header, payload) of every frame of a stream the encoders wrote."""
    reader, frames, start = FrameReader(max_cells=100), [], 0
    for end in range(1, len(stream) + 1):
        if reader.feed(stream[end - 1 : end]):
            line, _, payload = stream[start:end].partition(b"\n")
            frames.append((json.loads(line), payload))
            start = end
    return frames


ODD_VALUES: list[object] = [
    None, True, False, 0, -1, 1, 6, 2**31, 2**62 + 1, 10**19, 0.5, -0.0, 1e308, math.inf, math.nan, "", "x", "scan",
    [], [0], [1, 1], [2, 3], [0, 10**15], [-1, 2], [1, True], [[1]], {}, {"error": "e"}, {"shape": [2, 3]},
    {"x": 0, "y": 0, "width": 1, "height": 1, "length": 1, "differing": 1, "first": [0, 5]}, {"x": "0", "length": 0},
]  # fmt: skip
ODD_BYTES = [b"[" * 40, b"{" * 12, b"]", b"}", b"9" * 30, b"1e999", b"-", b'"', b"\\", b"\\u", b"\n", b"\x00",
             b"\xff", b"null", b",", b":", b"[0,1000000000000000]", b"-0", b"1.5e", b"\n\n"]  # fmt: skip


def mutate_header(header: dict, rng: random.Random) -> dict:
    header = json.loads(json.dumps(header))
    target = header
    while isinstance(target.get(key := rng.choice(sorted(target))), dict) and target[key] and rng.random() < 0.6:
        target = target[key]
    choice = rng.random()
    if choice < 0.15:
        del target[key]
    elif choice < 0.25:
        target[rng.choice(["extra", "t", "error", "shape", "length", "differing", "first"])] = rng.choice(ODD_VALUES)
    else:
        target[key] = rng.choice(ODD_VALUES)
    return header


def mutate_bytes(stream: bytes, rng: random.Random) -> bytes:
    data = bytearray(stream)
    for _ in range(rng.randint(1, 4)):
        at, choice = rng.randrange(len(data) + 1), rng.random()
        if choice < 0.3 and data:
            data[min(at, len(data) - 1)] = rng.randrange(256)
        elif choice < 0.6:
            data[at:at] = rng.choice(ODD_BYTES)
        elif choice < 0.8:
            del data[at : at + rng.randint(1, 8)]
        else:
            data[at : at + rng.randint(0, 8)] = rng.randbytes(rng.randint(0, 8))
    return bytes(data)


def fuzzed_stream(frames: list[tuple[dict, bytes]], rng: random.Random) -> bytes:
    """The run with one of its headers changed, one payload cut, or a few bytes anywhere changed."""
    frames = list(frames)
    at, choice = rng.randrange(len(frames)), rng.random()
    header, payload = frames[at]
    if choice < 0.5:
        frames[at] = mutate_header(header, rng), payload
    elif choice < 0.6:
        frames[at] = header, payload[: rng.randrange(len(payload) + 1)] + rng.randbytes(rng.randint(0, 6))
    stream = b"".join(json.dumps(h, separators=(",", ":")).encode("ascii") + b"\n" + p for h, p in frames)
    return mutate_bytes(stream, rng) if choice >= 0.6 else stream


def test_fuzzed_streams_raise_nothing_but_channel_errors_from_a_check() -> None:
    """Mutated runs go through all the monitor does with a frame (reader, collector, checker) and are scored."""
    rng = random.Random(2410)
    frames = frames_of(a_run())
    cells = np.full((2, 3), -1, np.int8)
    expected = Expected(cells, cells, cells, [(2, 1, 2, 1), None])
    refused = scored = 0
    for trial in range(1500):
        stream = fuzzed_stream(frames, rng)
        reader = FrameReader(max_cells=rng.choice([0, 6, 6, 100]))
        checker = ScanChecker((2, 3))
        collector = Collector("n0", 2, checker.add)
        cuts = sorted(rng.sample(range(len(stream) + 1), min(3, len(stream) + 1)))
        try:
            for start, end in zip([0, *cuts], [*cuts, len(stream)], strict=True):
                for frame in reader.feed(stream[start:end]):
                    collector.take(frame)
        except ChannelError as error:
            refused += 1
            # A cause means a check let the frame through and the reader's last resort caught it: a gap to close.
            assert error.__cause__ is None, f"trial {trial}: {stream!r} got past the checks: {error.__cause__!r}"
            assert "\n" not in str(error), f"trial {trial}: a reason of several lines: {error}"
            continue
        if collector.done is not None:
            done = collector.done
            score_maps(
                expected, checker.cells, done.inflated, checker.summary(expected.touched_bounds), done.inflated_error
            )
            scored += 1
    assert refused > 500 and scored > 50  # the mutations reach the checks, and some runs the scoring


@pytest.mark.parametrize(
    ("hostile", "reason"),
    [
        (b"[" * 30000 + b"\n", "nested more than 8 levels"),
        (encode_hello("n0", 2, "/w", 0.1, {}) + b'{"t":"phase","phase":"x","n":' + b"9" * 5000 + b"}\n", "20 digits"),
    ],
)
def test_a_hostile_report_is_the_submissions_rte_on_one_line(hostile: bytes, reason: str) -> None:
    """A child writes the bytes to its channel; the monitor ends the run as a corrupted report, never a JE."""
    read_end, write_end = os.pipe()
    script = "import os, sys; os.write(int(sys.argv[1]), bytes.fromhex(sys.argv[2]))"
    process = subprocess.Popen(
        [sys.executable, "-c", script, str(write_end), hostile.hex()],
        pass_fds=(write_end,),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    os.close(write_end)
    try:
        watch = Monitor(process, read_end, Collector("n0", 2, lambda frame: None), Limits(), 100, process.kill)
        watch.loop(time.monotonic() + 30.0, None)
        watch.reap()
        run = watch.conclude(10.0, 30.0, 0.1)
    finally:
        os.close(read_end)
        assert process.stdout is not None
        process.stdout.close()
    assert run.status is RunStatus.BAD_REPORT and reason in run.details and "\n" not in run.details
    from mapkit.grader.judge.run_failure import (
        failure_verdict,  # here: the sandbox modules it imports are not needed above
    )

    verdict, message = failure_verdict(run, Limits(), [1, 2], "alice")
    assert verdict is Verdict.RTE and reason in message and "\n" not in message
