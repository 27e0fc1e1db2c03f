"""The simulated laser: which beams it casts, and how a true distance becomes a reported range.

The defaults are the course's recordings (a TurtleBot3's LDS-01 in
Gazebo): 90 beams over a full turn from angle 0, ranges 0.12 to 3.5 m, 10
scans a second, no noise. Every float of the message is float32, as it is
in ``sensor_msgs/LaserScan``; the course's angle_max is the LDS model's
``6.28319`` rounded to float32 (6.28318977356), and its increment is that
divided by 89 and rounded again (0.07059764117), not 2π/89.

A true distance ``d`` (``inf`` when the beam hits nothing) becomes a range:
``d + noise`` with Gaussian noise of ``noise`` metres, then ``inf`` if that
is beyond ``range_max``, and the ``too_close`` rule if it is below
``range_min``: ``"inf"`` (the default: the course's scans hold only ranges
within limits or ``inf``), ``"-inf"`` (REP 117's "too close"), ``"nan"``,
``"zero"`` (what a real LDS-01 driver sends) or ``"keep"`` (the measured
distance, never negative). Finally each beam independently reads ``nan``
with probability ``nan_rate`` or drops out to ``inf`` with probability
``dropout``.

``angle_noise`` (radians) jitters the direction each beam is cast in,
independently per beam and scan, while the scan still reports the nominal
angles: vibration and encoder jitter. ``noise_free()`` is the same laser
without any of these, for a run's twin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple, get_args

import numpy as np

from scripts.recording import ScanValues

from .errors import SimulatorError

__all__ = [
    "COURSE_ANGLE_MAX",
    "COURSE_SCAN",
    "ConfigError",
    "Mount",
    "ScanConfig",
    "TooClose",
    "beam_angles",
    "measure",
    "scan_header",
]

COURSE_ANGLE_MAX = 6.28319  # the TurtleBot3 LDS-01 Gazebo model's max_angle

TooClose = Literal["inf", "-inf", "nan", "zero", "keep"]


class ConfigError(SimulatorError, ValueError):
    """A setting is out of its range; ``field`` names it, so a CLI can name its flag instead."""

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}")
        self.field = field
        self.reason = reason


class Mount(NamedTuple):
    """Where the laser sits on the robot, in the robot's frame (metres, radians)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


@dataclass(frozen=True)
class ScanConfig:
    """The laser; the defaults are the course's. ``delay_ns`` is how long after an odometry message a scan is stamped.

    >>> ScanConfig(beams=0)
    Traceback (most recent call last):
    ...
    scripts.simulate.scan_model.ConfigError: beams: must be a whole number >= 1, not 0
    """

    beams: int = 90
    angle_min: float = 0.0
    angle_max: float = COURSE_ANGLE_MAX
    range_min: float = 0.12
    range_max: float = 3.5
    noise: float = 0.0  # standard deviation of the range noise, metres
    dropout: float = 0.0  # probability that a beam reads inf
    nan_rate: float = 0.0  # probability that a beam reads nan
    angle_noise: float = 0.0  # standard deviation of each beam's direction, radians
    too_close: TooClose = "inf"
    mount: Mount = field(default_factory=Mount)
    rate: float = 10.0  # scans per second
    delay_ns: int = 2_000_000  # up to 10 ms keeps every scan in the course's pairing
    frame: str = "base_scan"

    def __post_init__(self) -> None:
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 1:
            raise ConfigError("beams", f"must be a whole number >= 1, not {self.beams!r}")
        numbers = ("angle_min", "angle_max", "range_min", "range_max", "noise", "dropout", "nan_rate", "angle_noise")
        for name in (*numbers, "rate"):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(name, f"must be a finite number, not {getattr(self, name)!r}")
        if self.beams > 1 and self.angle_max <= self.angle_min:
            raise ConfigError("angle_max", f"must be above angle_min ({self.angle_min}), not {self.angle_max}")
        if self.beams == 1 and self.angle_max != self.angle_min:
            raise ConfigError("angle_max", f"must equal angle_min ({self.angle_min}) for a single beam")
        if self.range_min < 0:
            raise ConfigError("range_min", f"must be >= 0, not {self.range_min}")
        if self.range_max <= self.range_min:
            raise ConfigError("range_max", f"must be above range_min ({self.range_min}), not {self.range_max}")
        for name in ("noise", "angle_noise"):
            if getattr(self, name) < 0:
                raise ConfigError(name, f"must be >= 0, not {getattr(self, name)}")
        for name in ("dropout", "nan_rate"):
            if not 0 <= getattr(self, name) <= 1:
                raise ConfigError(name, f"must be a probability from 0 to 1, not {getattr(self, name)}")
        if self.dropout + self.nan_rate > 1:
            raise ConfigError("dropout", f"dropout + nan_rate must be at most 1, not {self.dropout + self.nan_rate}")
        if self.too_close not in get_args(TooClose):
            raise ConfigError("too_close", f"must be one of {', '.join(get_args(TooClose))}, not {self.too_close!r}")
        if len(self.mount) != 3 or not all(math.isfinite(value) for value in self.mount):
            raise ConfigError("mount", f"must be three finite numbers x, y, yaw, not {self.mount!r}")
        if self.rate <= 0:
            raise ConfigError("rate", f"must be positive, not {self.rate}")
        if isinstance(self.delay_ns, bool) or not isinstance(self.delay_ns, int) or self.delay_ns < 0:
            raise ConfigError("delay_ns", f"must be a whole number of nanoseconds >= 0, not {self.delay_ns!r}")
        if not self.frame:
            raise ConfigError("frame", "must not be empty")

    def noise_free(self) -> ScanConfig:
        """This laser without range noise, dropouts, nan or angular jitter.

        >>> ScanConfig(noise=0.05, nan_rate=0.1, beams=4).noise_free() == ScanConfig(beams=4)
        True
        """
        return replace(self, noise=0.0, dropout=0.0, nan_rate=0.0, angle_noise=0.0)


