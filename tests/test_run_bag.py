"""The bag of a run (``--bag``), read by an independent reader: the mcap format's own Python libraries.

The bag is written with rosbags; here it is read with ``mcap`` and
``mcap-ros2-support``, which share no code with it. Every message is decoded
with the standard ROS 2 definitions written out below, and those
definitions are checked against what the bag stores. The maps are then
rebuilt from the first ``/map`` and the ``/map_updates`` after it, as
rviz's map display does. The ROS 1 and sqlite3 bags are read with rosbags'
own readers.
"""

from __future__ import annotations

import contextlib
import io
import math
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Reader as Ros1Reader
from rosbags.typesys import Stores, get_typestore

from conftest import REFERENCE, REPO, VECTORIZED, make_record
from mapkit.core.case import MapParams, load_case, params_to_json
from mapkit.core.cells import OCCUPIED
from mapkit.core.course_log import ScanRecord, write_log
from mapkit.core.render import read_map_png
from mapping_assignment.ros_cells import to_ros_values
from mapping_assignment.run_command import main

SEPARATOR = "\n" + "=" * 80 + "\n"
# The standard definitions of every type in the bag, as common_interfaces, geometry2 and navigation_msgs declare
# them in ROS 2 Humble and Jazzy alike (comments dropped, package names written out). A default value (the
# quaternion's) is part of the definition but not of what goes on the wire.
HUMBLE_AND_JAZZY = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance",
    "geometry_msgs/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    "geometry_msgs/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance",
    "geometry_msgs/Transform": "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform"
    ),
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "nav_msgs/Odometry": (
        "std_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist"
    ),
    "sensor_msgs/LaserScan": (
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n"
        "float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n"
        "float32[] ranges\nfloat32[] intensities"
    ),
    "nav_msgs/MapMetaData": (
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\n"
        "geometry_msgs/Pose origin"
    ),
    "nav_msgs/OccupancyGrid": "std_msgs/Header header\nnav_msgs/MapMetaData info\nint8[] data",
    "map_msgs/OccupancyGridUpdate": (
        "std_msgs/Header header\nint32 x\nint32 y\nuint32 width\nuint32 height\nint8[] data"
    ),
}
TOPIC_TYPES = {
    "/tf_static": "tf2_msgs/TFMessage",
    "/tf": "tf2_msgs/TFMessage",
    "/odom": "nav_msgs/Odometry",
    "/scan": "sensor_msgs/LaserScan",
    "/map": "nav_msgs/OccupancyGrid",
    "/map_updates": "map_msgs/OccupancyGridUpdate",
    "/map_inflated": "nav_msgs/OccupancyGrid",
}
LATCHED = {"/tf_static", "/map", "/map_inflated"}
# ROS 1's md5sums of these types, which its tools check against their own.
ROS1_MD5 = {
    "tf2_msgs/TFMessage": "94810edda583a504dfda3829e70d7eec",
    "nav_msgs/Odometry": "cd5e73d190d741a2f92e81eda573aca7",
    "sensor_msgs/LaserScan": "90c7ef2dc6895d81024acba2ac42f369",
    "nav_msgs/OccupancyGrid": "3381f2d731d4076ec5c71b0759edbe4e",
    "map_msgs/OccupancyGridUpdate": "b295be292b335c34718bd939deebe1c9",
}
PARAMS = MapParams("odom", 0.05, 70, 60, -1.75, -1.5, 0.0, 2)
SCANS = 47  # 4.7 s at 10 Hz: /map at 0, 2 and 4 s of bag time, then after the last scan
PERIOD_NS = 2_000_000_000


def without_defaults(definition: str) -> str:
    return "\n".join(" ".join(line.split()[:2]) for line in definition.splitlines())


def dependencies(name: str, found: list[str] | None = None) -> list[str]:
    """The types ``name`` uses, depth first, each once."""
    found = [] if found is None else found
    for line in HUMBLE_AND_JAZZY[name].splitlines():
        field_type = line.split()[0].split("[")[0]
        if "/" in field_type and field_type not in found:
            found.append(field_type)
            dependencies(field_type, found)
    return found


