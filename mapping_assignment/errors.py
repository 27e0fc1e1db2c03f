"""The one base of the students' package's errors: a run, its files or its outputs went wrong.

Each module raises its own subclass, whose message says what went wrong
and what to do: ``MainFileError`` (``submission``: a folder holds no file
to grade, or more than one), ``SubmissionError`` and its
``MissingClassError`` (``submission``: the submission failed, with its
traceback), ``WrongMapError`` (``scan_report``: ``update_map`` returned
something that is not the map), ``RosOutputError`` (``ros_outputs``: an
option or an output of the ROS outputs), ``MapFileError`` (``nav2_map``:
a map's image cannot be read), ``BagError`` (``bag_errors``: a bag cannot
be read or written, with its ``BagProblem``) and, in the kit with the
raytrace stub, ``SegmentDataError`` (``raytrace_check``, kept in the
repository as ``mapkit/student_kit/raytrace_check.py``: its segments file
is missing or damaged). A caller that only needs to know that the kit's
runner could not do its part catches ``AssignmentError``.

The subclasses keep the builtin bases their callers catch (``ValueError``
for files and options that cannot be used), so ``AssignmentError`` itself
derives from ``Exception`` only. This module imports nothing: the runner
imports it inside the grader's jail, and every build that ships the
runner ships it.

>>> from mapping_assignment.nav2_map import MapFileError
>>> issubclass(MapFileError, AssignmentError) and issubclass(MapFileError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["AssignmentError"]


class AssignmentError(Exception):
    """A run of the kit's runner, a file it reads or an output it writes went wrong; the message says what."""
