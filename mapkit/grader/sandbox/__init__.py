"""The sandbox: run one submission on one case, isolated and limited, and say how the run ended.

``mapkit.grader.sandbox.run.run_in_sandbox`` is the entry point: it takes the
submission's files, a case and the limits, and returns the run. The other
modules are its parts: the jail (``jail``) or the dedicated uid
(``uid_sandbox``, ``uid_claims``), the cgroup, the child that runs inside
(``child``, ``child_limits``), the seccomp filter, the monitor and the
scan watch. The hostile probes of ``python -m mapkit.grader sandbox-check``
use it from above (``mapkit.grader.sandbox_check``).
"""

__all__ = [
    "captured_output",
    "cgroup",
    "child",
    "child_limits",
    "child_pool",
    "errors",
    "jail",
    "limits",
    "monitor",
    "run",
    "run_cpu",
    "scan_watch",
    "seccomp_filter",
    "uid_claims",
    "uid_sandbox",
]
