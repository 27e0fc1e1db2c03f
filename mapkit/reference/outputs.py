"""A case's expected outputs, computed with the vectorized reference (``mapkit.reference.fast``)."""

from __future__ import annotations

from mapkit.core.case import Case
from mapkit.core.expected import Expected
from mapkit.reference.fast import build_reference_maps

__all__ = ["compute_expected"]


def compute_expected(case: Case) -> Expected:
    """The reference's E-level, C-level and inflated maps and touched bounds for ``case``."""
    maps = build_reference_maps(case.records, case.params)
    return Expected(maps.e_map, maps.c_map, maps.inflated, maps.touched_bounds)
