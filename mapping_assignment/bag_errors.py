"""The one exception the bag tools raise, with what went wrong as a typed reason.

Reading and writing bags fails in a handful of ways a user can fix (wrong
path, wrong topic, a bag cut short by a crash); each is a ``BagProblem`` so
that callers and tests can tell them apart without matching message text,
while the message itself names the bag and says what to do.
"""

from __future__ import annotations

import enum
import os
from pathlib import Path

from .errors import AssignmentError

__all__ = ["BagError", "BagProblem"]


class BagProblem(enum.Enum):
    NOT_FOUND = "not found"
    UNREADABLE = "unreadable"  # there, but the operating system refuses to read it
    NOT_A_BAG = "not a bag"
    BAD_NAME = "bad name"  # a ROS 1 bag must end in .bag, a ROS 2 bag folder must not
    MISSING_TOPIC = "missing topic"
    WRONG_TYPE = "wrong message type"
    EMPTY = "empty"
    NO_PAIRS = "no scans paired"
    CORRUPT = "corrupt"
    EXISTS = "exists"
    BAD_RECORDING = "bad recording"


class BagError(AssignmentError):
    """A bag could not be read or written; ``str(err)`` starts with the bag's path.

    >>> err = BagError(BagProblem.EMPTY, "run.bag", "holds no messages; record the run again")
    >>> err.problem, str(err)
    (<BagProblem.EMPTY: 'empty'>, 'run.bag: holds no messages; record the run again')
    """

    def __init__(self, problem: BagProblem, path: str | os.PathLike[str], detail: str) -> None:
        super().__init__(f"{Path(path)}: {detail}")
        self.problem = problem
        self.path = Path(path)
