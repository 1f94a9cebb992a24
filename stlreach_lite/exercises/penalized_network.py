"""Notebook 06's exercises: the penalised loss built from scratch (06.1, judged against
:func:`stlreach_lite.neural.penalised_loss` on batches the student does not see), the penalty's push on
the five points, what the margin's sample certifies, and what a query costs. The keys run the loss on
a few numbers or read a shipped network's settings and architecture (loaded in a second, no tube, no
training)."""

from __future__ import annotations

import math

import numpy as np

from .. import neural
from . import close_to, register, register_function

#: notebook 06's five states: their true values h and a network's guesses h_theta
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
    "06.2", "On the five points, with lambda = 0.5 instead of 0.05: the push up (-dL/dh_theta) on the third point?",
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
    smallest p with (1 - p)^N <= beta, bounded by ln(1/beta) / N (no violation among N samples)."""
    net = neural.pretrained("either_or", "fast")
    return math.log(1 / net.settings.beta) / net.calibration["N"]


register(
    "06.3", "The shipped fast scenario-1 network's delta leaves none of its N calibration samples false-safe. "
            "At confidence 1 - beta, beta = 1e-6, what false-safe probability p does that certify?",
    key=_certified_rate, compare=close_to(0.02, relative=True),
    hint="read N from net.calibration['N']. With probability (1 - p)^N, N independent samples all miss an "
         "error region of probability p; set that equal to beta and solve for p.",
    explanation="p = ln(1 / beta) / N = 13.8 / N (from (1 - p)^N <= exp(-p N) = beta): about 6.9e-4 for "
                "N = 20,000. Not 1 / N: a clean sample of N points only certifies what a small beta allows. It "
                "certifies uniform states and times against the grid tube, not against the exact value function.",
    wrong=(5e-5, 1e-6, 0.0),
)


def _slice_flops() -> float:
    """FLOPs of query (a), the 201 x 201 slice, by the shipped network (multiply-adds counted twice)."""
    net = neural.pretrained("either_or", "fast")
    return 201**2 * net.flops_per_point


register(
    "06.4", "Query (a) evaluates the network on 201 x 201 states. Inputs (t, p_x, p_y, v_x, v_y), four hidden layers "
            "of 128 units, one output; counting a multiply-add as 2 FLOPs: how many FLOPs in all?",
    key=_slice_flops, compare=close_to(0.02, relative=True),
    hint="count the weights of each linear layer (print(net1.model) lists their in and out sizes): one point "
         "costs one multiply-add per weight; then count the states of the slice.",
    explanation="201^2 x 99,840 = 4.0e9 FLOPs: a fraction of a second at tens of GFLOP/s, which is what bounds (a) "
                "and (b). Query (c) is one state, 99,840 FLOPs, microseconds of arithmetic, and takes tens of "
                "microseconds: one call's fixed overhead (PyTorch, Python), which a batch shares among its states.",
    wrong=(201**2 * 49920, 99840, 201**2 * 2 * 4 * 128 * 128),
)


# 06.1 · Build it: the penalised loss of eq. (loss_function) ------------------------------------

def penalised_loss(h_theta, h, epsilon, lam):
    """The teacher's eq. (loss_function) on a batch: MSE plus lambda times the mean of the one-sided
    penalty, which acts where the truth is infeasible (h > 0) and the guess is below epsilon."""
    import torch

    mse = torch.mean((h_theta - h) ** 2)
    penalty = torch.mean((h > 0).float() * torch.relu(epsilon - h_theta))
    return mse + lam * penalty


def _library_loss(h_theta, h, epsilon, lam):
    """The library's loss, the one :func:`stlreach_lite.neural.train` minimises (a scalar tensor)."""
    return neural.penalised_loss(h_theta, h, epsilon=epsilon, penalty=lam)[0]


