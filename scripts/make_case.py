"""Write one graded case from a world file, without editing code.

    python -m scripts.make_case WORLD.json --suite hidden --name NAME [--resolution R] [--size WxH]
        [--origin X,Y] [--radius N] [--laser full|half|rear|BEAMS,ANGLE_MIN,ANGLE_MAX] [--seed S]
        [--waypoints "X,Y X,Y ..."] [--duration S] [--noise M] [--odd-ranges SHARE] [--description TEXT]
        [--out testcases] [--force]

The case is made exactly as ``scripts.make_testcases`` makes the course's
(``CaseSpec`` and ``generate_case``): ``OUT/SUITE/NAME/`` with ``case.txt``,
``case.json``, ``description.txt`` and ``expected/`` (a public case also
``scan_changes.json``). The world is a file of the simulator's format
(``scripts.simulate.world``) or the name of a ready world; the robot drives
its trajectory, or ``--waypoints``. Map settings not given are the
course's (0.025 m, 300x300 cells, origin -3.75,-3.75, radius 5), the laser
the course's 90-beam full turn (``--laser full``); ``half`` is 181 beams
from -pi/2 to pi/2, ``rear`` 120 beams from -2.0 to 1.0 rad. The folder is
written whole or not at all; an existing case is replaced only with
``--force``. Bad arguments exit 2 with a message naming the argument.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
from pathlib import Path

from mapkit.core.case import COURSE_PARAMS, MapParams
from scripts.case_dirs import build_case_directory
from scripts.case_specs import CaseSpec
from scripts.errors import ScriptError
from scripts.make_testcases import generate_case
from scripts.simulate import (
    ConfigError,
    ScanConfig,
    SimulationError,
    TrajectoryError,
    WorldError,
    find_world,
    load_world,
)

__all__ = ["LASER_PRESETS", "build_parser", "main", "parse_laser"]

LASER_PRESETS = {
    "full": ScanConfig(),
    "half": ScanConfig(beams=181, angle_min=-math.pi / 2, angle_max=math.pi / 2),
    "rear": ScanConfig(beams=120, angle_min=-2.0, angle_max=1.0),
}
_SIGNED_FLAGS = ("--origin", "--laser", "--waypoints")  # their values may start with a minus sign
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


class ArgumentProblem(ScriptError, ValueError):
    """An argument that parsed but cannot be used; ``flag`` names it."""

    def __init__(self, flag: str, reason: str) -> None:
        super().__init__(f"{flag}: {reason}")


def _numbers(text: str, count: int, example: str, separator: str = ",") -> tuple[float, ...]:
    try:
        values = tuple(float(part) for part in text.split(separator))
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected {example}, not {text!r}")
    return values


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` in cells, e.g. ``300x200``."""
    width, height = _numbers(text.lower(), 2, "WIDTHxHEIGHT in whole cells, e.g. 300x200", separator="x")
    if width != int(width) or height != int(height) or min(width, height) < 1:
        raise argparse.ArgumentTypeError(f"expected whole numbers of cells >= 1, e.g. 300x200, not {text!r}")
    return int(width), int(height)


def parse_origin(text: str) -> tuple[float, float]:
    x, y = _numbers(text, 2, "X,Y in metres, e.g. -3.75,-3.75")
    return x, y


def parse_laser(text: str) -> ScanConfig:
    """A preset (``full``, ``half``, ``rear``) or ``BEAMS,ANGLE_MIN,ANGLE_MAX``."""
    if text in LASER_PRESETS:
        return LASER_PRESETS[text]
    beams, angle_min, angle_max = _numbers(text, 3, f"one of {', '.join(LASER_PRESETS)} or BEAMS,ANGLE_MIN,ANGLE_MAX")
    if beams != int(beams):
        raise argparse.ArgumentTypeError(f"the beam count must be a whole number, not {beams:g}")
    try:
        return ScanConfig(beams=int(beams), angle_min=angle_min, angle_max=angle_max)
    except ConfigError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def parse_waypoints(text: str) -> tuple[tuple[float, float], ...]:
    points = tuple(parse_origin(part) for part in text.split())
    if not points:
        raise argparse.ArgumentTypeError("expected at least one X,Y point")
    return points


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, not {text!r}")
    return value


def _share(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f"expected a share from 0 to 1, not {text!r}")
    return value


def _whole(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, not {text!r}")
    return int(text)


def _name(text: str) -> str:
    if not _SAFE_NAME.fullmatch(text) or text.endswith("."):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a safe folder name: use letters, digits, '_', '-' and '.', starting with a letter or "
            "digit (at most 100 characters)"
        )
    return text


