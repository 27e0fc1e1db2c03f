"""The LIDAR simulator: recorded runs no one has seen, deterministic from a seed.

A world file (see ``world``) holds walls and obstacles and, optionally, a
trajectory; ``simulate`` drives the robot through it and returns a
``scripts.recording.Recording`` of odometry and laser scans, which
``outputs`` writes as the course's text log or as a bag::

    from scripts.simulate import ScanConfig, load_world, simulate

    world = load_world("scripts/worlds/office.json")
    recording = simulate(world, None, ScanConfig(noise=0.01), seed=7)

A world's glass and mirrors (``surfaces``) and movers (``movers``) and the
laser's range noise, jitter, dropouts and nan make a noisy run;
``simulate_twin`` records it together with its noise-free twin.

The command line is ``python -m scripts.simulate`` (see ``cli``).
"""

from .movers import Mover, footprint_cells
from .outputs import BagStorage, BagWriteError, log_text, write_recording_bag, write_text_log
from .raycast import cast_rays
from .scan_model import COURSE_SCAN, ConfigError, Mount, ScanConfig
from .simulation import COURSE_ODOM, DEFAULT_START_NS, OdomConfig, SimulationError, TwinRuns, simulate, simulate_twin
from .surfaces import Surface, SurfaceKind
from .trajectory import (
    TURTLEBOT3_LIMITS,
    DriveLimits,
    PathSample,
    ScriptedPath,
    Trajectory,
    TrajectoryError,
    WaypointPath,
    plan_motion,
)
from .world import (
    NOISY_WORLDS_DIR,
    WORLDS_DIR,
    World,
    WorldError,
    find_world,
    load_world,
    static_world,
    world_from_json,
)

__all__ = [
    "COURSE_ODOM",
    "COURSE_SCAN",
    "DEFAULT_START_NS",
    "NOISY_WORLDS_DIR",
    "TURTLEBOT3_LIMITS",
    "WORLDS_DIR",
    "BagStorage",
    "BagWriteError",
    "ConfigError",
    "DriveLimits",
    "Mount",
    "Mover",
    "OdomConfig",
    "PathSample",
    "ScanConfig",
    "ScriptedPath",
    "SimulationError",
    "Surface",
    "SurfaceKind",
    "Trajectory",
    "TrajectoryError",
    "TwinRuns",
    "WaypointPath",
    "World",
    "WorldError",
    "cast_rays",
    "find_world",
    "footprint_cells",
    "load_world",
    "log_text",
    "plan_motion",
    "simulate",
    "simulate_twin",
    "static_world",
    "world_from_json",
    "write_recording_bag",
    "write_text_log",
]
