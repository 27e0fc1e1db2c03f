"""scripts.bag2txt: bags to course logs, its errors, and parity with the course's own logs."""

from __future__ import annotations

import math
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Ros1Writer

from mapkit.core.course_log import ScanRecord, format_record, parse_log, write_log
from mapping_assignment.bag_errors import BagError, BagProblem
from scripts.bag2txt import bag_to_records, main, pair_recording, read_recording
from scripts.bag_writer import STORAGES, Storage, write_bag
from scripts.recording import OdomSample, Recording, ScanSample

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "dd2410"
STAGES = (1, 2, 3, 4)
START_NS = 5_250_000_000


def small_recording(scan_delay_ns: int = 2_000_000) -> Recording:
    """One second: odometry at 30 Hz, scans at 10 Hz ``scan_delay_ns`` after an odometry message."""
    odometry = [
        OdomSample(
            i,
            START_NS + i * 33_000_000,
            "odom",
            "base_footprint",
            (0.01 * i, 0.5, 0.0),
            (0.0, 0.0, math.sin(0.01 * i), math.cos(0.01 * i)),
        )
        for i in range(30)
    ]
    ranges = np.array([0.5, np.inf, 1.25, np.nan, 3.0], dtype=np.float32)
    scans = [
        ScanSample(
            i,
            START_NS + i * 99_000_000 + scan_delay_ns,
            "base_scan",
            0.0,
            6.28,
            1.57,
            0.0,
            0.0,
            0.12,
            3.5,
            ranges,
            np.full(5, 7.0, dtype=np.float32),
        )
        for i in range(10)
    ]
    return Recording(odometry, scans)


@pytest.fixture(scope="module")
def good_bags(tmp_path_factory: pytest.TempPathFactory) -> dict[Storage, Path]:
    folder = tmp_path_factory.mktemp("good")
    bags: dict[Storage, Path] = {
        "rosbag1": folder / "run.bag",
        "sqlite3": folder / "run_sqlite3",
        "mcap": folder / "run_mcap",
    }
    for storage, path in bags.items():
        write_bag(path, small_recording(), storage)
    return bags


class BadBag(NamedTuple):
    path: Path
    topics: dict[str, str]  # read_recording's odom_topic / scan_topic
    problem: BagProblem
    fragments: tuple[str, ...]  # each is in the message


def _nonexistent(folder: Path, good: dict[Storage, Path]) -> BadBag:
    return BadBag(folder / "nope.bag", {}, BagProblem.NOT_FOUND, ("nope.bag: no such file or folder",))