def build_parser() -> argparse.ArgumentParser:
    course = COURSE_PARAMS
    parser = argparse.ArgumentParser(prog="python -m scripts.make_case", description=__doc__.split("\n\n")[0])
    parser.add_argument("world", metavar="WORLD", help="a world file (.json, or a map_server .yaml) or a ready world")
    parser.add_argument("--suite", choices=("public", "hidden"), required=True, help="the suite folder")
    parser.add_argument("--name", type=_name, required=True, help="the case's folder name")
    parser.add_argument("--resolution", type=_positive, default=course.resolution, help="metres a cell")
    parser.add_argument("--size", type=parse_size, help=f"WxH cells (default {course.width}x{course.height})")
    parser.add_argument("--origin", type=parse_origin, help="X,Y of the map's lower-left corner, metres")
    parser.add_argument("--radius", type=_whole, default=course.radius, help="inflation radius, cells")
    parser.add_argument(
        "--laser", type=parse_laser, default=LASER_PRESETS["full"], help="full, half, rear or BEAMS,MIN,MAX"
    )
    parser.add_argument("--seed", type=_whole, default=1, help="the simulation's seed (default 1)")
    parser.add_argument("--waypoints", type=parse_waypoints, help='"X,Y X,Y ..." instead of the world\'s trajectory')
    parser.add_argument("--duration", type=_positive, help="seconds of the run (default: until the trajectory ends)")
    parser.add_argument("--noise", type=float, default=0.0, help="range noise, metres (default 0)")
    parser.add_argument("--odd-ranges", type=_share, default=0.0, help="share of inf/nan/0/limit readings")
    parser.add_argument("--description", help="the case's one line (default: made from the arguments)")
    parser.add_argument("--out", type=Path, default=Path("testcases"), help="the cases' folder (default testcases)")
    parser.add_argument("--force", action="store_true", help="replace an existing case of that name")
    return parser


def _spec(args: argparse.Namespace) -> CaseSpec:
    path = find_world(args.world)
    try:
        world = load_world(path)
    except WorldError as error:
        raise ArgumentProblem("WORLD", str(error)) from None
    if args.waypoints is None and world.trajectory is None:
        raise ArgumentProblem("WORLD", f"{path} has no trajectory; give --waypoints")
    width, height = args.size or (COURSE_PARAMS.width, COURSE_PARAMS.height)
    origin = args.origin or (COURSE_PARAMS.origin_x, COURSE_PARAMS.origin_y)
    params = MapParams("odom", args.resolution, width, height, origin[0], origin[1], 0.0, args.radius)
    try:
        scan = dataclasses.replace(args.laser, noise=args.noise)
    except ConfigError as error:
        raise ArgumentProblem("--noise", error.reason) from None
    laser = f"{scan.beams} beams from {scan.angle_min:.3f} to {scan.angle_max:.3f} rad"
    odd = f", {args.odd_ranges:.0%} odd readings" if args.odd_ranges else ""
    description = args.description or (
        f"{world.name}: a {width}x{height}-cell map of {args.resolution} m at ({origin[0]}, {origin[1]}) with radius "
        f"{args.radius}, a laser of {laser}{odd}."
    )
    return CaseSpec(
        args.name,
        args.suite,
        description,
        str(path),
        args.seed,
        params,
        scan,
        waypoints=args.waypoints,
        duration=args.duration,
        odd_ranges=args.odd_ranges,
    )


def _joined(argv: list[str]) -> list[str]:
    """``--origin -0.6,-0.4`` as ``--origin=-0.6,-0.4``: argparse would take the value for an option."""
    joined: list[str] = []
    values = iter(argv)
    for item in values:
        if item in _SIGNED_FLAGS:
            following = next(values, None)
            joined.append(item if following is None else f"{item}={following}")
        else:
            joined.append(item)
    return joined


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(_joined(sys.argv[1:] if argv is None else argv))
    except SystemExit as stop:
        return int(stop.code or 0)
    try:
        spec = _spec(args)
        final = args.out / spec.suite / spec.name
        if final.exists() and not args.force:
            raise ArgumentProblem("--name", f"{final} exists; give --force to replace it")
        scans = build_case_directory(final, lambda staging: generate_case(spec, staging))
    except ArgumentProblem as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except (SimulationError, TrajectoryError) as error:
        print(f"error: WORLD: the run cannot be simulated: {error}", file=sys.stderr)
        return 2
    print(f"wrote {final}: {scans} scans")
    return 0


if __name__ == "__main__":
    sys.exit(main())
