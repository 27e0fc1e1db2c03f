"""The runner's ROS outputs: ``--bag`` (a bag of the run) and ``--save-map`` (nav2 map files).

``--bag [OUT]``
    A bag of what a live mapping node would have published
    (``mapping_assignment.run_bag``). ``OUT`` is a ROS 2 bag folder, mcap
    storage unless ``--storage sqlite3``, or a ROS 1 bag when it ends in
    ``.bag``. Without ``OUT``: ``<out>/run`` (``maps/<case>/run/``, the
    mcap file in it ``run.mcap``). A bag already there is replaced.
    ``--values course`` keeps the course's cell values instead of ROS's.
    Needs ``rosbags`` (``pip install rosbags``), imported only then.
``--save-map [PREFIX]``
    ``PREFIX.pgm`` + ``PREFIX.yaml`` as nav2's map_saver_cli writes them,
    and ``PREFIX_inflated.*`` for the inflated map
    (``mapping_assignment.nav2_map``). Without ``PREFIX``: ``<out>/map``.

Every check that does not need the run is made before it, so a bad option
fails at once rather than after the submission has run.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mapkit.core.case import Case

from .bag_errors import BagError
from .errors import AssignmentError
from .nav2_map import INFLATED_SUFFIX, save_run_maps
from .ros_bag import Storage, check_bag_path, rosbags_problem
from .ros_cells import CELL_VALUES
from .run_bag import RunBag

__all__ = ["DEFAULT_BAG_NAME", "DEFAULT_MAP_PREFIX", "RosOutputError", "RosOutputs", "add_ros_options"]

DEFAULT_BAG_NAME = "run"
DEFAULT_MAP_PREFIX = "map"
_ROS2_FILE_SUFFIXES = (".mcap", ".db3")

ScanHook = Callable[[int, Any, Any], None]


class RosOutputError(AssignmentError, ValueError):
    """An option of the ROS outputs is wrong, or an output cannot be written; the message says which and why."""


def add_ros_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("ROS outputs")
    group.add_argument(
        "--bag",
        nargs="?",
        const=True,
        type=Path,
        metavar="OUT",
        help=f"write a bag of the run: a ROS 2 bag folder, or a ROS 1 bag if OUT ends in .bag "
        f"(default OUT: <out>/{DEFAULT_BAG_NAME}); needs rosbags",
    )
    group.add_argument("--storage", choices=("mcap", "sqlite3"), help="the ROS 2 bag's storage (default: mcap)")
    group.add_argument(
        "--values",
        choices=CELL_VALUES,
        help="the bag's cell values: ROS's (free 0, occupied 100, unknown -1, C-space 99; the default) "
        "or the course's raw ones",
    )
    group.add_argument(
        "--save-map",
        nargs="?",
        const=True,
        type=Path,
        metavar="PREFIX",
        help=f"write PREFIX.pgm/.yaml and PREFIX{INFLATED_SUFFIX}.pgm/.yaml as nav2's map_saver_cli does "
        f"(default PREFIX: <out>/{DEFAULT_MAP_PREFIX})",
    )


class RosOutputs:
    """The ROS outputs a command line asks for, checked; a scan hook for the run, then ``write``."""

    def __init__(
        self, case: Case, bag: Path | None, storage: Storage, recorder: RunBag | None, map_prefix: Path | None
    ):
        self.case = case
        self.bag = bag
        self.storage = storage
        self.recorder = recorder
        self.map_prefix = map_prefix

    @classmethod
    def from_args(cls, args: argparse.Namespace, case: Case, out: Path) -> RosOutputs:
        """Check the options (raising ``RosOutputError``); ``out`` is the folder of the run's maps."""
        if args.bag is None:
            for flag, value in (("--storage", args.storage), ("--values", args.values)):
                if value is not None:
                    raise RosOutputError(f"{flag}: applies to --bag, which is not given")
            bag, recorder = None, None
            storage: Storage = "mcap"
        else:
            bag = out / DEFAULT_BAG_NAME if args.bag is True else args.bag
            storage = _storage(bag, args.storage)
            problem = rosbags_problem()
            if problem:
                raise RosOutputError(f"--bag: {problem}")
            try:
                if not _in_folder(bag, out):  # the maps' folder is made with the maps
                    check_bag_path(bag, storage, overwrite=True)
                recorder = RunBag(case, args.values or "ros")
            except (BagError, ValueError) as error:
                raise RosOutputError(f"--bag: {error}") from None
        map_prefix = None
        if args.save_map is not None:
            map_prefix = out / DEFAULT_MAP_PREFIX if args.save_map is True else args.save_map
            if not _in_folder(map_prefix, out) and not map_prefix.parent.is_dir():
                raise RosOutputError(f"--save-map: folder {map_prefix.parent} does not exist; create it first")
        return cls(case, bag, storage, recorder, map_prefix)

    def hook(self, also: ScanHook) -> ScanHook:
        """The run's ``on_scan``: ``also``, then the bag's recorder if there is one."""
        recorder = self.recorder
        if recorder is None:
            return also

        def on_scan(index: int, grid_map: Any, update: Any) -> None:
            also(index, grid_map, update)
            recorder.on_scan(index, grid_map, update)

        return on_scan

    def write(self, cells: np.ndarray, inflated: np.ndarray) -> list[str]:
        """Write what was asked for; one line per output to tell the user. Raises ``RosOutputError``."""
        lines = []
        params = self.case.params
        origin = (params.origin_x, params.origin_y, params.origin_yaw)
        if self.map_prefix is not None:
            try:
                plain, grown = save_run_maps(self.map_prefix, cells, inflated, params.resolution, origin)
            except (OSError, ValueError) as error:
                raise RosOutputError(f"--save-map: cannot write {self.map_prefix}.*: {error}") from None
            lines.append(f"nav2 map files: {plain.yaml} ({plain.image.name}), {grown.yaml} ({grown.image.name})")
        if self.recorder is not None and self.bag is not None:
            try:
                summary = self.recorder.write(self.bag, self.storage, cells, inflated)
            except (BagError, OSError) as error:
                raise RosOutputError(f"--bag: {error}") from None
            count = sum(summary.messages.values())
            kind = "ROS 1 bag" if self.storage == "rosbag1" else f"ROS 2 bag ({self.storage})"
            line = f"{kind}: {self.bag} ({count} messages, {summary.messages['/map']} on /map)"
            if summary.left_out:
                first = summary.left_out[0]
                line += (
                    f"; {len(summary.left_out)} updates left out, not well-formed rectangles of the map "
                    f"(first: scan {first.scan}: {first.reason})"
                )
            lines.append(line)
        return lines


def _in_folder(path: Path, folder: Path) -> bool:
    return path.parent.resolve() == folder.resolve()


def _storage(bag: Path, chosen: str | None) -> Storage:
    if bag.suffix == ".bag":
        if chosen is not None:
            raise RosOutputError(f"--storage: applies to a ROS 2 bag, and {bag} (ending in .bag) is a ROS 1 bag")
        return "rosbag1"
    if bag.suffix in _ROS2_FILE_SUFFIXES:
        raise RosOutputError(
            f"--bag: {bag}: a ROS 2 bag is a folder, which holds the {bag.suffix} file; "
            f"give the folder's name without {bag.suffix}"
        )
    return "sqlite3" if chosen == "sqlite3" else "mcap"
