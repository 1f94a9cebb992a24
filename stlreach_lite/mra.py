r"""Multiple reach-avoid (MRA): a conjunction of reach obligations solved over their orderings.

Section 3.2.1 of the paper. ``F A & F B`` is not ``max(h_FA, h_FB)`` (that intersection only
over-approximates): the system must visit the targets one after another. For an ordering
``(o_1, ..., o_N)`` the paper solves the last stage, intersects the previous target with its BRT,
solves again, and so on backward; the union (``min``) over orderings is the feasible set.

This module holds the combinatorics; :mod:`stlreach_lite.reach` supplies the HJ stage solve. A
stage callback ``stage(i, pending, next_tube)`` returns the tube of "reach obligation ``i`` (all of
``pending`` still to do, ``i`` among them) and then satisfy ``next_tube``". With ``W_S`` the tube of
the obligations ``S`` still to do,

.. math::

    W_\emptyset = \text{(keep the G constraints)}, \qquad
    W_S = \min_{i \in S} \operatorname{stage}(i, S, W_{S \setminus \{i\}}),

a dynamic programme over subsets ("suffix sharing"): orderings with the same remaining obligations
share one tube, ``N 2^{N-1}`` stage solves instead of the ``N! N`` of full enumeration, which
:func:`solve` also offers (``share_suffixes=False``) and which gives the same set.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

Stage = Callable[[int, frozenset, np.ndarray], np.ndarray]


def solves_with_sharing(n: int) -> int:
    """Stage solves of the subset programme: ``sum_k k C(n, k) = n 2^(n-1)``."""
    return n * 2 ** (n - 1) if n else 0


def solves_full_enumeration(n: int) -> int:
    """Stage solves when every ordering is solved on its own: ``n! n``."""
    return math.factorial(n) * n


@dataclass
class MRAResult:
    tube: np.ndarray
    stage_solves: int
    share_suffixes: bool
    n_obligations: int
    #: per ordering (a tuple of obligation indices), its tube at time 0 (full enumeration only)
    ordering_values: dict[tuple[int, ...], np.ndarray] = field(default_factory=dict)
    #: per first obligation, the tube at time 0 of the orderings that start with it (sharing)
    first_values: dict[int, np.ndarray] = field(default_factory=dict)

    @property
    def orderings(self) -> int:
        return math.factorial(self.n_obligations)


def solve(n: int, stage: Stage, final: np.ndarray, share_suffixes: bool = True) -> MRAResult:
    """The union over orderings of the ``n`` obligations, each ordering a chain of stages ending in
    ``final`` (the tube that must hold once every obligation is done)."""
    if n < 1:
        raise ValueError("MRA needs at least one reach obligation")
    everything = frozenset(range(n))
    count = 0
    if share_suffixes:
        tubes: dict[frozenset, np.ndarray] = {frozenset(): final}
        first_values = {}
        for size in range(1, n + 1):
            for subset in map(frozenset, itertools.combinations(range(n), size)):
                best = None
                for i in sorted(subset):
                    tube = stage(i, subset, tubes[subset - {i}])
                    count += 1
                    if subset == everything:
                        first_values[i] = tube[0].copy()
                    best = tube if best is None else np.minimum(best, tube)
                tubes[subset] = best
            for old in [s for s in tubes if len(s) == size - 1 and s]:  # only the last level is needed
                del tubes[old]
        return MRAResult(tubes[everything], count, True, n, first_values=first_values)

    best, per_ordering = None, {}
    for order in itertools.permutations(range(n)):
        tube = final
        for position in range(n - 1, -1, -1):
            tube = stage(order[position], frozenset(order[position:]), tube)
            count += 1
        per_ordering[order] = tube[0].copy()
        best = tube if best is None else np.minimum(best, tube)
    return MRAResult(best, count, False, n, ordering_values=per_ordering)
