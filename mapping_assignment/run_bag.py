"""A bag of a run: what a live ROS mapping node would have published while the submission ran.

``RunBag`` is the runner's ``on_scan`` hook; after the run, ``write`` puts
the bag together (``mapping_assignment.ros_bag`` writes it). A live node
would wrap ``Mapping`` the same way: feed each scan and its odometry pose
to ``update_map``, publish the update it returns, and publish the whole map
now and then. The bag holds, every message stored at its header stamp
(a scan and its update at the bag time, below):

``/odom`` (nav_msgs/Odometry) and ``/scan`` (sensor_msgs/LaserScan)
    the case's messages;
``/tf``
    odom → base frame, the odometry pose, one per scan;
``/tf_static`` (latched: transient-local)
    map → odom and base frame → scan frame, both the identity, at the first stamp;
``/map`` (nav_msgs/OccupancyGrid, latched)
    the map every 2 s of bag time from the first scan on, holding every
    scan up to that stamp, and once more after the last scan;
``/map_updates`` (map_msgs/OccupancyGridUpdate)
    the update the submission returned for each scan, at that scan's stamp;
``/map_inflated`` (nav_msgs/OccupancyGrid, latched)
    what ``inflate_map`` returned, once at the end.

Bag time is the scan stamps' running maximum, so a case whose stamps step
back still gives a bag whose maps and updates come in the order they were
made. Cells are in ROS's values unless ``values="course"``
(``mapping_assignment.ros_cells``). An update that is no well-formed
rectangle of the map (not whole numbers, outside the map, data of the wrong
length or beyond int8) cannot be published as it is: it is left out, and
``BagSummary.left_out`` says which and why.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mapkit.core.case import Case

from .grid_map import GridMap
from .ros_bag import (
    LASER_SCAN,
    OCCUPANCY_GRID,
    OCCUPANCY_GRID_UPDATE,
    ODOMETRY,
    TF_MESSAGE,
    BagMessage,
    BagTopic,
    MessageBuilder,
    Storage,
    check_bag_path,
    check_stamp,
    ros1_typestore,
    ros2_typestore,
    write_messages,
)
from .ros_cells import CellValues, cells_in
from .submission import SubmissionError

__all__ = ["BASE_FRAME", "MAP_FRAME", "MAP_PERIOD_NS", "RUN_TOPICS", "BagSummary", "LeftOut", "RunBag"]

MAP_PERIOD_NS = 2_000_000_000  # /map at 0.5 Hz, as the DTU exercises publish it
MAP_FRAME = "map"
BASE_FRAME = "base_footprint"  # a TurtleBot's; the course's logs do not name it
# Some readers give messages of the same stamp in the order of their topics here, others in the order they
# were written: the two orders agree, so an update always comes before the map that holds it.
RUN_TOPICS = (
    BagTopic("/tf_static", TF_MESSAGE, latched=True),
    BagTopic("/odom", ODOMETRY),
    BagTopic("/tf", TF_MESSAGE),
    BagTopic("/scan", LASER_SCAN),
    BagTopic("/map_updates", OCCUPANCY_GRID_UPDATE),
    BagTopic("/map", OCCUPANCY_GRID, latched=True),
    BagTopic("/map_inflated", OCCUPANCY_GRID, latched=True),
)
_IDENTITY = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


class LeftOut(NamedTuple):
    """An update the bag does not hold: the scan's index and why."""

    scan: int
    reason: str


class BagSummary(NamedTuple):
    path: Path
    storage: Storage
    messages: dict[str, int]  # per topic
    left_out: tuple[LeftOut, ...]


class _Update(NamedTuple):
    x: int
    y: int
    width: int
    height: int
    data: np.ndarray  # int8, course values


