"""A computed set against a ground truth on the same grid points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SetComparison:
    """Ours against a truth on grid points inside the state bounds; ``far`` excludes a margin of
    ``margin_cells`` around the true set's boundary (where a grid cannot decide)."""

    points: int
    true_feasible: int
    ours_feasible: int
    false_feasible: int  # ours says feasible, the truth does not
    false_infeasible: int
    far_points: int
    far_false_feasible: int
    far_false_infeasible: int
    worst_cells: int  # the farthest disagreement from the true boundary, in cells (chessboard)

    @property
    def disagreement(self) -> float:
        return (self.false_feasible + self.false_infeasible) / self.points

    def describe(self) -> str:
        return (f"{self.points} points: truth {self.true_feasible} feasible, ours {self.ours_feasible}; "
                f"disagree on {self.disagreement:.2%} (false feasible {self.false_feasible}, false infeasible "
                f"{self.false_infeasible}), at most {self.worst_cells} cell(s) from the true boundary; "
                f"away from it: {self.far_false_feasible} false feasible, {self.far_false_infeasible} false "
                f"infeasible of {self.far_points}")


def compare_sets(ours: np.ndarray, truth: np.ndarray, inside: np.ndarray, margin_cells: int = 2) -> SetComparison:
    """Compare boolean grids (same shape): counts overall and farther than ``margin_cells`` from the
    true set's boundary (in every direction)."""
    from scipy import ndimage

    truth = truth & inside
    ball = np.ones((2 * margin_cells + 1,) * truth.ndim, bool)
    near = ndimage.binary_dilation(truth, ball) & ndimage.binary_dilation(~truth, ball)
    far = inside & ~near
    ff, fi = ours & ~truth & inside, ~ours & truth & inside
    # cells from each point to the nearest point of the other true class
    depth = np.where(truth, ndimage.distance_transform_cdt(truth, "chessboard"),
                     ndimage.distance_transform_cdt(~truth, "chessboard"))
    wrong = ff | fi
    worst = int(depth[wrong].max()) if wrong.any() else 0
    return SetComparison(int(inside.sum()), int(truth.sum()), int((ours & inside).sum()), int(ff.sum()),
                         int(fi.sum()), int(far.sum()), int((ff & far).sum()), int((fi & far).sum()), worst)