def _text_file(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "notes.bag"
    path.write_text("not a bag\n")
    return BadBag(path, {}, BagProblem.NOT_A_BAG, ("notes.bag: is not a bag", "#ROSBAG V2.0", "metadata.yaml"))


def _plain_folder(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "photos"
    path.mkdir()
    return BadBag(path, {}, BagProblem.NOT_A_BAG, ("is a folder without metadata.yaml",))


def _ros1_without_suffix(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "run.dat"
    shutil.copy(good["rosbag1"], path)
    return BadBag(path, {}, BagProblem.BAD_NAME, ("run.dat: is a ROS 1 bag without the .bag suffix",))


def _ros2_named_bag(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "run.bag"
    shutil.copytree(good["sqlite3"], path)
    return BadBag(path, {}, BagProblem.BAD_NAME, ("ROS 2 bag folder named like a ROS 1 bag",))


def _missing_topic(folder: Path, good: dict[Storage, Path]) -> BadBag:
    fragments = (
        "has no topic /laser",
        "/odom (nav_msgs/msg/Odometry), /scan (sensor_msgs/msg/LaserScan), /tf (tf2_msgs/msg/TFMessage)",
        "choose one with --scan-topic",
    )
    return BadBag(good["mcap"], {"scan_topic": "/laser"}, BagProblem.MISSING_TOPIC, fragments)


def _scan_topic_holds_odometry(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "swapped.bag"
    write_bag(path, small_recording(), "rosbag1", odom_topic="/scan", scan_topic="/laser")
    fragments = (
        "topic /scan holds nav_msgs/msg/Odometry messages, expected sensor_msgs/msg/LaserScan",
        "/laser holds sensor_msgs/msg/LaserScan",
        "--scan-topic",
    )
    return BadBag(path, {"odom_topic": "/scan"}, BagProblem.WRONG_TYPE, fragments)


def _odom_topic_holds_scans(folder: Path, good: dict[Storage, Path]) -> BadBag:
    fragments = ("topic /scan holds sensor_msgs/msg/LaserScan messages, expected nav_msgs/msg/Odometry", "--odom-topic")
    return BadBag(good["sqlite3"], {"odom_topic": "/scan"}, BagProblem.WRONG_TYPE, fragments)


def _no_topics(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "blank.bag"
    with Ros1Writer(path):
        pass
    return BadBag(path, {}, BagProblem.EMPTY, ("holds no topics at all (an empty bag)",))


def _topics_without_messages(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "silent_mcap"
    write_bag(path, Recording([], []), "mcap")
    return BadBag(path, {}, BagProblem.EMPTY, ("topics /odom and /scan hold no messages",))


def _no_scan_pairs(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "late.bag"
    write_bag(path, small_recording(scan_delay_ns=15_000_000), "rosbag1")
    fragments = ("none of the 10 scans on /scan", "has an odometry message on /odom", "within 10 ms")
    return BadBag(path, {}, BagProblem.NO_PAIRS, fragments)


def _ros1_cut_in_half(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "cut.bag"
    data = good["rosbag1"].read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return BadBag(path, {}, BagProblem.CORRUPT, ("cut.bag: cannot be read, truncated or corrupt",))


def _sqlite3_overwritten(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "broken_sqlite3"
    shutil.copytree(good["sqlite3"], path)
    database = path / "run_sqlite3.db3"  # the storage file keeps the name it was written under
    data = bytearray(database.read_bytes())
    data[100:4000] = b"\xa5" * 3900  # the schema page
    database.write_bytes(bytes(data))
    return BadBag(path, {}, BagProblem.CORRUPT, ("truncated or corrupt", "malformed"))


def _mcap_cut(folder: Path, good: dict[Storage, Path]) -> BadBag:
    path = folder / "cut_mcap"
    shutil.copytree(good["mcap"], path)
    storage = path / "run_mcap.mcap"
    storage.write_bytes(storage.read_bytes()[:1000])
    return BadBag(path, {}, BagProblem.CORRUPT, ("cut_mcap: cannot be read, truncated or corrupt",))


BAD_BAGS: dict[str, Callable[[Path, dict[Storage, Path]], BadBag]] = {
    "nonexistent": _nonexistent,
    "text-file": _text_file,
    "plain-folder": _plain_folder,
    "ros1-without-suffix": _ros1_without_suffix,
    "ros2-named-bag": _ros2_named_bag,
    "missing-topic": _missing_topic,
    "scan-topic-holds-odometry": _scan_topic_holds_odometry,
    "odom-topic-holds-scans": _odom_topic_holds_scans,
    "no-topics": _no_topics,
    "topics-without-messages": _topics_without_messages,
    "no-scan-pairs": _no_scan_pairs,
    "ros1-cut-in-half": _ros1_cut_in_half,
    "sqlite3-overwritten": _sqlite3_overwritten,
    "mcap-cut": _mcap_cut,
}


@pytest.mark.parametrize("case", BAD_BAGS)
def test_bad_bag_raises_bag_error_saying_what(case: str, tmp_path: Path, good_bags: dict[Storage, Path]) -> None:
    bad = BAD_BAGS[case](tmp_path, good_bags)
    with pytest.raises(BagError) as caught:
        bag_to_records(bad.path, **bad.topics)
    assert caught.value.problem is bad.problem
    for fragment in bad.fragments:
        assert fragment in str(caught.value)


@pytest.mark.parametrize("old_output", [False, True], ids=["no-output", "old-output"])
@pytest.mark.parametrize("case", BAD_BAGS)
def test_cli_bad_bag_exits_2_with_one_line_and_no_output(
    case: str, old_output: bool, tmp_path: Path, good_bags: dict[Storage, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    bad = BAD_BAGS[case](tmp_path, good_bags)
    output = tmp_path / "out" / "case.txt"
    output.parent.mkdir()
    if old_output:
        output.write_text("old log\n")
    options = [f"--{name.replace('_', '-')}={topic}" for name, topic in bad.topics.items()]
    assert main([str(bad.path), "-o", str(output), *options]) == 2
    captured = capsys.readouterr()
    (line,) = captured.err.splitlines()
    assert line.startswith("error: ") and bad.fragments[0] in line
    assert captured.out == ""
    assert list(output.parent.iterdir()) == ([output] if old_output else [])
    if old_output:
        assert output.read_text() == "old log\n"


@pytest.mark.parametrize("storage", STORAGES)
def test_cli_writes_course_log_without_intensities(
    storage: Storage, tmp_path: Path, good_bags: dict[Storage, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    output = tmp_path / "case.txt"
    assert main([str(good_bags[storage]), "-o", str(output)]) == 0
    assert capsys.readouterr().out == f"{output}: 10 lines (10 scans, 0 without odometry within 10 ms)\n"
    expected = [record._replace(intensities=np.empty(0)) for record in bag_to_records(good_bags[storage])]
    assert output.read_text() == "".join(format_record(record) + "\n" for record in expected)
    assert all(record.intensities.size == 0 for record in parse_log(output))


def test_cli_keep_intensities_writes_them(tmp_path: Path, good_bags: dict[Storage, Path]) -> None:
    output = tmp_path / "case.txt"
    assert main([str(good_bags["rosbag1"]), "-o", str(output), "--keep-intensities"]) == 0
    assert all(record.intensities.tolist() == [7.0] * 5 for record in parse_log(output))


def test_cli_reads_ros2_bag_given_by_its_storage_file(tmp_path: Path, good_bags: dict[Storage, Path]) -> None:
    output = tmp_path / "case.txt"
    assert main([str(good_bags["mcap"] / "run_mcap.mcap"), "-o", str(output)]) == 0
    assert len(parse_log(output)) == 10


def test_cli_refuses_to_write_over_the_bag(good_bags: dict[Storage, Path], capsys: pytest.CaptureFixture[str]) -> None:
    bag = good_bags["rosbag1"]
    before = bag.read_bytes()
    assert main([str(bag), "-o", str(bag)]) == 2
    assert "is the bag itself" in capsys.readouterr().err
    assert bag.read_bytes() == before


def test_cli_missing_output_folder_exits_2(
    tmp_path: Path, good_bags: dict[Storage, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([str(good_bags["rosbag1"]), "-o", str(tmp_path / "no" / "case.txt")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: ") and "does not exist; create it first" in line


def test_cli_without_output_option_exits_2(good_bags: dict[Storage, Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(good_bags["rosbag1"])]) == 2
    assert "-o/--output" in capsys.readouterr().err


def test_ros2_seq_is_index_on_topic(good_bags: dict[Storage, Path]) -> None:
    recording = read_recording(good_bags["sqlite3"])
    assert [scan.seq for scan in recording.scans] == list(range(10))
    assert [odom.seq for odom in recording.odometry] == list(range(30))


# Parity with the course's own data: the four recorded stages and their logs.


class OfficialRun(NamedTuple):
    recording: Recording
    records: list[ScanRecord]  # without intensities, as the course's logs


@pytest.fixture(scope="module")
def official_runs() -> dict[int, OfficialRun]:
    if not (SHARED / "bags").is_dir():
        pytest.skip(f"the course's bags are not at {SHARED / 'bags'} (shared/dd2410 is absent)")
    runs = {}
    for stage in STAGES:
        bag = SHARED / "bags" / f"stage_{stage}.bag"
        recording = read_recording(bag)  # each bag is read once: its records come from this recording
        runs[stage] = OfficialRun(recording, pair_recording(recording, bag, keep_intensities=False))
    return runs


def _float32(values: object) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).astype(np.float32)


@pytest.mark.slow
@pytest.mark.parametrize("stage", STAGES)
def test_official_bag_records_equal_course_log(stage: int, official_runs: dict[int, OfficialRun]) -> None:
    records = official_runs[stage].records
    expected = parse_log(SHARED / "txt" / f"stage_{stage}.txt")
    assert len(records) == len(expected)
    for got, want in zip(records, expected, strict=True):
        assert got.line == want.line
        assert (got.odom_seq, got.odom_stamp_ns, got.odom_frame) == (want.odom_seq, want.odom_stamp_ns, want.odom_frame)
        assert (got.scan_seq, got.scan_stamp_ns, got.scan_frame) == (want.scan_seq, want.scan_stamp_ns, want.scan_frame)
        # The log keeps 12 significant digits: poses agree as float32, the scan's floats are float32.
        got_pose, want_pose = [*got.position, *got.orientation], [*want.position, *want.orientation]
        np.testing.assert_array_equal(_float32(got_pose), _float32(want_pose))
        np.testing.assert_array_equal(_float32(got[9:16]), _float32(want[9:16]))
        np.testing.assert_array_equal(_float32(got.ranges), _float32(want.ranges))
        assert got.intensities.size == want.intensities.size == 0


@pytest.mark.parametrize("stage", STAGES)
def test_official_bag_log_is_byte_identical(stage: int, official_runs: dict[int, OfficialRun], tmp_path: Path) -> None:
    output = tmp_path / f"stage_{stage}.txt"
    write_log(output, official_runs[stage].records)  # what the command writes
    assert output.read_bytes() == (SHARED / "txt" / f"stage_{stage}.txt").read_bytes()


def test_official_stage_2_pairs_597_of_599_scans(official_runs: dict[int, OfficialRun]) -> None:
    stage_2 = official_runs[2]
    assert (len(stage_2.recording.odometry), len(stage_2.recording.scans), len(stage_2.records)) == (1793, 599, 597)


@pytest.mark.slow
@pytest.mark.parametrize("storage", STORAGES)
def test_official_run_rewritten_as_bag_gives_same_log(
    storage: Storage, official_runs: dict[int, OfficialRun], tmp_path: Path
) -> None:
    run = official_runs[1]
    path = tmp_path / ("stage_1.bag" if storage == "rosbag1" else "stage_1")
    write_bag(path, run.recording, storage)
    records = bag_to_records(path, keep_intensities=False)
    if storage != "rosbag1":  # ROS 2 keeps no seq: compare with the indices that stand in for it
        odom_index = {odom.seq: i for i, odom in enumerate(run.recording.odometry)}
        scan_index = {scan.seq: i for i, scan in enumerate(run.recording.scans)}
        expected = [r._replace(odom_seq=odom_index[r.odom_seq], scan_seq=scan_index[r.scan_seq]) for r in run.records]
    else:
        expected = run.records
    assert [format_record(r) for r in records] == [format_record(r) for r in expected]
