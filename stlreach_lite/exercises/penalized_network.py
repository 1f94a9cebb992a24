"""Notebook 05's exercises: the penalty's push on the five points, what the margin's sample certifies,
and what a query costs. The keys run the loss on five numbers or read a shipped network's settings
and architecture (loaded in a second, no tube, no training)."""

from __future__ import annotations

import math

from .. import neural
from . import close_to, register

#: notebook 05's five states: their true values h and a network's guesses h_theta
FIVE_H = (-0.30, -0.05, 0.02, 0.08, 0.40)
FIVE_GUESS = (-0.25, -0.10, -0.03, 0.12, 0.35)


def _push_on_third(penalty: float = 0.5) -> float:
    """``-dL/dh_theta`` at the third (false-safe) point of the five, with ``lambda = penalty``."""
    import torch

    guess = torch.tensor(FIVE_GUESS, requires_grad=True)
    loss, _, _ = neural.penalised_loss(guess, torch.tensor(FIVE_H), epsilon=0.1, penalty=penalty)
    loss.backward()
    return float(-guess.grad[2])


register(
    "05.1", "On the five points, with lambda = 0.5 instead of 0.05: the push up (-dL/dh_theta) on the third point?",
    key=_push_on_third, compare=close_to(2e-3),
    hint="the push is a sum of two parts, one from each term of the loss: look at the table's 'MSE push' and "
         "'penalty push' columns for the third state. Which of the two scales with lambda, and which stays?",
    explanation="0.12 = 0.02 (MSE, unchanged) + 0.5 / 5 = 0.10 (penalty): ten times the penalty's push at lambda = "
                "0.05, five times the MSE's. Training sums such pushes over every infeasible state below epsilon, so "
                "a heavier lambda lifts h_theta there: the learned set shrinks, false-safe errors fall and "
                "false-unsafe ones rise. The margin delta need not shrink with them: it is set by the single worst "
                "held-out false-safe point.",
    wrong=(0.03, 0.02, 0.1),
)


def _certified_rate() -> float:
    """The false-safe probability that the shipped fast scenario-1 network's margin certifies: the
    smallest eps with (1 - eps)^N <= beta, bounded by ln(1/beta) / N (no violation among N samples)."""
    net = neural.pretrained("either_or", "fast")
    return math.log(1 / net.settings.beta) / net.calibration["N"]


register(
    "05.2", "The shipped fast scenario-1 network's delta leaves none of its N calibration samples false-safe. "
            "At confidence 1 - beta, beta = 1e-6, what false-safe probability epsilon does that certify?",
    key=_certified_rate, compare=close_to(0.02, relative=True),
    hint="read N from net.calibration['N']. With probability (1 - epsilon)^N, N independent samples all miss an "
         "error region of probability epsilon; set that equal to beta and solve for epsilon.",
    explanation="epsilon = ln(1 / beta) / N = 13.8 / N (from (1 - eps)^N <= exp(-eps N) = beta): about 6.9e-4 for "
                "N = 20,000. Not 1 / N: a clean sample of N points only certifies what a small beta allows. It "
                "certifies uniform states and times against the grid tube, not against the exact value function.",
    wrong=(5e-5, 1e-6, 0.0),
)


def _slice_flops() -> float:
    """FLOPs of query (a), the 201 x 201 slice, by the shipped network (multiply-adds counted twice)."""
    net = neural.pretrained("either_or", "fast")
    return 201**2 * net.flops_per_point


register(
    "05.3", "Query (a) evaluates the network on 201 x 201 states. Inputs (t, p_x, p_y, v_x, v_y), four hidden layers "
            "of 128 units, one output; counting a multiply-add as 2 FLOPs: how many FLOPs in all?",
    key=_slice_flops, compare=close_to(0.02, relative=True),
    hint="count the weights of each linear layer (print(net1.model) lists their in and out sizes): one point "
         "costs one multiply-add per weight; then count the states of the slice.",
    explanation="201^2 x 99,840 = 4.0e9 FLOPs: a fraction of a second at tens of GFLOP/s, which is what bounds (a) "
                "and (b). Query (c) is one state, 99,840 FLOPs, microseconds of arithmetic, and takes tens of "
                "microseconds: one call's fixed overhead (PyTorch, Python), which a batch shares among its states.",
    wrong=(201**2 * 49920, 99840, 201**2 * 2 * 4 * 128 * 128),
)
