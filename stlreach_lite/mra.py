r"""Multiple reach-avoid (MRA): which stages a conjunction of reach obligations needs, and the policy
that shapes them. Section 3.2.1 of the paper.

``F A & F B`` is not ``max(h_FA, h_FB)`` (that intersection only over-approximates): the system
must visit the targets one after another. For an ordering ``(o_1, ..., o_N)`` the paper solves the
last stage, intersects the previous target with its tube, ``h̄_T(t, x) = max(h_T, h_R)(t, x)``
(step 2: the next stage's tube at the same time ``t``), solves again, and so on backward; the
union (``min``) over orderings is the feasible set.

With ``W_S`` the tube of the obligations ``S`` still to do,

.. math::

    W_\emptyset = \text{(keep the G constraints)}, \qquad
    W_S = \min_{i \in S} \operatorname{stage}(i, S, W_{S \setminus \{i\}}),

a dynamic programme over subsets ("suffix sharing", beyond the paper): orderings with the same
remaining obligations share one tube, ``N 2^{N-1}`` stage solves instead of the ``N! N`` of full
enumeration, which :func:`plan` also offers (``share_suffixes=False``) and which gives the same set.

When the stages of ``S`` share their constraint ``C_S`` (every pending until's constraint holds in
each of them, ``until_scope="pending"``), their union is one reach-avoid problem: with
``max(min_i a_i, c) = min_i max(a_i, c)`` and minima commuting in eq. (Bellman),

.. math::

    W_S = \min_{i \in S} \operatorname{RA}(\max(h_i, W_{S \setminus \{i\}}), C_S)
        = \operatorname{RA}(\min_{i \in S} \max(h_i, W_{S \setminus \{i\}}), C_S),

so one stage per subset, ``2^N - 1`` stage solves (``one_per_subset``).

This module holds the combinatorics and the options; :mod:`stlreach_lite.programme` turns a plan
into stage problems, :mod:`stlreach_lite.executor` solves them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class MRAOptions:
    """How conjunctions of reach obligations are solved.

    ``time_coupling`` (the paper's step 2): the next stage's *tube* at the arrival time is part of the
    target, so the obligations share the time budget, and a dwell obligation ends in it at the end
    of the dwell; ``False`` is a time-invariant simplification that reads the next stage's set at
    time 0 (:data:`TIME_INVARIANT_MRA`). ``until_scope``: ``"pending"`` (beyond the paper) keeps an
    until's constraint in every stage up to its own target; ``"own"`` only in its own stage.
    ``share_suffixes`` (beyond the paper): orderings with the same remaining obligations share one
    tube instead of being solved one by one.
    """

    time_coupling: bool = True
    until_scope: str = "pending"
    share_suffixes: bool = True

    def __post_init__(self) -> None:
        if self.until_scope not in ("pending", "own"):
            raise ValueError(f"until_scope {self.until_scope!r}: use 'pending' or 'own'")


#: Reads the next stage's set at time 0 instead of its tube at the arrival time, with each until's
#: constraint in its own stage only: a simplification that over-approximates (larger sets).
TIME_INVARIANT_MRA = MRAOptions(time_coupling=False, until_scope="own")


def solves_with_sharing(n: int, one_per_subset: bool = False) -> int:
    """Stage solves of the subset programme: ``sum_k k C(n, k) = n 2^(n-1)``, or one per non-empty
    subset, ``2^n - 1``."""
    if one_per_subset:
        return 2**n - 1
    return n * 2 ** (n - 1) if n else 0


def solves_full_enumeration(n: int) -> int:
    """Stage solves when every ordering is solved on its own: ``n! n``."""
    return math.factorial(n) * n


@dataclass(frozen=True)
class PlannedReach:
    """Reach obligation ``obligation``, then satisfy the tube named ``then``."""

    obligation: int
    then: str


@dataclass(frozen=True)
class PlannedStage:
    """With every obligation of ``pending`` still to do, reach one of ``reaches`` first (the ``min``
    of their targets); ``name`` is this stage's own tube."""

    name: str
    reaches: tuple[PlannedReach, ...]
    pending: frozenset[int]


@dataclass(frozen=True)
class PlannedUnion:
    """The tube ``name`` is the ``min`` over the tubes ``members`` (a union over orderings)."""

    name: str
    members: tuple[str, ...]


@dataclass(frozen=True)
class MRASchedule:
    n: int
    share_suffixes: bool
    one_per_subset: bool
    steps: tuple[PlannedStage | PlannedUnion, ...]  # in an order that solves each tube before it is read
    result: str
    #: per first obligation (sharing, a stage per obligation) or per ordering (enumeration), the stage
    #: whose time-0 value it is
    firsts: dict[int, str]
    orderings_by_stage: dict[tuple[int, ...], str]

    @property
    def orderings(self) -> int:
        return math.factorial(self.n)

    @property
    def stage_solves(self) -> int:
        return sum(isinstance(s, PlannedStage) for s in self.steps)


def checked_labels(n: int, labels=None) -> tuple[str, ...]:
    """The names of ``n`` obligations: ``labels`` (unique, non-empty, without ``,``) or ``1 .. n``."""
    if labels is None:
        return tuple(str(i + 1) for i in range(n))
    labels = tuple(str(label) for label in labels)
    if len(labels) != n or len(set(labels)) != n or not all(labels) or any("," in label for label in labels):
        raise ValueError(f"need {n} unique non-empty obligation names without ',', got {labels}")
    return labels


def subset_name(subset: frozenset[int], labels=None) -> str:
    """``W{A,B}``: the tube of the obligations ``subset`` still to do, named by ``labels`` (default
    their numbers from 1), in the obligations' order; ``keep`` for the empty set."""
    if not subset:
        return "keep"
    labels = checked_labels(max(subset) + 1) if labels is None else tuple(labels)
    return "W{" + ",".join(labels[i] for i in sorted(subset)) + "}"


def schedule(n: int, share_suffixes: bool = True, one_per_subset: bool = False, labels=None) -> MRASchedule:
    """The stages of ``n`` reach obligations, each ordering a chain of stages ending in ``keep`` (the
    tube that must hold once every obligation is done). ``one_per_subset`` (with ``share_suffixes``,
    for stages of a subset that share their constraint) merges the stages of each subset into one.

    ``labels`` names the obligations in the stage names (default ``1 .. n``): ``W{A,C}`` is the tube
    with ``A`` and ``C`` still to do; with a stage per obligation and subset, ``A first in W{A,C}`` is
    its stage that reaches ``A`` first; by full enumeration, ``C in order A->C`` is the stage of the
    ordering ``A, C`` that reaches ``C``."""
    if n < 1:
        raise ValueError("MRA needs at least one reach obligation")
    labels = checked_labels(n, labels)

    def tube(subset: frozenset[int]) -> str:
        return subset_name(subset, labels)

    steps: list = []
    everything = frozenset(range(n))
    if share_suffixes:
        firsts = {}
        for size in range(1, n + 1):
            for subset in map(frozenset, itertools.combinations(range(n), size)):
                reaches = [PlannedReach(i, tube(subset - {i})) for i in sorted(subset)]
                if one_per_subset:
                    steps.append(PlannedStage(tube(subset), tuple(reaches), subset))
                    continue
                members = []
                for reach in reaches:
                    name = f"{labels[reach.obligation]} first in {tube(subset)}"
                    steps.append(PlannedStage(name, (reach,), subset))
                    members.append(name)
                    if subset == everything:
                        firsts[reach.obligation] = name
                steps.append(PlannedUnion(tube(subset), tuple(members)))
        return MRASchedule(n, True, one_per_subset, tuple(steps), tube(everything), firsts, {})
    chains = {}
    for order in itertools.permutations(range(n)):
        then = "keep"
        label = "->".join(labels[i] for i in order)
        for position in range(n - 1, -1, -1):
            name = f"{labels[order[position]]} in order {label}"
            steps.append(PlannedStage(name, (PlannedReach(order[position], then),), frozenset(order[position:])))
            then = name
        chains[order] = then
    steps.append(PlannedUnion(tube(everything), tuple(chains.values())))
    return MRASchedule(n, False, False, tuple(steps), steps[-1].name, {}, chains)
