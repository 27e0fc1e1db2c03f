"""The rules of the noise level, in one place (to be folded into ``grader.config``).

Per noisy case the final map is compared with the truth, the C-level
reference map of the case's noise-free twin (``grader.noise_score``):

* a predicted occupied cell is right when a true occupied cell lies within
  ``NEAR_CELLS`` cells of it (in x and in y: the 3 x 3 block around it for
  1), and a true occupied cell is found when a predicted one lies as near;
  precision, recall and F1 follow;
* also reported: the share of true free cells mapped free, and how many
  cells a mover passed through are left occupied.

Points: ``NOISE_POINTS_PER_CASE`` at or above the counting reference's F1
minus ``FULL_POINTS_MARGIN``, none at or below the F1 of the exact
(E/C) reference run on the noisy data, linear in between. A case is only
fit for the level when its naive F1 is at least ``MIN_F1_GAP`` below the
counting reference's.
"""

from __future__ import annotations

__all__ = ["FULL_POINTS_MARGIN", "MIN_F1_GAP", "NEAR_CELLS", "NOISE_POINTS_PER_CASE"]

NOISE_POINTS_PER_CASE = 10
NEAR_CELLS = 1
FULL_POINTS_MARGIN = 0.02
MIN_F1_GAP = 0.15
