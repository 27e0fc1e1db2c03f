"""scripts.bag_writer: recordings written as ROS 1 / ROS 2 bags and read back."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability
from rosbags.typesys import Stores, get_typestore

from mapping_assignment.bag_errors import BagError, BagProblem
from scripts.bag2txt import bag_to_records, read_recording
from scripts.bag_writer import STORAGES, SensorMount, Storage, write_bag
from scripts.recording import OdomSample, Recording, ScanSample, pair_scans

START_NS = 1_700_000_000_123_456_789  # a wall-clock stamp: seconds and nanoseconds both matter
ODOM_PERIOD_NS = 33_333_333
SCAN_PERIOD_NS = 100_000_000


def _yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def small_recording() -> Recording:
    """Two seconds at 30 Hz odometry and 10 Hz scans; the last scan has no odometry near it."""
    odometry = [
        OdomSample(
            100 + i,
            START_NS + i * ODOM_PERIOD_NS,
            "odom",
            "base_footprint",
            (0.1 * i + 1e-9, -0.05 * i, 0.001),
            _yaw_quaternion(0.03 * i),
            (0.2, 0.0, 0.0),
            (0.0, 0.0, 0.3),
        )
        for i in range(60)
    ]
    scans = []
    for i in range(20):
        ranges = np.linspace(0.2, 3.0, 90, dtype=np.float32)
        ranges[i % 90] = np.inf
        ranges[(i + 7) % 90] = np.nan
        intensities = np.arange(90, dtype=np.float32) * 0.5 if i % 2 else np.empty(0, dtype=np.float32)
        scans.append(
            ScanSample(
                7 + i,
                START_NS + 3_000_000 + i * SCAN_PERIOD_NS,
                "base_scan",
                0.0,
                2 * math.pi,
                2 * math.pi / 89,
                1e-4,
                0.1,
                0.12,
                3.5,
                ranges,
                intensities,
            )
        )
    late = scans[-1]._replace(seq=27, stamp_ns=odometry[-1].stamp_ns + 50_000_000)
    return Recording(odometry, [*scans, late])


def expected_after_reading(recording: Recording, storage: Storage) -> Recording:
    """What a bag of ``recording`` reads back as: ROS 2 has no seq, so the index stands in."""
    if storage == "rosbag1":
        return recording
    return Recording(
        [odom._replace(seq=i) for i, odom in enumerate(recording.odometry)],
        [scan._replace(seq=i) for i, scan in enumerate(recording.scans)],
    )


def bag_path(folder: Path, storage: Storage, stem: str = "run") -> Path:
    """Readers tell the kinds apart by name: only a ROS 1 bag ends in .bag."""
    return folder / (f"{stem}.bag" if storage == "rosbag1" else f"{stem}_{storage}")


def assert_same_float32(actual: float, expected: float) -> None:
    assert np.float32(actual) == np.float32(expected)


@pytest.fixture(scope="module")
def recording() -> Recording:
    return small_recording()


@pytest.fixture(scope="module")
def written_bags(tmp_path_factory: pytest.TempPathFactory, recording: Recording) -> dict[Storage, Path]:
    folder = tmp_path_factory.mktemp("bags")
    bags: dict[Storage, Path] = {}
    for storage in STORAGES:
        path = bag_path(folder, storage)
        write_bag(path, recording, storage)
        bags[storage] = path
    return bags


@pytest.mark.parametrize("storage", STORAGES)
def test_round_trip_odometry_is_exact(
    storage: Storage, written_bags: dict[Storage, Path], recording: Recording
) -> None:
    read = read_recording(written_bags[storage])
    assert list(read.odometry) == list(expected_after_reading(recording, storage).odometry)


@pytest.mark.parametrize("storage", STORAGES)
def test_round_trip_scans_equal_as_float32(
    storage: Storage, written_bags: dict[Storage, Path], recording: Recording
) -> None:
    read = read_recording(written_bags[storage])
    expected = expected_after_reading(recording, storage).scans
    assert len(read.scans) == len(expected)
    for got, want in zip(read.scans, expected, strict=True):
        assert (got.seq, got.stamp_ns, got.frame) == (want.seq, want.stamp_ns, want.frame)
        for field in ScanSample._fields[3:10]:
            assert_same_float32(getattr(got, field), getattr(want, field))
        assert got.ranges.dtype == np.float32 and got.intensities.dtype == np.float32
        np.testing.assert_array_equal(got.ranges, want.ranges)  # inf and nan included
        np.testing.assert_array_equal(got.intensities, want.intensities)


@pytest.mark.parametrize("storage", STORAGES)
def test_round_trip_records_equal_pairing_of_original(
    storage: Storage, written_bags: dict[Storage, Path], recording: Recording
) -> None:
    records = bag_to_records(written_bags[storage])
    expected = pair_scans(expected_after_reading(recording, storage))
    assert len(records) == len(recording.scans) - 1  # the late scan has no odometry within 10 ms
    assert len(records) == len(expected)
    for got, want in zip(records, expected, strict=True):
        assert got[:9] == want[:9]  # line, odometry, scan seq/stamp/frame: exact
        for got_value, want_value in zip(got[9:16], want[9:16], strict=True):
            assert_same_float32(got_value, want_value)
        np.testing.assert_array_equal(got.ranges.astype(np.float32), want.ranges.astype(np.float32))
        np.testing.assert_array_equal(got.intensities.astype(np.float32), want.intensities.astype(np.float32))


def _read_topic(path: Path, topic: str) -> list[tuple[int, object, object]]:
    """(bag timestamp, message, connection) of every message on ``topic``."""
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        return [(t, reader.deserialize(raw, c.msgtype), c) for c, t, raw in reader.messages(connections=connections)]


@pytest.mark.parametrize("storage", STORAGES)
def test_bag_timestamps_are_header_stamps(storage: Storage, written_bags: dict[Storage, Path]) -> None:
    for topic in ("/odom", "/scan", "/tf"):
        for timestamp, message, _ in _read_topic(written_bags[storage], topic):
            header = message.transforms[0].header if topic == "/tf" else message.header
            assert timestamp == header.stamp.sec * 10**9 + header.stamp.nanosec


@pytest.mark.parametrize("storage", STORAGES)
def test_tf_carries_each_odometry_pose(
    storage: Storage, written_bags: dict[Storage, Path], recording: Recording
) -> None:
    messages = _read_topic(written_bags[storage], "/tf")
    assert len(messages) == len(recording.odometry)
    for (_, message, _), odom in zip(messages, recording.odometry, strict=True):
        (transform,) = message.transforms
        assert (transform.header.frame_id, transform.child_frame_id) == ("odom", "base_footprint")
        moved = transform.transform
        assert (moved.translation.x, moved.translation.y, moved.translation.z) == odom.position
        assert (moved.rotation.x, moved.rotation.y, moved.rotation.z, moved.rotation.w) == odom.orientation


@pytest.mark.parametrize("storage", STORAGES)
def test_tf_static_mounts_scan_frame_latched(storage: Storage, written_bags: dict[Storage, Path]) -> None:
    ((timestamp, message, connection),) = _read_topic(written_bags[storage], "/tf_static")
    (transform,) = message.transforms
    assert (transform.header.frame_id, transform.child_frame_id) == ("base_footprint", "base_scan")
    assert timestamp == START_NS  # before every other message, so a player sends it first
    assert transform.transform.rotation.w == 1.0 and transform.transform.translation.z == 0.0
    if storage == "rosbag1":
        assert connection.ext.latching == 1
    else:
        (qos,) = connection.ext.offered_qos_profiles
        assert qos.durability == QosDurability.TRANSIENT_LOCAL


def test_tf_static_uses_given_mount_and_base_frame(tmp_path: Path, recording: Recording) -> None:
    path = tmp_path / "mounted"
    mount = SensorMount((-0.032, 0.0, 0.172), _yaw_quaternion(math.pi))
    write_bag(path, recording, "mcap", base_frame="base_link", scan_mount=mount)
    ((_, message, _),) = _read_topic(path, "/tf_static")
    (transform,) = message.transforms
    assert (transform.header.frame_id, transform.child_frame_id) == ("base_link", "base_scan")
    moved = transform.transform
    assert (moved.translation.x, moved.translation.y, moved.translation.z) == mount.translation
    assert (moved.rotation.x, moved.rotation.y, moved.rotation.z, moved.rotation.w) == mount.rotation
    (_, tf_message, _) = _read_topic(path, "/tf")[0]
    assert tf_message.transforms[0].child_frame_id == "base_link"


@pytest.mark.parametrize("storage", STORAGES)
def test_write_refuses_existing_output(tmp_path: Path, recording: Recording, storage: Storage) -> None:
    path = bag_path(tmp_path, storage)
    path.write_text("keep me")
    with pytest.raises(BagError, match="exists already; remove it or pass overwrite=True") as caught:
        write_bag(path, recording, storage)
    assert caught.value.problem is BagProblem.EXISTS
    assert path.read_text() == "keep me"
    assert sorted(tmp_path.iterdir()) == [path]


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("old_is_folder", [False, True], ids=["old-file", "old-folder"])
def test_write_overwrite_replaces_file_or_folder(
    tmp_path: Path, recording: Recording, storage: Storage, old_is_folder: bool
) -> None:
    path = bag_path(tmp_path, storage)
    if old_is_folder:
        path.mkdir()
        (path / "old.txt").write_text("old")
    else:
        path.write_text("old")
    write_bag(path, recording, storage, overwrite=True)
    assert len(read_recording(path).scans) == len(recording.scans)
    assert sorted(tmp_path.iterdir()) == [path]  # no staging folder or old bag left behind


@pytest.mark.parametrize("storage", STORAGES)
def test_write_failing_midway_leaves_nothing(tmp_path: Path, recording: Recording, storage: Storage) -> None:
    # A frame that is not a string fails to serialize only once the bag is open and half written.
    broken = recording.scans[-1]._replace(frame=None)
    with pytest.raises(AttributeError):
        write_bag(bag_path(tmp_path, storage), Recording(recording.odometry, [*recording.scans[:-1], broken]), storage)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("storage", STORAGES)
def test_write_failing_midway_keeps_old_output(tmp_path: Path, recording: Recording, storage: Storage) -> None:
    path = bag_path(tmp_path, storage)
    path.write_text("old")
    broken = recording.scans[0]._replace(frame=None)
    with pytest.raises(AttributeError):
        write_bag(path, Recording(recording.odometry, [broken]), storage, overwrite=True)
    assert path.read_text() == "old"
    assert sorted(tmp_path.iterdir()) == [path]


def test_write_rejects_negative_stamp(tmp_path: Path, recording: Recording) -> None:
    early = recording.odometry[0]._replace(stamp_ns=-1)
    with pytest.raises(BagError, match="stamp -1 ns of OdomSample seq 100 does not fit") as caught:
        write_bag(tmp_path / "run.bag", Recording([early], []), "rosbag1")
    assert caught.value.problem is BagProblem.BAD_RECORDING
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("storage", "name"), [("rosbag1", "run"), ("sqlite3", "run.bag"), ("mcap", "run.bag")])
def test_write_rejects_name_readers_would_misread(
    tmp_path: Path, recording: Recording, storage: Storage, name: str
) -> None:
    with pytest.raises(BagError, match=r"end in \.bag") as caught:
        write_bag(tmp_path / name, recording, storage)
    assert caught.value.problem is BagProblem.BAD_NAME
    assert list(tmp_path.iterdir()) == []


def test_write_rejects_missing_folder(tmp_path: Path, recording: Recording) -> None:
    with pytest.raises(BagError, match="does not exist; create it first"):
        write_bag(tmp_path / "no" / "run.bag", recording, "rosbag1")


@pytest.mark.parametrize("storage", STORAGES)
def test_empty_recording_writes_topics_without_messages(tmp_path: Path, storage: Storage) -> None:
    path = bag_path(tmp_path, storage, "empty")
    write_bag(path, Recording([], []), storage)
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        assert sorted(reader.topics) == ["/odom", "/scan", "/tf", "/tf_static"]
        assert reader.message_count == 0


def test_write_rejects_topic_clashing_with_tf(tmp_path: Path, recording: Recording) -> None:
    with pytest.raises(ValueError, match="must differ from each other and tf's"):
        write_bag(tmp_path / "run.bag", recording, "rosbag1", scan_topic="/tf")
    assert list(tmp_path.iterdir()) == []