def schema_text(name: str) -> str:
    """``name``'s definition in ros2msg form: its own, then each type it uses."""
    parts = [HUMBLE_AND_JAZZY[name]] + [f"MSG: {used}\n{HUMBLE_AND_JAZZY[used]}" for used in dependencies(name)]
    return SEPARATOR.join(parts) + "\n"


def schema_sections(text: str) -> dict[str, str]:
    """A stored ros2msg schema as {type: its definition}, the first section under ``""``."""
    first, *rest = text.strip("\n").split(SEPARATOR)
    sections = {"": first.strip("\n")}
    for part in rest:
        header, _, body = part.partition("\n")
        sections[header.removeprefix("MSG: ")] = body.strip("\n")
    return sections


def course_records() -> list[ScanRecord]:
    """A robot driving a small circle, seeing walls at about a metre; some beams read inf and nan."""
    records = []
    for index in range(SCANS):
        turn = 0.15 * index
        ranges = [1.0 + 0.3 * math.sin(turn + k) for k in range(8)]
        ranges[index % 8] = math.inf
        ranges[(index + 3) % 8] = math.nan
        position = (0.3 * math.cos(turn), 0.3 * math.sin(turn))
        records.append(make_record(position, turn + 1.6, ranges, angle_increment=math.pi / 4, line=index + 1))
    return records


def write_case(folder: Path) -> Path:
    folder.mkdir(parents=True)
    write_log(folder / "case.txt", course_records())
    (folder / "case.json").write_text(params_to_json(PARAMS), encoding="utf-8")
    return folder


class Run(NamedTuple):
    case: Path
    out: Path  # the maps' folder
    bag: Path
    stdout: str


def run_with_bag(tmp: Path, name: str, *options: str) -> Run:
    case = write_case(tmp / "case") if not (tmp / "case").exists() else tmp / "case"
    out = tmp / f"maps_{name.replace('.', '_')}"
    bag = tmp / name
    argv = [str(case), "--mapping", str(REFERENCE), "--out", str(out), "--bag", str(bag), *options]
    return Run(case, out, bag, _main_stdout(argv))


def _main_stdout(argv: list[str]) -> str:
    captured = io.StringIO()
    with contextlib.redirect_stdout(captured):
        code = main(argv)
    assert code == 0, captured.getvalue()
    return captured.getvalue()


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Run]:
    tmp = tmp_path_factory.mktemp("run_bag")
    return {
        "mcap": run_with_bag(tmp, "run"),
        "sqlite3": run_with_bag(tmp, "run_db", "--storage", "sqlite3"),
        "rosbag1": run_with_bag(tmp, "run.bag"),
        "course": run_with_bag(tmp, "run_course", "--values", "course"),
    }


class Read(NamedTuple):
    topic: str
    log_time: int
    message: Any


def read_mcap(bag: Path) -> tuple[list[Read], dict[str, str], dict[str, dict[str, str]]]:
    """Every message in file order, decoded with HUMBLE_AND_JAZZY; each topic's stored schema and metadata."""
    (mcap_file,) = bag.glob("*.mcap")
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    schemas: dict[str, str] = {}
    metadata: dict[str, dict[str, str]] = {}
    read: list[Read] = []
    with mcap_file.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema is not None and schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            name = schema.name.replace("/msg/", "/")
            if schema.id not in decoders:
                # The standard definition in place of the stored one: the decoder reads only what it is given.
                standard = Schema(
                    id=schema.id, name=schema.name, encoding=schema.encoding, data=schema_text(name).encode("utf-8")
                )
                decoders[schema.id] = factory.decoder_for(channel.message_encoding, standard)
            schemas[channel.topic] = schema.data.decode("utf-8")
            metadata[channel.topic] = dict(channel.metadata)
            read.append(Read(channel.topic, message.log_time, decoders[schema.id](message.data)))
    return read, schemas, metadata


def read_with_rosbags(bag: Path) -> list[Read]:
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        return [
            Read(connection.topic, log_time, reader.deserialize(raw, connection.msgtype))
            for connection, log_time, raw in reader.messages()
        ]


def stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


def grid(message: Any) -> np.ndarray:
    return np.asarray(message.data, dtype=np.int8).reshape(message.info.height, message.info.width)


