"""Turn a recorded run (a ROS 1 ``.bag`` or a ROS 2 bag folder) into a course log.

Usage::

    python -m scripts.bag2txt BAG -o CASE.txt [--odom-topic /odom] [--scan-topic /scan]

The bag is read with ``rosbags`` (no ROS installation needed): ROS 1 bags
carry their message definitions, ROS 2 bags are read with Humble's types
when they carry none. Each scan is paired with the odometry message nearest
in time by the course's rule (``scripts.recording.pair_scans``) and written
in the course's text format, which the course's own logs reproduce byte for
byte: they leave every scan's intensities empty, and so does this command
unless ``--keep-intensities`` is given.

Stamps are header stamps in integer nanoseconds. ROS 2 headers have no seq,
so a message's seq is its index on its topic, from 0.
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import struct
import sys
from collections import Counter
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

import apsw  # rosbags reads sqlite3 bags through it
import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection, TopicInfo
from rosbags.rosbag1 import ReaderError as Ros1ReaderError
from rosbags.rosbag2 import ReaderError as Ros2ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import TypesysError

from mapkit.core.course_log import ScanRecord, write_log
from mapping_assignment.bag_errors import BagError, BagProblem
from scripts.bag_writer import LASER_SCAN, ODOMETRY, ros2_typestore
from scripts.recording import MAX_PAIRING_GAP_NS, OdomSample, Recording, ScanSample, pair_scans

__all__ = ["bag_to_records", "main", "pair_recording", "read_recording"]

_ROS1_MAGIC = b"#ROSBAG V2.0\n"
_ROS2_STORAGE_SUFFIXES = (".db3", ".mcap")
# What rosbags and the storage libraries under it raise on a bag cut short or
# damaged: besides their own errors, the stray lookups and asserts of parsers
# fed garbage lengths and offsets (a MemoryError is a garbage length that was
# refused, not a full memory). Only rosbags calls run where these are caught.
_DAMAGE: tuple[type[BaseException], ...] = (
    AnyReaderError,
    Ros1ReaderError,
    Ros2ReaderError,
    SerdeError,
    TypesysError,
    sqlite3.Error,
    apsw.Error,
    struct.error,
    EOFError,
    OSError,  # e.g. a bz2 chunk that no longer decompresses
    ValueError,
    LookupError,
    OverflowError,
    AssertionError,
    MemoryError,
)


def read_recording(path: str | os.PathLike[str], odom_topic: str = "/odom", scan_topic: str = "/scan") -> Recording:
    """The odometry and scans of a bag, in the bag's order; raises ``BagError`` saying what to fix."""
    bag = _locate_bag(Path(path))
    with _damage_reported(bag):
        reader = AnyReader([bag], default_typestore=ros2_typestore())
        reader.open()
    try:
        with _damage_reported(bag):
            topics = reader.topics
        if not topics:
            raise BagError(BagProblem.EMPTY, bag, "holds no topics at all (an empty bag); record the run again")
        wanted = [
            *_connections(bag, topics, odom_topic, ODOMETRY, "--odom-topic"),
            *_connections(bag, topics, scan_topic, LASER_SCAN, "--scan-topic"),
        ]
        odometry: list[OdomSample] = []
        scans: list[ScanSample] = []
        for topic, index, message in _messages(reader, bag, wanted):
            # ROS 2 headers have no seq: the message's place on its topic stands in.
            seq = index if reader.is2 else int(message.header.seq)
            if topic == odom_topic:
                odometry.append(_odom_sample(seq, message))
            else:
                scans.append(_scan_sample(seq, message))
    finally:
        with suppress(*_DAMAGE):
            reader.close()
    silent = [topic for topic, samples in ((odom_topic, odometry), (scan_topic, scans)) if not samples]
    if silent:
        raise BagError(
            BagProblem.EMPTY,
            bag,
            f"{'topics' if len(silent) > 1 else 'topic'} {' and '.join(silent)} "
            f"{'hold' if len(silent) > 1 else 'holds'} no messages; record a run with odometry and scans",
        )
    return Recording(odometry, scans)