class RunBag:
    """Collects a run scan by scan (``on_scan``), then ``write``s its bag.

    The maps are copied only when a ``/map`` is due, so the hook costs a run
    little; every message is built and serialized in ``write``.
    """

    def __init__(self, case: Case, values: CellValues = "ros") -> None:
        if not case.records:
            raise ValueError(f"{case.path}: the case has no scans, so there is no run to record")
        self.case = case
        self.values = values
        stamps = np.array([record.scan_stamp_ns for record in case.records], dtype=np.int64)
        self._bag_ns = np.maximum.accumulate(stamps).tolist()
        self._next_map_ns = self._bag_ns[0]
        self._maps: dict[int, tuple[list[int], np.ndarray]] = {}  # scan index -> the /map stamps due after it
        self._updates: list[_Update | None] = []
        self._left_out: list[LeftOut] = []

    def on_scan(self, index: int, grid_map: Any, update: Any) -> None:
        """Keep scan ``index``'s update, and a copy of the map for every ``/map`` due before the next scan."""
        params = self.case.params
        checked = _read_update(update, params.width, params.height)
        if isinstance(checked, str):
            self._left_out.append(LeftOut(index, checked))
            self._updates.append(None)
        else:
            self._updates.append(checked)
        if index + 1 >= len(self._bag_ns):
            return  # the last scan: write() publishes the final map
        next_scan_ns = self._bag_ns[index + 1]
        if self._next_map_ns >= next_scan_ns:
            return
        if not isinstance(grid_map, GridMap):
            what = "None" if grid_map is None else f"a {type(grid_map).__name__}"
            raise SubmissionError(f"update_map on scan {index}", f"expected the GridMap, got {what}")
        due = []
        while self._next_map_ns < next_scan_ns:
            due.append(self._next_map_ns)
            self._next_map_ns += MAP_PERIOD_NS
        self._maps[index] = (due, grid_map.cells())

    def write(
        self, path: Path, storage: Storage, cells: np.ndarray, inflated: np.ndarray, overwrite: bool = True
    ) -> BagSummary:
        """Write the bag of the run whose final map is ``cells`` and inflated map ``inflated`` (course values).

        Raises ``BagError`` for a path or stamp the bag cannot have.
        """
        if len(self._updates) != len(self._bag_ns):
            raise ValueError(f"the run recorded {len(self._updates)} of the case's {len(self._bag_ns)} scans")
        check_bag_path(path, storage, overwrite)
        ros1 = storage == "rosbag1"
        for record in self.case.records:
            check_stamp(path, storage, record.odom_stamp_ns, f"the odometry of line {record.line}")
            check_stamp(path, storage, record.scan_stamp_ns, f"the scan of line {record.line}")
        store = ros1_typestore() if ros1 else ros2_typestore()
        messages = self._messages(MessageBuilder(store, ros1), cells, inflated)
        write_messages(path, storage, store, RUN_TOPICS, messages, overwrite)
        counts = {topic.name: 0 for topic in RUN_TOPICS}
        for message in messages:
            counts[message.topic] += 1
        return BagSummary(path, storage, counts, tuple(self._left_out))

    def _messages(self, build: MessageBuilder, cells: np.ndarray, inflated: np.ndarray) -> list[BagMessage]:
        """Every message in the order it was made, then sorted by stamp (ties keep that order)."""
        params = self.case.params
        frame = params.frame_id
        half = params.origin_yaw / 2
        origin = build.pose((params.origin_x, params.origin_y, 0.0), (0.0, 0.0, math.sin(half), math.cos(half)))
        records = self.case.records
        messages: list[BagMessage] = []
        map_seq = 0

        def grid(topic: str, stamp_ns: int, map_cells: np.ndarray, seq: int) -> BagMessage:
            values = cells_in(map_cells, self.values)
            return BagMessage(
                stamp_ns, topic, build.occupancy_grid(seq, stamp_ns, frame, params.resolution, origin, values)
            )

        for index, (record, bag_ns, update) in enumerate(zip(records, self._bag_ns, self._updates, strict=True)):
            odom_ns, scan_ns = record.odom_stamp_ns, record.scan_stamp_ns
            odometry = build.odometry(
                record.odom_seq, odom_ns, record.odom_frame, BASE_FRAME, record.position, record.orientation
            )
            messages.append(BagMessage(odom_ns, "/odom", odometry))
            moved = build.transform(index, odom_ns, record.odom_frame, BASE_FRAME, record.position, record.orientation)
            messages.append(BagMessage(odom_ns, "/tf", build.tf_message([moved])))
            scan = build.laser_scan(
                record.scan_seq, scan_ns, record.scan_frame, record.scan_values(), record.ranges, record.intensities
            )
            messages.append(BagMessage(bag_ns, "/scan", scan))
            if update is not None:
                data = cells_in(update.data, self.values)
                rectangle = (update.x, update.y, update.width, update.height)
                message = build.occupancy_grid_update(index, scan_ns, frame, *rectangle, data)
                messages.append(BagMessage(bag_ns, "/map_updates", message))
            due, map_cells = self._maps.get(index, ([], cells))
            for stamp_ns in due:
                messages.append(grid("/map", stamp_ns, map_cells, map_seq))
                map_seq += 1
        end_ns = self._bag_ns[-1]
        messages.append(grid("/map", end_ns, cells, map_seq))
        messages.append(grid("/map_inflated", end_ns, inflated, 0))
        first_ns = min(message.stamp_ns for message in messages)
        messages.insert(
            0, BagMessage(first_ns, "/tf_static", build.tf_message(self._static_transforms(build, first_ns)))
        )
        return sorted(messages, key=lambda message: message.stamp_ns)

    def _static_transforms(self, build: MessageBuilder, stamp_ns: int) -> list[Any]:
        links = [(MAP_FRAME, frame) for frame in dict.fromkeys(record.odom_frame for record in self.case.records)]
        links += [(BASE_FRAME, frame) for frame in dict.fromkeys(record.scan_frame for record in self.case.records)]
        return [build.transform(0, stamp_ns, parent, child, *_IDENTITY) for parent, child in links if parent != child]


def _whole(value: object) -> int | None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        return None
    return int(value)


def _read_update(update: object, map_width: int, map_height: int) -> _Update | str:
    """The update as a rectangle of the map, or why it is not one."""
    fields: dict[str, int] = {}
    for name in ("x", "y", "width", "height"):
        if not hasattr(update, name):
            return f"the update ({type(update).__name__}) has no field {name}"
        value = _whole(getattr(update, name))
        if value is None:
            return f"its {name} is {getattr(update, name)!r}, not a whole number"
        fields[name] = value
    x, y, width, height = fields["x"], fields["y"], fields["width"], fields["height"]
    if width < 0 or height < 0:
        return f"its size {width}x{height} is negative"
    # rviz's map display refuses an update that reaches outside the map, even an empty one.
    if not (0 <= x and x + width <= map_width and 0 <= y and y + height <= map_height):
        return f"its {width}x{height} rectangle at ({x}, {y}) is not inside the {map_width}x{map_height} map"
    try:
        data = np.asarray(getattr(update, "data", None))
    except (TypeError, ValueError) as err:
        return f"its data cannot be read as numbers ({err})"
    if data.ndim != 1 or (data.size and data.dtype.kind not in "iu"):
        return "its data is not a list of whole numbers"
    if data.size != width * height:
        return f"its data holds {data.size} values for a {width}x{height} rectangle"
    if data.size and (data.min() < -128 or data.max() > 127):
        return "its data holds values beyond an int8's -128..127"
    return _Update(x, y, width, height, data.astype(np.int8))