def final_maps(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """The run's map and inflated map as the runner drew them, in ROS's values."""
    return to_ros_values(read_map_png(run.out / "map.png")), to_ros_values(read_map_png(run.out / "inflated_map.png"))


def rebuilt_maps(read: list[Read]) -> tuple[int, list[tuple[np.ndarray, np.ndarray]]]:
    """Apply /map_updates to the first /map as rviz's map display does; (updates applied, [(rebuilt, sent)])."""
    current: np.ndarray | None = None
    applied = 0
    compared = []
    for item in read:
        if item.topic == "/map":
            sent = grid(item.message)
            if current is None:
                current = sent.copy()
            compared.append((current.copy(), sent))
        elif item.topic == "/map_updates" and current is not None:
            update = item.message
            rows = np.asarray(update.data, dtype=np.int8).reshape(update.height, update.width)
            current[update.y : update.y + update.height, update.x : update.x + update.width] = rows
            applied += 1
    return applied, compared


def test_standard_definitions_are_humble_and_jazzys_as_rosbags_ships_them() -> None:
    for store_name in (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY):
        store = get_typestore(store_name)
        for name, definition in HUMBLE_AND_JAZZY.items():
            if name.startswith("map_msgs/"):
                continue  # not in rosbags' stores: the definition above is checked against the bag's alone
            generated, _ = store.generate_msgdef(name.replace("/", "/msg/"), ros_version=2)
            assert schema_sections(generated)[""] == without_defaults(definition), (store_name, name)


def test_every_message_decodes_with_the_standard_definitions_and_they_are_what_the_bag_stores(
    runs: dict[str, Run],
) -> None:
    read, schemas, _ = read_mcap(runs["mcap"].bag)
    assert {item.topic for item in read} == set(TOPIC_TYPES)
    for topic, stored in schemas.items():
        name = TOPIC_TYPES[topic]
        expected = {"": name, **{used: used for used in dependencies(name)}}
        sections = schema_sections(stored)
        assert set(sections) == set(expected), topic
        for section, type_name in expected.items():
            assert sections[section] == without_defaults(HUMBLE_AND_JAZZY[type_name]), (topic, type_name)
    records = load_case(runs["mcap"].case).records
    scans = [item.message for item in read if item.topic == "/scan"]
    odometry = [item.message for item in read if item.topic == "/odom"]
    assert len(scans) == len(odometry) == SCANS
    for record, scan, odom in zip(records, scans, odometry, strict=True):
        assert stamp_ns(scan.header) == record.scan_stamp_ns and scan.header.frame_id == record.scan_frame
        np.testing.assert_array_equal(np.asarray(scan.ranges, dtype=np.float32), record.ranges.astype(np.float32))
        assert scan.angle_increment == pytest.approx(record.angle_increment, rel=1e-6)
        position = odom.pose.pose.position
        assert (position.x, position.y, position.z) == record.position
        assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_footprint")
    first_map = next(item.message for item in read if item.topic == "/map")
    assert first_map.header.frame_id == PARAMS.frame_id
    info = first_map.info
    assert (info.width, info.height, info.origin.position.x, info.origin.position.y) == (70, 60, -1.75, -1.5)
    assert info.resolution == pytest.approx(0.05) and info.origin.orientation.w == 1.0
    (static,) = [item.message for item in read if item.topic == "/tf_static"]
    links = {(t.header.frame_id, t.child_frame_id) for t in static.transforms}
    assert links == {("map", "odom"), ("base_footprint", "base_scan")}
    moved = [item.message.transforms[0] for item in read if item.topic == "/tf"]
    assert [t.transform.translation.x for t in moved] == [record.position[0] for record in records]


def test_updates_applied_to_the_first_map_reproduce_every_later_map_and_the_final_one(runs: dict[str, Run]) -> None:
    read, _, _ = read_mcap(runs["mcap"].bag)
    applied, compared = rebuilt_maps(read)
    assert applied == SCANS - 1  # the first scan's update comes before the first map, which holds it
    assert len(compared) == 4
    for rebuilt, sent in compared:
        np.testing.assert_array_equal(rebuilt, sent)
    final, inflated = final_maps(runs["mcap"])
    np.testing.assert_array_equal(compared[-1][1], final)
    assert not np.array_equal(compared[0][1], final), "the maps must change for the check to mean anything"
    assert set(np.unique(final)) <= {-1, 0, 100}
    (sent_inflated,) = [grid(item.message) for item in read if item.topic == "/map_inflated"]
    np.testing.assert_array_equal(sent_inflated, inflated)
    assert 99 in sent_inflated  # C-space, in ROS's values


def test_map_is_at_half_a_hertz_of_bag_time_after_tf_static_and_stamps_never_go_back(runs: dict[str, Run]) -> None:
    read, _, metadata = read_mcap(runs["mcap"].bag)
    log_times = [item.log_time for item in read]
    assert log_times == sorted(log_times)
    (mcap_file,) = runs["mcap"].bag.glob("*.mcap")
    with mcap_file.open("rb") as stream:  # in log-time order, as Foxglove plays it: the same order
        in_time_order = [
            (channel.topic, message.log_time) for _, channel, message in make_reader(stream).iter_messages()
        ]
    assert in_time_order == [(item.topic, item.log_time) for item in read]
    for topic in set(TOPIC_TYPES) - {"/tf", "/tf_static"}:  # a TFMessage has no header of its own
        stamps = [stamp_ns(item.message.header) for item in read if item.topic == topic]
        assert stamps == sorted(stamps), topic
    tf_stamps = [stamp_ns(item.message.transforms[0].header) for item in read if item.topic == "/tf"]
    assert tf_stamps == sorted(tf_stamps)
    first_scan = load_case(runs["mcap"].case).records[0].scan_stamp_ns
    last_scan = load_case(runs["mcap"].case).records[-1].scan_stamp_ns
    maps = [item for item in read if item.topic == "/map"]
    map_stamps = [stamp_ns(item.message.header) for item in maps]
    assert [item.log_time for item in maps] == map_stamps
    assert map_stamps == [first_scan, first_scan + PERIOD_NS, first_scan + 2 * PERIOD_NS, last_scan]
    topics = [item.topic for item in read]
    assert topics[0] == "/tf_static" and topics.count("/tf_static") == 1
    assert read[0].log_time <= map_stamps[0]
    assert topics[-1] == "/map_inflated"
    for topic in TOPIC_TYPES:
        (profile,) = yaml.safe_load(metadata[topic]["offered_qos_profiles"])
        # rosbag2's numbering: durability 1 is transient-local, 2 volatile; reliability 1 is reliable.
        assert (profile["durability"], profile["reliability"]) == ((1 if topic in LATCHED else 2), 1), topic


def test_sqlite3_bag_holds_the_same_messages(runs: dict[str, Run]) -> None:
    mcap_read, _, _ = read_mcap(runs["mcap"].bag)
    assert (runs["sqlite3"].bag / "run_db.db3").is_file()
    sqlite_read = read_with_rosbags(runs["sqlite3"].bag)
    assert [(item.topic, item.log_time) for item in sqlite_read] == [(item.topic, item.log_time) for item in mcap_read]
    _, compared = rebuilt_maps(sqlite_read)
    assert all(np.array_equal(rebuilt, sent) for rebuilt, sent in compared)


def test_ros1_bag_reads_back_with_latched_maps_and_ros1_md5sums(runs: dict[str, Run]) -> None:
    run = runs["rosbag1"]
    assert run.bag.is_file() and "ROS 1 bag" in run.stdout
    with Ros1Reader(run.bag) as reader:
        connections = {connection.topic: connection for connection in reader.connections}
        assert set(connections) == set(TOPIC_TYPES)
        for topic, connection in connections.items():
            assert connection.msgtype == TOPIC_TYPES[topic].replace("/", "/msg/")
            assert connection.digest == ROS1_MD5[TOPIC_TYPES[topic]], topic
            assert connection.ext.latching == (1 if topic in LATCHED else 0), topic
    read = read_with_rosbags(run.bag)
    applied, compared = rebuilt_maps(read)
    assert applied == SCANS - 1 and len(compared) == 4
    assert all(np.array_equal(rebuilt, sent) for rebuilt, sent in compared)
    np.testing.assert_array_equal(compared[-1][1], final_maps(run)[0])
    scans = [item.message for item in read if item.topic == "/scan"]
    assert [scan.header.seq for scan in scans] == [record.scan_seq for record in load_case(run.case).records]


def test_course_values_keep_the_raw_cells(runs: dict[str, Run]) -> None:
    read, _, _ = read_mcap(runs["course"].bag)
    final = [grid(item.message) for item in read if item.topic == "/map"][-1]
    np.testing.assert_array_equal(final, read_map_png(runs["course"].out / "map.png"))
    assert OCCUPIED in final and 100 not in final
    _, compared = rebuilt_maps(read)
    assert all(np.array_equal(rebuilt, sent) for rebuilt, sent in compared)


def test_summary_names_the_bag_and_its_maps(runs: dict[str, Run]) -> None:
    line = runs["mcap"].stdout.splitlines()[-1]
    assert line == f"ROS 2 bag (mcap): {runs['mcap'].bag} ({4 * SCANS + 6} messages, 4 on /map)"


def test_updates_that_are_no_rectangle_of_the_map_are_left_out_and_said(tmp_path: Path) -> None:
    text = REFERENCE.read_text(encoding="utf-8")
    marker = "        return grid_map, update"
    assert text.count(marker) == 1
    broken = text.replace(
        marker, "        if pose.header.seq % 2:\n            update.data = update.data[1:]\n" + marker
    )
    submission = tmp_path / "short_updates.py"
    submission.write_text(broken, encoding="utf-8")
    case = write_case(tmp_path / "case")
    bag = tmp_path / "bag"
    stdout = _main_stdout([str(case), "--mapping", str(submission), "--out", str(tmp_path / "maps"), "--bag", str(bag)])
    assert (
        f"{(SCANS + 1) // 2} updates left out, not well-formed rectangles of the map (first: scan 0: its data" in stdout
    )
    read, _, _ = read_mcap(bag)
    assert sum(item.topic == "/map_updates" for item in read) == SCANS // 2


def test_default_bag_is_run_in_the_maps_folder_and_replaced_on_a_rerun(tmp_path: Path) -> None:
    case = write_case(tmp_path / "case")
    out = tmp_path / "maps"
    argv = [str(case), "--mapping", str(REFERENCE), "--out", str(out), "--bag", "--save-map"]
    _main_stdout(argv)
    first = (out / "run" / "run.mcap").read_bytes()
    stdout = _main_stdout(argv)
    assert (out / "run" / "run.mcap").read_bytes() == first  # the same run gives the same bytes
    assert sorted(path.name for path in out.iterdir()) == [
        "inflated_map.png",
        "map.pgm",
        "map.png",
        "map.yaml",
        "map_inflated.pgm",
        "map_inflated.yaml",
        "replay.html",
        "run",
    ]
    assert f"nav2 map files: {out / 'map.yaml'} (map.pgm), {out / 'map_inflated.yaml'} (map_inflated.pgm)" in stdout
    assert sorted(path.name for path in (out / "run").iterdir()) == ["metadata.yaml", "run.mcap"]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--storage", "sqlite3"], "error: --storage: applies to --bag, which is not given"),
        (["--values", "course"], "error: --values: applies to --bag, which is not given"),
        (["--bag", "{tmp}/run.mcap"], "a ROS 2 bag is a folder, which holds the .mcap file"),
        (["--bag", "{tmp}/run.bag", "--storage", "mcap"], "--storage: applies to a ROS 2 bag"),
        (["--bag", "{tmp}/no/run"], "folder {tmp}/no does not exist; create it first"),
        (["--save-map", "{tmp}/no/map"], "--save-map: folder {tmp}/no does not exist"),
    ],
)
def test_bad_ros_options_stop_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], options: list[str], message: str
) -> None:
    case = write_case(tmp_path / "case")
    argv = [str(case), "--out", str(tmp_path / "maps"), *(option.format(tmp=tmp_path) for option in options)]
    assert main(argv) == 2
    assert message.format(tmp=tmp_path) in capsys.readouterr().err
    assert not (tmp_path / "maps").exists()


