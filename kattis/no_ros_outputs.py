"""What the judge gets as ``mapping_assignment.ros_outputs``: the kit writes no bags or map files there.

The runner's ``--bag`` and ``--save-map`` need Pillow (and rosbags), which
the judge's Python does not have. Only the runner's command line imports
them, and the judge's ``main.py`` never calls it, so the package carries
this module under that name instead; asking for either is an error saying why.
"""

from __future__ import annotations

from typing import Any, NoReturn

__all__ = ["RosOutputError", "RosOutputs", "add_ros_options"]

_WHY = "the judge writes no bags or map files: the kit's ROS outputs need Pillow and rosbags"


class RosOutputError(ValueError):
    """Raised for any use of the ROS outputs on the judge."""


def add_ros_options(parser: Any) -> NoReturn:
    raise RosOutputError(_WHY)


class RosOutputs:
    @classmethod
    def from_args(cls, args: Any, case: Any, out: Any) -> NoReturn:
        raise RosOutputError(_WHY)