def _loss_cases() -> list[tuple]:
    """The five points, a batch with no infeasible point, and random batches (float32 tensors, as in
    training): true values around the boundary, guesses near them, several epsilon and lambda."""
    import torch

    tensor = lambda values: torch.tensor(np.asarray(values), dtype=torch.float32)  # noqa: E731
    cases = [(tensor(FIVE_GUESS), tensor(FIVE_H), 0.1, 0.05),
             (tensor([-0.4, -0.2, -0.05]), tensor([-0.3, -0.25, -0.01]), 0.1, 0.05)]
    rng = np.random.default_rng(541)
    for n, epsilon, lam in ((16, 0.1, 0.05), (64, 0.2, 0.5), (257, 0.05, 2.0), (1000, 0.1, 0.05)):
        h = rng.uniform(-0.5, 0.5, n)
        cases.append((tensor(h + rng.normal(0.0, 0.15, n)), tensor(h), epsilon, lam))
    return cases


def _describe_loss_case(case) -> str:
    h_theta, h, epsilon, lam = case
    return (f"a batch of {len(h)} points, {int((h > 0).sum())} of them infeasible (h > 0), "
            f"epsilon = {epsilon:g}, lambda = {lam:g}")


def _penalty_pushes_down(h_theta, h, epsilon, lam):
    """Wrong: the hinge the other way round, max(0, h_theta - epsilon): it lowers guesses above epsilon."""
    import torch

    return torch.mean((h_theta - h) ** 2) + lam * torch.mean((h > 0).float() * torch.relu(h_theta - epsilon))


def _deepreach_sign(h_theta, h, epsilon, lam):
    """Wrong: the sign of DeepReach's value (negative on the set to avoid): on h < 0 push h_theta below -epsilon."""
    import torch

    return torch.mean((h_theta - h) ** 2) + lam * torch.mean((h < 0).float() * torch.relu(h_theta + epsilon))


def _indicator_on_feasible(h_theta, h, epsilon, lam):
    """Wrong: the indicator on h < 0, the feasible states, where the penalty should never act."""
    import torch

    return torch.mean((h_theta - h) ** 2) + lam * torch.mean((h < 0).float() * torch.relu(epsilon - h_theta))


def _mean_over_infeasible_only(h_theta, h, epsilon, lam):
    """Wrong: the penalty averaged over the infeasible points only, not over the batch."""
    import torch

    infeasible = h > 0
    return torch.mean((h_theta - h) ** 2) + lam * torch.mean(torch.relu(epsilon - h_theta[infeasible]))


def _summed_penalty(h_theta, h, epsilon, lam):
    """Wrong: the penalty summed over the batch while the MSE is a mean."""
    import torch

    return torch.mean((h_theta - h) ** 2) + lam * torch.sum((h > 0).float() * torch.relu(epsilon - h_theta))


def _no_lambda(h_theta, h, epsilon, lam):
    """Wrong: lambda forgotten, the penalty at full weight."""
    import torch

    return torch.mean((h_theta - h) ** 2) + torch.mean((h > 0).float() * torch.relu(epsilon - h_theta))


register_function(
    "06.1", "Write eq. (loss_function): penalised_loss(h_theta, h, epsilon, lam) -> the loss of a batch (a "
            "scalar tensor): the mean squared error plus lambda times the mean of 1{h > 0} max(0, epsilon - h_theta).",
    solution=penalised_loss, reference=_library_loss, cases=_loss_cases, describe=_describe_loss_case,
    atol=1e-7, rtol=1e-5,
    hint="both terms are means over the whole batch (torch.mean), the indicator is 1 where the truth h is "
         "infeasible (h > 0: in this paper a negative value is feasible), the hinge max(0, epsilon - h_theta) "
         "(torch.relu or torch.clamp(..., min=0)) is positive while a guess is below epsilon, and lambda "
         "multiplies the penalty term only.",
    explanation="this is the function neural.train minimises, step by step, on batches of 4,096 dataset points: "
                "neural.penalised_loss computes the same sum (and returns its two terms apart, for the "
                "training curves). Its gradient on one infeasible point below epsilon is 2 (h_theta - h) / n - "
                "lambda / n: the MSE part pulls the guess toward h, the penalty part lifts it by lambda / n "
                "until it reaches epsilon.",
    wrong=(_penalty_pushes_down, _deepreach_sign, _indicator_on_feasible, _mean_over_infeasible_only,
           _summed_penalty, _no_lambda),
)