def test_without_rosbags_bag_is_refused_and_the_rest_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    case = write_case(tmp_path / "case")
    monkeypatch.setitem(sys.modules, "rosbags", None)
    assert main([str(case), "--out", str(tmp_path / "maps"), "--bag"]) == 2
    assert (
        "error: --bag: writing a bag needs the rosbags package, which is not installed; install it: pip install rosbags"
        in (capsys.readouterr().err)
    )
    assert main([str(case), "--out", str(tmp_path / "maps"), "--save-map"]) == 0
    assert (tmp_path / "maps" / "map.yaml").is_file()


def test_runner_without_bag_imports_no_rosbags(tmp_path: Path) -> None:
    case = write_case(tmp_path / "case")
    program = (
        "import sys\n"
        "from mapping_assignment.run_command import main\n"
        f"code = main([{str(case)!r}, '--out', {str(tmp_path / 'maps')!r}, '--save-map'])\n"
        "print(code, sorted(name for name in sys.modules if name.split('.')[0] in ('rosbags', 'yaml')))\n"
    )
    finished = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, check=False, timeout=120)
    assert finished.returncode == 0, finished.stderr
    assert finished.stdout.splitlines()[-1] == "0 []"


PUBLIC = sorted(path for path in (REPO / "testcases" / "public").iterdir() if (path / "case.txt").is_file())


