"""Procedural worlds for new hidden cases: rooms, corridors, bends and offices around a map window.

``kinds`` draws the worlds, ``layout`` holds what they are drawn from,
``candidates`` turns (seed, index) into a case specification with its
world, and ``repeats`` refuses a case that repeats a public world or run.
"""

from .candidates import LASERS, Candidate, EdgeCoverage, Refusal, draw_candidate, edge_coverage
from .kinds import KINDS

__all__ = ["KINDS", "LASERS", "Candidate", "EdgeCoverage", "Refusal", "draw_candidate", "edge_coverage"]
