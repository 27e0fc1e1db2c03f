"""Refuse a new case that repeats a public one: its world, its waypoints, or the poses of its run.

Students have the public cases, so a hidden case that repeats one tests
nothing new. Worlds are compared by their geometry (every wall segment and
circle, in millimetres, up to a shift), waypoints up to a shift too, and
runs by their logged poses: a run most of whose poses lie within a few
centimetres of a public run's (as logged, or both moved to start at zero)
is a repeat.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from mapkit.core.case import LOG_NAME, Case, load_case
from scripts.case_specs import CASES, CaseSpec
from scripts.simulate import WaypointPath, World, find_world, load_world

__all__ = ["POSE_SHARE", "POSE_TOLERANCE", "PublicRuns", "canonical_geometry", "case_poses", "load_public_runs"]

POSE_TOLERANCE = 0.05  # metres
POSE_SHARE = 0.8  # this share of a run's poses near a public run's makes it a repeat
_Geometry = tuple[tuple[tuple[int, ...], ...], tuple[tuple[int, ...], ...]]


def canonical_geometry(world: World) -> _Geometry:
    """The world's segments and circles in whole millimetres, shifted to start at zero, in a fixed order."""
    corners = np.concatenate([world.segments[:, :2], world.segments[:, 2:], world.circles[:, :2]])
    shift = corners.min(axis=0) if len(corners) else np.zeros(2)
    segments = np.rint((world.segments.reshape(-1, 2, 2) - shift) * 1000).astype(np.int64)
    # A segment is the same whichever end it is written from.
    ordered = sorted(tuple(sorted(map(tuple, pair.tolist()))) for pair in segments)
    circles = np.rint(np.column_stack([world.circles[:, :2] - shift, world.circles[:, 2]]) * 1000).astype(np.int64)
    return tuple(tuple(a + b) for a, b in ordered), tuple(sorted(map(tuple, circles.tolist())))


def _canonical_waypoints(points: Sequence[tuple[float, float]]) -> tuple[tuple[int, int], ...]:
    array = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return tuple(map(tuple, np.rint((array - array[0]) * 100).astype(np.int64).tolist()))  # centimetres


def case_poses(case: Case) -> np.ndarray:
    """The logged positions ``(N, 2)`` of a case's scans."""
    return np.array([record.position[:2] for record in case.records], dtype=np.float64).reshape(-1, 2)


def _share_near(poses: np.ndarray, public: np.ndarray, tolerance: float) -> float:
    """The share of ``poses`` within ``tolerance`` of some pose of ``public``."""
    near = np.zeros(len(poses), dtype=bool)
    for start in range(0, len(public), 512):
        block = public[start : start + 512]
        distances = np.hypot(poses[:, None, 0] - block[None, :, 0], poses[:, None, 1] - block[None, :, 1])
        near |= (distances <= tolerance).any(axis=1)
    return float(near.mean()) if len(poses) else 0.0


class PublicRuns(NamedTuple):
    """What the public cases show students: their worlds, waypoints and logged poses."""

    worlds: dict[str, _Geometry]  # world name -> geometry
    waypoints: dict[str, tuple[tuple[int, int], ...]]  # case name -> waypoints
    poses: dict[str, np.ndarray]  # case name -> logged positions

    def world_repeat(self, world: World, waypoints: Sequence[tuple[float, float]]) -> str | None:
        """Why ``world`` with ``waypoints`` repeats a public case, or None."""
        geometry = canonical_geometry(world)
        for name, public in self.worlds.items():
            if geometry == public:
                return f"its world is the public world {name} (the same walls and obstacles)"
        driven = _canonical_waypoints(waypoints)
        for name, public_waypoints in self.waypoints.items():
            if driven == public_waypoints:
                return f"its waypoints are those of the public case {name}"
        return None

    def pose_repeat(self, poses: np.ndarray) -> str | None:
        """Why a run with these logged ``poses`` repeats a public run, or None."""
        for name, public in self.poses.items():
            if not len(poses) or not len(public):
                continue
            shares = (
                _share_near(poses, public, POSE_TOLERANCE),
                _share_near(poses - poses[0], public - public[0], POSE_TOLERANCE),
            )
            if max(shares) >= POSE_SHARE:
                return (
                    f"{max(shares):.0%} of its poses lie within {POSE_TOLERANCE * 100:.0f} cm of the public case "
                    f"{name}'s"
                )
        return None


def _spec_waypoints(spec: CaseSpec, world: World) -> tuple[tuple[float, float], ...]:
    """The waypoints a case drives, as ``simulate_case`` picks them (none for a scripted path)."""
    if spec.waypoints is not None:
        return tuple(spec.waypoints) * spec.laps
    if isinstance(world.trajectory, WaypointPath):
        return tuple(world.trajectory.points) * spec.laps
    return ()


def load_public_runs(testcases: Path, specs: Sequence[CaseSpec] = CASES) -> PublicRuns:
    """The public cases' worlds and waypoints (from ``specs``) and logged poses (from ``testcases/public``)."""
    worlds: dict[str, _Geometry] = {}
    waypoints: dict[str, tuple[tuple[int, int], ...]] = {}
    for spec in specs:
        if spec.suite != "public":
            continue
        world = load_world(find_world(spec.world))
        worlds.setdefault(world.name, canonical_geometry(world))
        points = _spec_waypoints(spec, world)
        if points:
            waypoints[spec.name] = _canonical_waypoints(points)
    poses: dict[str, np.ndarray] = {}
    public = testcases / "public"
    if public.is_dir():
        for folder in sorted(public.iterdir()):
            if (folder / LOG_NAME).is_file():
                poses[folder.name] = case_poses(load_case(folder))
    return PublicRuns(worlds, waypoints, poses)