@pytest.mark.slow
@pytest.mark.parametrize("public", PUBLIC, ids=lambda path: path.name)
def test_each_public_case_gives_a_bag_whose_updates_reproduce_its_maps(tmp_path: Path, public: Path) -> None:
    # The case's own map and stamps, its first 120 scans, mapped by the vectorized solution: the bag is the subject.
    case = tmp_path / public.name
    case.mkdir()
    lines = (public / "case.txt").read_text(encoding="utf-8").splitlines(keepends=True)
    (case / "case.txt").write_text("".join(lines[:120]), encoding="utf-8")
    shutil.copy(public / "case.json", case / "case.json")
    bag = tmp_path / "bag"
    _main_stdout([str(case), "--mapping", str(VECTORIZED), "--out", str(tmp_path / "maps"), "--bag", str(bag)])
    read, _, _ = read_mcap(bag)
    applied, compared = rebuilt_maps(read)
    assert applied == 119 and len(compared) >= 2
    assert all(np.array_equal(rebuilt, sent) for rebuilt, sent in compared)
    np.testing.assert_array_equal(compared[-1][1], to_ros_values(read_map_png(tmp_path / "maps" / "map.png")))


@pytest.mark.slow
def test_a_scan_stamped_before_a_map_made_before_it_is_stored_after_that_map(tmp_path: Path) -> None:
    records = course_records()[:30]
    # Scan 22 is stamped before the /map due at scan 20's stamp, which holds scans 0 to 20 only.
    late = records[22]._replace(scan_stamp_ns=records[19].scan_stamp_ns + 50_000_000)
    assert late.scan_stamp_ns < records[0].scan_stamp_ns + PERIOD_NS == records[20].scan_stamp_ns
    case = tmp_path / "case"
    case.mkdir()
    write_log(case / "case.txt", [*records[:22], late, *records[23:]])
    (case / "case.json").write_text(params_to_json(PARAMS), encoding="utf-8")
    bag = tmp_path / "bag"
    _main_stdout([str(case), "--mapping", str(VECTORIZED), "--out", str(tmp_path / "maps"), "--bag", str(bag)])
    read, _, _ = read_mcap(bag)
    assert [item.log_time for item in read] == sorted(item.log_time for item in read)
    (stepped_back,) = [
        item for item in read if item.topic == "/scan" and stamp_ns(item.message.header) == late.scan_stamp_ns
    ]
    assert stepped_back.log_time == records[21].scan_stamp_ns  # stored at the bag time, its stamp kept
    applied, compared = rebuilt_maps(read)
    assert applied == 29 and all(np.array_equal(rebuilt, sent) for rebuilt, sent in compared)


def test_a_bag_or_map_prefix_in_the_maps_folder_needs_no_folder_made_first(tmp_path: Path) -> None:
    case = write_case(tmp_path / "case")
    out = tmp_path / "maps"
    argv = [str(case), "--out", str(out), "--bag", str(out / "mine.bag"), "--save-map", str(out / "lab")]
    stdout = _main_stdout(argv)
    assert (out / "mine.bag").is_file() and (out / "lab.yaml").is_file() and (out / "lab_inflated.pgm").is_file()
    assert f"ROS 1 bag: {out / 'mine.bag'} (" in stdout
