"""The one base of the LIDAR simulator's errors: a world, a setting or a run cannot be simulated or written.

Each module raises its own subclass, whose message names the file, the
field or the flag and what to change: ``WorldError`` (``world``: a world
file), ``ConfigError`` (``scan_model``: a laser setting out of its range),
``TrajectoryError`` (``trajectory``: a path the robot cannot follow),
``SimulationError`` (``simulation``: the run cannot be simulated as asked),
``BagWriteError`` (``outputs``: the bag writer refused or failed) and
``UsageError`` (``cli``: the command line is wrong). A caller that only
needs to know that the simulator could not record the run catches
``SimulatorError``, one of the data tools' errors
(``scripts.errors.ScriptError``).

The subclasses keep the builtin bases their callers catch (most are
``ValueError``), so ``SimulatorError`` adds none.

>>> from scripts.errors import ScriptError
>>> from scripts.simulate.world import WorldError
>>> issubclass(WorldError, SimulatorError) and issubclass(SimulatorError, ScriptError)
True
>>> issubclass(WorldError, ValueError)
True
"""

from __future__ import annotations

from scripts.errors import ScriptError

__all__ = ["SimulatorError"]


class SimulatorError(ScriptError):
    """The simulator cannot record or write the run as asked; the message says what to change."""
