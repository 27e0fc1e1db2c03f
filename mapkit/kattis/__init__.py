"""What the Kattis problem package of the mapping assignment holds: the judge's programs.

The builder, ``python -m mapkit.shipping.kattis_build``, assembles
``dist/kattis/mapping/`` from the graded cases of ``testcases/``, the kit's
runner and the grader's scoring rules (see ``mapkit/kattis/README.md``).
These modules are what runs on the judge: ``main`` (the entry point a
student's ``mapping.py`` runs under), ``input_validator``,
``output_validator``, and what they share: the test case input
(``case_input``), the text the report ``main`` writes travels as
(``report_text``; the report itself is ``mapkit.core.run_facts``'s frames)
and how a report is scored (``judging``).
"""

__all__ = [
    "case_input",
    "errors",
    "input_validator",
    "judging",
    "main",
    "no_pictures",
    "output_validator",
    "report_text",
]
