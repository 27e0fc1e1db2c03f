"""The one base of the sandbox's errors: a run cannot be isolated, limited or cleaned up as it must be.

Each part raises its own subclass, whose message says what failed and what
to do: ``SandboxSetupError`` (``mapkit.grader.sandbox.run``: the sandbox
could not be set up, e.g. bubblewrap made no jail or the run's uid could
read the grader's secrets), ``UidSandboxError``
(``mapkit.grader.sandbox.uid_sandbox``: a check or a clean-up of a
dedicated uid did not achieve what it must) and ``IsolationError``
(``mapkit.grader.sandbox.child_limits``, inside the child: a limit or
dropping root failed, so the submission must not run). A caller that only
needs to know that the sandbox did not hold catches ``SandboxError``;
it is one of the grader's errors and a ``RuntimeError``, as every subclass
always was.

The child imports this module inside the jail, so it imports nothing but
``mapkit.grader.errors``, and both are in ``JAIL_KIT_PATHS``
(``mapkit.grader.sandbox.jail``).

>>> from mapkit.grader.errors import GraderError
>>> from mapkit.grader.sandbox.child_limits import IsolationError
>>> issubclass(IsolationError, SandboxError) and issubclass(SandboxError, GraderError)
True
>>> issubclass(SandboxError, RuntimeError)
True
"""

from __future__ import annotations

from mapkit.grader.errors import GraderError

__all__ = ["SandboxError"]


class SandboxError(GraderError, RuntimeError):
    """The sandbox cannot isolate, limit or clean up a run as it must; the message says what failed."""
