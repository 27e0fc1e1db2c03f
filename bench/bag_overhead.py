"""What ``--bag`` adds to a run: the runner's ``main`` on one case, with and without writing the bag.

Both sides are what ``make run`` runs, less the interpreter's start: load
the readable reference, run every scan and the inflation, draw the two
PNGs; the bag side also records the run and writes its mcap bag. Rounds
alternate the two sides, so that load from elsewhere slows both alike. The
output goes to a scratch folder; the runner's summary lines are dropped.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import NamedTuple

from mapping_assignment.run_command import main

from .errors import BenchError
from .reference_speed import READABLE_REFERENCE
from .timing import Timing, time_alternating

__all__ = ["BAG_TARGET", "BagOverhead", "BagOverheadError", "measure_bag_overhead"]

BAG_TARGET = 0.30  # the limit: the bag adds at most 30 % to the run


class BagOverheadError(BenchError, RuntimeError):
    """A run of the runner failed; the message holds what it printed."""


class BagOverhead(NamedTuple):
    case: Path
    plain: Timing  # maps only
    with_bag: Timing
    bag_bytes: int

    @property
    def added(self) -> float:
        """The bag's time as a fraction of the plain run's (medians)."""
        return self.with_bag.median / self.plain.median - 1


def _run(argv: list[str]) -> None:
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
        code = main(argv)
    if code != 0:
        raise BagOverheadError(f"python -m mapping_assignment {' '.join(argv)} exited {code}:\n{printed.getvalue()}")


def measure_bag_overhead(case: Path, rounds: int, scratch: Path) -> BagOverhead:
    """Time the readable reference through the runner on ``case``, without and with ``--bag``."""
    common = [str(case), "--mapping", str(READABLE_REFERENCE)]
    plain_out, bag_out = scratch / "bag_overhead_plain", scratch / "bag_overhead_bag"
    plain, with_bag = time_alternating(
        [
            lambda: _run([*common, "--out", str(plain_out)]),
            lambda: _run([*common, "--out", str(bag_out), "--bag"]),  # the default: bag_out/run/
        ],
        rounds,
    )
    size = sum(path.stat().st_size for path in (bag_out / "run").iterdir())
    return BagOverhead(case, plain, with_bag, size)