def bag_to_records(
    path: str | os.PathLike[str],
    odom_topic: str = "/odom",
    scan_topic: str = "/scan",
    *,
    keep_intensities: bool = True,
) -> list[ScanRecord]:
    """The course log lines of a bag; raises ``BagError`` (``NO_PAIRS``) if no scan pairs."""
    recording = read_recording(path, odom_topic, scan_topic)
    return pair_recording(
        recording, path, odom_topic=odom_topic, scan_topic=scan_topic, keep_intensities=keep_intensities
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m scripts.bag2txt",
        description="Write a ROS 1 or ROS 2 bag's odometry and scans as a course log (one line per paired scan).",
    )
    parser.add_argument("bag", type=Path, help="a ROS 1 .bag file or a ROS 2 bag folder (sqlite3 or mcap)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="the course log to write, e.g. case.txt")
    parser.add_argument("--odom-topic", default="/odom", help="nav_msgs/Odometry topic (default: /odom)")
    parser.add_argument("--scan-topic", default="/scan", help="sensor_msgs/LaserScan topic (default: /scan)")
    parser.add_argument(
        "--keep-intensities",
        action="store_true",
        help="write each scan's intensities too (the course's logs leave them empty)",
    )
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # argparse has printed its usage message
        return stop.code if isinstance(stop.code, int) else 2
    output: Path = args.output
    try:
        _check_output(output, args.bag)
        recording = read_recording(args.bag, args.odom_topic, args.scan_topic)
        records = pair_recording(
            recording,
            args.bag,
            odom_topic=args.odom_topic,
            scan_topic=args.scan_topic,
            keep_intensities=args.keep_intensities,
        )
    except BagError as err:
        print(f"error: {_one_line(str(err))}", file=sys.stderr)
        return 2
    try:
        write_log(output, records)
    except OSError as err:
        print(f"error: {output}: cannot write the log ({err.strerror or err}); check the folder", file=sys.stderr)
        return 2
    unpaired = len(recording.scans) - len(records)
    print(
        f"{output}: {len(records)} lines ({len(recording.scans)} scans, "
        f"{unpaired} without odometry within {MAX_PAIRING_GAP_NS // 1_000_000} ms)"
    )
    return 0


def _locate_bag(path: Path) -> Path:
    """The path to hand to AnyReader: a ``.bag`` file or a ROS 2 bag folder."""
    if not os.path.lexists(path):
        raise BagError(
            BagProblem.NOT_FOUND, path, "no such file or folder; give a ROS 1 .bag file or a ROS 2 bag folder"
        )
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise BagError(
                BagProblem.NOT_A_BAG,
                path,
                "is a folder without metadata.yaml, so not a ROS 2 bag; give the bag's folder or a ROS 1 .bag file",
            )
        if path.suffix == ".bag":
            raise BagError(
                BagProblem.BAD_NAME,
                path,
                "is a ROS 2 bag folder named like a ROS 1 bag; rename it so that it does not end in .bag",
            )
        return path
    if (path.name == "metadata.yaml" or path.suffix in _ROS2_STORAGE_SUFFIXES) and (
        path.parent / "metadata.yaml"
    ).is_file():
        return _locate_bag(path.parent)  # a file inside a ROS 2 bag: the bag is its folder
    try:
        with path.open("rb") as stream:
            start = stream.read(len(_ROS1_MAGIC))
    except OSError as err:
        raise BagError(BagProblem.UNREADABLE, path, f"cannot be read ({err.strerror}); check its permissions") from None
    if start != _ROS1_MAGIC:
        raise BagError(
            BagProblem.NOT_A_BAG,
            path,
            "is not a bag (a ROS 1 bag starts with '#ROSBAG V2.0', a ROS 2 bag is a folder with metadata.yaml)",
        )
    if path.suffix != ".bag":
        raise BagError(BagProblem.BAD_NAME, path, "is a ROS 1 bag without the .bag suffix; rename it to end in .bag")
    return path


@contextmanager
def _damage_reported(bag: Path) -> Iterator[None]:
    """Turn what rosbags raises on a damaged bag into a ``BagError``."""
    try:
        yield
    except PermissionError as err:
        raise BagError(BagProblem.UNREADABLE, bag, f"cannot be read ({err}); check its permissions") from None
    except _DAMAGE as err:
        detail = _one_line(str(err)) or type(err).__name__
        hint = "reindex it (rosbag reindex) or record it again" if "reindex" in detail else "copy or record it again"
        raise BagError(BagProblem.CORRUPT, bag, f"cannot be read, truncated or corrupt ({detail}); {hint}") from None


def _connections(bag: Path, topics: dict[str, TopicInfo], topic: str, msgtype: str, option: str) -> list[Connection]:
    if topic not in topics:
        listing = ", ".join(f"{name} ({info.msgtype or 'several types'})" for name, info in topics.items())
        raise BagError(
            BagProblem.MISSING_TOPIC, bag, f"has no topic {topic}; it has {listing}; choose one with {option}"
        )
    found = {connection.msgtype for connection in topics[topic].connections}
    if found != {msgtype}:
        others = [name for name, info in topics.items() if info.msgtype == msgtype]
        suggestion = f"; {', '.join(others)} {'holds' if len(others) == 1 else 'hold'} {msgtype}" if others else ""
        raise BagError(
            BagProblem.WRONG_TYPE,
            bag,
            f"topic {topic} holds {', '.join(sorted(found))} messages, expected {msgtype}{suggestion}; "
            f"choose the right topic with {option}",
        )
    return list(topics[topic].connections)


def _messages(reader: AnyReader, bag: Path, connections: list[Connection]) -> Iterator[tuple[str, int, Any]]:
    """(topic, index on the topic, message) in bag order; damage found on the way raises ``BagError``."""
    counts: Counter[str] = Counter()
    with _damage_reported(bag):
        stream = reader.messages(connections=connections)
    while True:
        with _damage_reported(bag):
            try:
                connection, _, raw = next(stream)
            except StopIteration:
                return
            message = reader.deserialize(raw, connection.msgtype)
        index = counts[connection.topic]
        counts[connection.topic] += 1
        yield connection.topic, index, message


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


def _odom_sample(seq: int, message: Any) -> OdomSample:
    pose = message.pose.pose
    twist = message.twist.twist
    return OdomSample(
        seq,
        _stamp_ns(message.header),
        message.header.frame_id,
        message.child_frame_id,
        (float(pose.position.x), float(pose.position.y), float(pose.position.z)),
        (float(pose.orientation.x), float(pose.orientation.y), float(pose.orientation.z), float(pose.orientation.w)),
        (float(twist.linear.x), float(twist.linear.y), float(twist.linear.z)),
        (float(twist.angular.x), float(twist.angular.y), float(twist.angular.z)),
    )


def _scan_sample(seq: int, message: Any) -> ScanSample:
    return ScanSample(
        seq,
        _stamp_ns(message.header),
        message.header.frame_id,
        float(message.angle_min),
        float(message.angle_max),
        float(message.angle_increment),
        float(message.time_increment),
        float(message.scan_time),
        float(message.range_min),
        float(message.range_max),
        # Copies: the deserialized arrays may be read-only views of the bag's buffer.
        np.array(message.ranges, dtype=np.float32),
        np.array(message.intensities, dtype=np.float32),
    )


def pair_recording(
    recording: Recording,
    bag: str | os.PathLike[str] = "<recording>",
    *,
    odom_topic: str = "/odom",
    scan_topic: str = "/scan",
    keep_intensities: bool = True,
) -> list[ScanRecord]:
    """``pair_scans`` of ``recording``, raising ``BagError`` (``NO_PAIRS``, naming ``bag``) if no scan pairs."""
    if not keep_intensities:
        no_intensities = np.empty(0, dtype=np.float32)
        recording = recording._replace(scans=[scan._replace(intensities=no_intensities) for scan in recording.scans])
    records = pair_scans(recording)
    if not records:
        raise BagError(
            BagProblem.NO_PAIRS,
            bag,
            f"none of the {len(recording.scans)} scans on {scan_topic}{_span(recording.scans)} has an odometry "
            f"message on {odom_topic}{_span(recording.odometry)} within {MAX_PAIRING_GAP_NS // 1_000_000} ms; "
            "check that both topics come from the same run",
        )
    return records


def _span(samples: Sequence[OdomSample] | Sequence[ScanSample]) -> str:
    if not samples:
        return ""
    stamps = [sample.stamp_ns / 1e9 for sample in samples]
    return f" (stamps {min(stamps):.3f} to {max(stamps):.3f} s)"


def _check_output(output: Path, bag: Path) -> None:
    if output.is_dir():
        raise BagError(BagProblem.EXISTS, output, "is a folder; give the log's file name, e.g. case.txt")
    if not output.parent.is_dir():
        raise BagError(BagProblem.NOT_FOUND, output, f"folder {output.parent} does not exist; create it first")
    if os.path.lexists(bag) and output.resolve() == bag.resolve():
        raise BagError(BagProblem.EXISTS, output, "is the bag itself; give another name for the log")


def _one_line(text: str) -> str:
    return " ".join(text.split())


if __name__ == "__main__":
    sys.exit(main())
