"""The simulator's command line.

    python -m scripts.simulate WORLD [-o OUT.txt] [--twin TWIN.txt] [--bag OUT.bag]
        [--ros2-bag DIR [--storage sqlite3|mcap]] [--seed N] [--duration S] [--beams N] [--angle-min A]
        [--angle-max A] [--range-min R] [--range-max R] [--noise SIGMA] [--dropout P] [--nan-rate P]
        [--angle-noise SIGMA] [--too-close RULE] [--mount X,Y,YAW] [--odom-rate HZ] [--scan-rate HZ]
        [--waypoints "x,y x,y ..."]

WORLD is a world file, a map_server map (``.yaml``, give ``--waypoints``)
or the name of a ready world (``square_room``, ``office``, ``corridor``,
``cluttered_lab``, and those of ``worlds/noisy`` with glass, mirrors and
movers, such as ``busy_hall``). Without ``-o`` or a bag the course log goes
to standard output. ``--twin`` also writes the run's noise-free twin: the
same trajectory in the world without its movers, its glass and mirrors
solid, and the laser without noise. Exit codes: 0 done, 1 an output could
not be written, 2 bad input (one ``error:`` line on standard error).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn, get_args

from .errors import SimulatorError
from .outputs import BagStorage, BagWriteError, log_text, write_recording_bag, write_text_log
from .scan_model import ConfigError, Mount, ScanConfig, TooClose
from .simulation import OdomConfig, SimulationError, simulate, simulate_twin
from .trajectory import TrajectoryError, WaypointPath
from .world import NOISY_WORLDS_DIR, WORLDS_DIR, WorldError, find_world, load_world

__all__ = ["build_parser", "main", "parse_mount", "parse_waypoints"]

# The ScanConfig field each flag sets, so that a bad value is reported by its flag.
_SCAN_FLAGS = {
    "beams": "--beams",
    "angle_min": "--angle-min",
    "angle_max": "--angle-max",
    "range_min": "--range-min",
    "range_max": "--range-max",
    "noise": "--noise",
    "dropout": "--dropout",
    "nan_rate": "--nan-rate",
    "angle_noise": "--angle-noise",
    "too_close": "--too-close",
    "mount": "--mount",
    "rate": "--scan-rate",
}


class UsageError(SimulatorError):
    """The command line is wrong; the message is the one line to show."""


class _Parser(argparse.ArgumentParser):
    # argparse prints usage and exits on a bad argument; main wants one error line and an exit code instead.
    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def parse_waypoints(text: str) -> WaypointPath:
    """``"x,y x,y ..."`` as a waypoint path.

    >>> parse_waypoints("0,0 1.5,-2").points
    ((0.0, 0.0), (1.5, -2.0))
    """
    points = []
    for index, token in enumerate(text.split()):
        parts = token.split(",")
        try:
            x, y = (float(part) for part in parts)
        except ValueError:
            raise UsageError(f"--waypoints: point {index} is {token!r}, expected x,y like 1.5,-0.25") from None
        points.append((x, y))
    if not points:
        raise UsageError('--waypoints: no points; give them as "x,y x,y ..."')
    return WaypointPath(tuple(points))


def parse_mount(text: str) -> Mount:
    """``"x,y,yaw"`` as the laser's mounting offset.

    >>> parse_mount("-0.032,0,0")
    Mount(x=-0.032, y=0.0, yaw=0.0)
    """
    try:
        x, y, yaw = (float(part) for part in text.split(","))
    except ValueError:
        raise UsageError(f"--mount: {text!r} is not x,y,yaw like -0.032,0,0") from None
    return Mount(x, y, yaw)


def build_parser() -> argparse.ArgumentParser:
    ready = ", ".join(sorted(path.stem for path in WORLDS_DIR.glob("*.json")))
    noisy = ", ".join(sorted(path.stem for path in NOISY_WORLDS_DIR.glob("*.json")))
    parser = _Parser(
        prog="python -m scripts.simulate",
        description="Simulate a TurtleBot3-like robot with a 2D LIDAR in a world and record the run.",
        epilog=f"Ready worlds: {ready}. With glass, mirrors or movers: {noisy}.",
    )
    parser.add_argument(
        "world", help="a world file (.json), a map_server map (.yaml, with --waypoints) or the name of a ready world"
    )
    parser.add_argument("-o", "--output", type=Path, help="the course text log to write (default: standard output)")
    parser.add_argument(
        "--twin", type=Path, help="also write the noise-free twin's course log (static world, no laser noise)"
    )
    parser.add_argument("--bag", type=Path, help="also write a ROS 1 bag")
    parser.add_argument("--ros2-bag", type=Path, help="also write a ROS 2 bag directory")
    parser.add_argument("--storage", choices=("sqlite3", "mcap"), help="the ROS 2 bag's storage (default: sqlite3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default: %(default)s)")
    parser.add_argument("--duration", type=float, help="seconds to record (default: until the trajectory ends)")
    parser.add_argument(
        "--waypoints",
        type=parse_waypoints,
        help='"x,y x,y ...": drive these instead of the world\'s trajectory (write --waypoints="-1,0 ..." '
        "when the first number is negative, as argparse takes a leading '-' for an option)",
    )
    laser = parser.add_argument_group("laser (defaults: the course's)")
    laser.add_argument("--beams", type=int, help="beams per scan (90)")
    laser.add_argument("--angle-min", type=float, help="first beam's angle, radians (0)")
    laser.add_argument("--angle-max", type=float, help="last beam's angle, radians (6.28319)")
    laser.add_argument("--range-min", type=float, help="metres (0.12)")
    laser.add_argument("--range-max", type=float, help="metres (3.5)")
    laser.add_argument("--noise", type=float, help="standard deviation of the range noise, metres (0)")
    laser.add_argument("--dropout", type=float, help="probability that a beam reads inf (0)")
    laser.add_argument("--nan-rate", type=float, help="probability that a beam reads nan (0)")
    laser.add_argument("--angle-noise", type=float, help="standard deviation of each beam's direction, radians (0)")
    laser.add_argument(
        "--too-close",
        choices=get_args(TooClose),
        help="what a return below range-min reads (inf; write --too-close=-inf)",
    )
    laser.add_argument(
        "--mount", type=parse_mount, help="the laser's offset on the robot: x,y,yaw (0,0,0; write --mount=-0.03,0,0)"
    )
    laser.add_argument("--scan-rate", type=float, help="scans per second (10)")
    parser.add_argument("--odom-rate", type=float, help="odometry messages per second (30)")
    return parser


def _scan_config(args: argparse.Namespace) -> ScanConfig:
    given: dict[str, Any] = {}
    for name, flag in _SCAN_FLAGS.items():
        value = getattr(args, flag[2:].replace("-", "_"))
        if value is not None:
            given[name] = value
    try:
        return ScanConfig(**given)
    except ConfigError as error:
        raise UsageError(f"{_SCAN_FLAGS.get(error.field, error.field)}: {error.reason}") from None


def _odom_config(args: argparse.Namespace) -> OdomConfig:
    try:
        return OdomConfig() if args.odom_rate is None else OdomConfig(rate=args.odom_rate)
    except ConfigError as error:
        raise UsageError(f"--odom-rate: {error.reason}") from None


def _check_outputs(args: argparse.Namespace) -> None:
    if args.storage is not None and args.ros2_bag is None:
        raise UsageError("--storage: applies to --ros2-bag, which is not given")
    for flag, path in (("-o", args.output), ("--twin", args.twin), ("--bag", args.bag), ("--ros2-bag", args.ros2_bag)):
        if path is not None and str(path) != "-" and not path.parent.is_dir():
            raise UsageError(f"{flag}: folder {path.parent} does not exist")
    for flag, path in (("-o", args.output), ("--twin", args.twin)):
        if path is not None and path.is_dir():
            raise UsageError(f"{flag}: {path} is a folder; give a file name")
    if args.twin is not None and str(args.twin) == "-":
        raise UsageError("--twin: give a file name; standard output is for the run itself")
    # Checked before the run, as the bag writer would only refuse them after it.
    if args.bag is not None and args.bag.suffix != ".bag":
        raise UsageError(f"--bag: {args.bag}: a ROS 1 bag's name must end in .bag")
    if args.ros2_bag is not None and args.ros2_bag.suffix == ".bag":
        raise UsageError(f"--ros2-bag: {args.ros2_bag}: a ROS 2 bag folder's name must not end in .bag")
    for flag, path in (("--bag", args.bag), ("--ros2-bag", args.ros2_bag)):
        if path is not None and os.path.lexists(path):
            raise UsageError(f"{flag}: {path} exists already; remove it or choose another name")


def main(argv: Sequence[str] | None = None) -> int:
    """Exit code 0 on success, 1 when an output could not be written, 2 for bad input."""
    try:
        args = build_parser().parse_args(argv)
    except UsageError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except SystemExit as leaving:  # --help
        return leaving.code if isinstance(leaving.code, int) else 0
    try:
        _check_outputs(args)
        scan_config = _scan_config(args)
        odom_config = _odom_config(args)
        world = load_world(find_world(args.world))
        options: dict[str, Any] = {"odom_config": odom_config, "duration": args.duration}
        if args.twin is None:
            recording, twin = simulate(world, args.waypoints, scan_config, args.seed, **options), None
        else:
            recording, twin = simulate_twin(world, args.waypoints, scan_config, args.seed, **options)
    except (UsageError, WorldError, TrajectoryError, SimulationError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    to_stdout = (args.output is None and args.bag is None and args.ros2_bag is None) or str(args.output) == "-"
    try:
        if to_stdout:
            sys.stdout.write(log_text(recording))
        elif args.output is not None:
            write_text_log(args.output, recording)
    except OSError as error:
        print(f"error: -o: cannot write {args.output}: {error.strerror}", file=sys.stderr)
        return 1
    if twin is not None:
        try:
            write_text_log(args.twin, twin)
        except OSError as error:
            print(f"error: --twin: cannot write {args.twin}: {error.strerror}", file=sys.stderr)
            return 1
    bags: tuple[tuple[str, Path | None, BagStorage], ...] = (
        ("--bag", args.bag, "rosbag1"),
        ("--ros2-bag", args.ros2_bag, args.storage or "sqlite3"),
    )
    for flag, path, storage in bags:
        if path is None:
            continue
        try:
            write_recording_bag(path, recording, storage, scan_config.mount)
        except ModuleNotFoundError as error:
            print(f"error: {flag}: writing bags needs the module {error.name}, which is not installed", file=sys.stderr)
            return 1
        except (BagWriteError, OSError) as error:
            print(f"error: {flag}: {_one_line(str(error))}", file=sys.stderr)
            return 1
    return 0


def _one_line(text: str) -> str:
    return " ".join(text.split())