COURSE_SCAN = ScanConfig()


def _float32(value: float) -> float:
    return float(np.float32(value))


def scan_header(config: ScanConfig) -> ScanValues:
    """The seven numbers every scan carries, each rounded to float32.

    >>> scan_header(ScanConfig())
    ScanValues(angle_min=0.0, angle_max=6.28318977355957, angle_increment=0.07059764117002487, \
time_increment=0.0, scan_time=0.0, range_min=0.11999999731779099, range_max=3.5)
    """
    increment = (config.angle_max - config.angle_min) / (config.beams - 1) if config.beams > 1 else 0.0
    return ScanValues(
        _float32(config.angle_min),
        _float32(config.angle_max),
        _float32(increment),
        0.0,
        0.0,
        _float32(config.range_min),
        _float32(config.range_max),
    )


def beam_angles(config: ScanConfig) -> np.ndarray:
    """Each beam's angle in the laser's frame, from the float32 numbers a reader of the scan sees."""
    header = scan_header(config)
    return header.angle_min + np.arange(config.beams) * header.angle_increment


def measure(distances: np.ndarray, config: ScanConfig, rng: np.random.Generator) -> np.ndarray:
    """The float32 ranges a scan reports for the true ``distances``; draws 2 numbers per beam from ``rng``.

    >>> rng = np.random.default_rng(0)
    >>> measure(np.array([2.0, 0.05, 9.0, np.inf]), ScanConfig(beams=4, angle_max=1.0), rng).tolist()
    [2.0, inf, inf, inf]
    """
    distances = np.asarray(distances, dtype=np.float64)
    # Always draw both, so that changing one setting leaves the other draws as they were.
    noise = rng.standard_normal(distances.shape) * config.noise
    pick = rng.random(distances.shape)
    header = scan_header(config)
    measured = distances + noise
    ranges = np.where(measured > header.range_max, np.inf, measured)
    too_close = measured < header.range_min
    if config.too_close == "keep":
        ranges = np.where(too_close, np.maximum(measured, 0.0), ranges)
    else:
        value = {"inf": np.inf, "-inf": -np.inf, "nan": np.nan, "zero": 0.0}[config.too_close]
        ranges = np.where(too_close, value, ranges)
    ranges = np.where(pick < config.nan_rate, np.nan, ranges)
    dropped = (pick >= config.nan_rate) & (pick < config.nan_rate + config.dropout)
    ranges = np.where(dropped, np.inf, ranges)
    return ranges.astype(np.float32)
