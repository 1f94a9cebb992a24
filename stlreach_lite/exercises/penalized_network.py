"""Notebook 06's exercises: the penalised loss built from scratch (06.1, judged against
:func:`stlreach_lite.neural.penalised_loss` on batches the student does not see), the penalty's push on
the five points and the settle points it moves, how many clean samples a margin needs for a given
certificate, and the FLOPs of a query by a network the lesson does not print. The keys run the loss on
a few numbers, a formula, or count the weights of the library's MLP (no tube, no training)."""

from __future__ import annotations

import math

import numpy as np

from .. import neural
from . import Mismatch, NotAnswered, close_to, register, register_function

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


def _settles_that_move(penalty: float = 0.5) -> frozenset[int]:
    """The five points (numbered 1 to 5) whose settle point ``neural.settled_guess`` moves when lambda goes
    from 0.05 to ``penalty``."""
    h = np.array(FIVE_H)
    moved = ~np.isclose(neural.settled_guess(h, 0.1, 0.05), neural.settled_guess(h, 0.1, penalty))
    return frozenset(int(i) + 1 for i in np.flatnonzero(moved))


def _push_and_moved(answer, key) -> bool:
    """06.2's answer: ``(push, states)``, the push within 2e-3 and the states (numbers 1 to 5) whose settle
    point moves; a verdict says which part is wrong."""
    push, states = answer
    if push is Ellipsis or states is Ellipsis:
        raise NotAnswered
    if isinstance(states, (int, np.integer)):
        states = (states,)
    if isinstance(states, str) or not hasattr(states, "__iter__"):
        raise ValueError("give the states as numbers 1 to 5 in a list, e.g. [1, 2]")
    states_right = {int(k) for k in states} == set(key[1])
    push_right = close_to(2e-3)(push, key[0])
    if push_right != states_right:
        right, wrong = ("states", "push") if states_right else ("push", "states")
        raise Mismatch(f"the {right} are right, the {wrong} is not." if right == "states"
                       else f"the {right} is right, the {wrong} are not.")
    return push_right


register(
    "06.2", "On the five points, with lambda = 0.5 instead of 0.05: the push up (-dL/dh_theta) on the third point, "
            "and which of the five states' settle points change (numbers 1 to 5)?",
    key=lambda: (_push_on_third(0.5), _settles_that_move(0.5)), compare=_push_and_moved,
    hint="the push is a sum of two parts, one from each term of the loss: look at the table's 'MSE push' and "
         "'penalty push' columns for the third state. Which of the two scales with lambda? For the settle points, "
         "apply max(h, min(h + lambda/2, epsilon)) at both lambdas: which states does the cap epsilon already hold?",
    explanation="0.12 = 0.02 (MSE, unchanged) + 0.5 / 5 = 0.10 (penalty). Only the third state's settle point moves, "
                "from 0.045 to the cap 0.1: the feasible ones (1, 2) see no penalty, the fourth is at the cap "
                "epsilon already (0.08 + 0.025 > 0.1), and the fifth is above epsilon. So a heavier lambda lifts "
                "only the infeasible states within epsilon of the boundary, and no higher than epsilon.",
    wrong=((0.03, [3]), (0.12, [3, 4]), (0.12, [3, 4, 5]), (0.02, [3]), (0.12, [4])),
)


def _samples_for(rate: float = 1e-4, beta: float = 1e-6) -> float:
    """The fewest clean calibration samples N that certify a false-safe probability ``rate`` at
    confidence 1 - beta, with the bound p = ln(1/beta) / N (no violation among N samples)."""
    return float(math.ceil(math.log(1 / beta) / rate))


register(
    "06.3", "N clean calibration samples rule out a false-safe probability p at confidence 1 - beta when "
            "(1 - p)^N <= beta. Derive the N for p = 1e-4 and beta = 1e-6.",
    key=_samples_for, compare=close_to(0.01, relative=True),
    hint="with probability (1 - p)^N <= exp(-p N), N independent samples all miss an error region of probability "
         "p; set exp(-p N) equal to beta and solve for N (not for p).",
    explanation="(1 - p)^N <= exp(-p N) = beta gives N = ln(1 / beta) / p = 13.8 / 1e-4 = 138,155.1, so "
                "138,156 samples: about seven times the shipped "
                "network's 20,000, which certify p = 6.9e-4. Not 1 / p = 10,000: a clean sample of N points only "
                "certifies what a small beta allows, and p falls only as 1 / N (a tenth of p costs ten times the "
                "samples). It certifies uniform states and times against the grid tube, not the exact value function.",
    wrong=(10_000.0, 20_000.0, 1e6),
)

#: 06.4's variant: inputs, hidden layers and their width (lesson 09's obstacle-conditioned inputs)
VARIANT = {"inputs": 7, "layers": 3, "hidden": 256}


def _variant_slice_flops() -> float:
    """FLOPs of query (a), the 201 x 201 slice, by :data:`VARIANT` (multiply-adds counted twice, the
    linear layers only), counted on the library's own MLP of that shape."""
    settings = neural.TrainingSettings(hidden=VARIANT["hidden"], layers=VARIANT["layers"])
    model = neural.mlp(VARIANT["inputs"], settings)
    return 201**2 * sum(2 * m.weight.numel() for m in model if hasattr(m, "weight"))


register(
    "06.4", "A variant network has seven inputs (t, p_x, p_y, v_x, v_y and the offset (o_x, o_y) of O), three "
            "hidden layers of 256 units and one output. Counting a multiply-add as 2 FLOPs (the linear layers "
            "only): how many FLOPs does query (a), its 201 x 201 slice, cost?",
    key=_variant_slice_flops, compare=close_to(0.02, relative=True),
    hint="count the weights of each linear layer, in x out (print(net1.model) shows them for five inputs and "
         "four hidden layers of 128): three hidden layers have two matrices between them. One point costs one "
         "multiply-add per weight; then count the states of the slice.",
    explanation="2 x (7 x 256 + 2 x 256 x 256 + 256) = 266,240 FLOPs a point, x 201^2 = 1.08e10: 2.7 times the "
                "lesson's network (99,840 a point), a fraction of a second at tens of GFLOP/s, the arithmetic that "
                "bounds (a) and (b). One state, query (c), is microseconds of arithmetic yet takes tens of "
                "microseconds: one call's fixed overhead (PyTorch, Python), which a batch shares among its states.",
    wrong=(201**2 * 99840, 266240, 201**2 * 133120, 201**2 * 2 * (7 * 256 + 3 * 256 * 256 + 256)),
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
