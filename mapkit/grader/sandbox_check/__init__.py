"""``python -m mapkit.grader sandbox-check``: hostile probes run in this environment's sandbox, and what held.

``check`` runs the rows and prints the table; ``channels`` holds the rows
for the channels between runs and what staff read, which grade through the
judge as a class run does; ``probes`` holds the hostile submissions. It is
an application of the sandbox, not a part of it: nothing of a grading run
imports it.
"""

__all__ = ["channels", "check", "probes"]
