"""A case's expected outputs, computed with the vectorized reference (``reference.fast``)."""

from __future__ import annotations

from grader.expected import Expected
from mapping_assignment.case import Case

from .fast import build_reference_maps

__all__ = ["compute_expected"]


def compute_expected(case: Case) -> Expected:
    """The reference's E-level, C-level and inflated maps and touched bounds for ``case``."""
    maps = build_reference_maps(case.records, case.params)
    return Expected(maps.e_map, maps.c_map, maps.inflated, maps.touched_bounds)
