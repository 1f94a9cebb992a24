"""Seeded random formulas and signals for the property tests, and a naive reference evaluator."""

from __future__ import annotations

import numpy as np

from stlreach_lite import stl
from stlreach_lite.regions import Box

STATE_DIM = 4


def random_regions(rng: np.random.Generator, count: int = 4) -> dict[str, Box]:
    regions = {}
    for i in range(count):
        lo = rng.uniform(0, 8, size=2)
        hi = lo + rng.uniform(0.5, 4, size=2)
        regions[f"R{i}"] = Box(tuple(lo), tuple(hi))
    return regions


def random_atom(rng, regions, negate_prob=0.3) -> stl.Formula:
    if rng.random() < 0.5:
        name = str(rng.choice(sorted(regions)))
        atom: stl.Formula = stl.InRegion(name, regions[name])
    else:
        k = int(rng.integers(1, 3))
        idx = rng.choice(STATE_DIM, size=k, replace=False)
        coef = np.round(rng.uniform(-2, 2, size=k), 2)
        coef[coef == 0] = 1.0
        atom = stl.Predicate(tuple(zip(idx.tolist(), coef.tolist())), float(np.round(rng.uniform(-5, 10), 2)))
    return stl.Not(atom) if rng.random() < negate_prob else atom


def random_interval(rng, dt: float, max_steps: int = 4) -> tuple[float, float]:
    a = int(rng.integers(0, max_steps))
    b = a + int(rng.integers(0, max_steps))
    return a * dt, b * dt


def random_formula(rng, regions, depth: int, dt: float = 1.0, until: bool = True,
                   negate_temporal: bool = False) -> stl.Formula:
    """A formula of the given depth over predicates, regions, !, &, |, F, G (and U if asked)."""
    if depth == 0:
        return random_atom(rng, regions)
    kinds = ["and", "or", "F", "G", "atom"] + (["U"] if until else []) + (["not"] if negate_temporal else [])
    kind = kinds[int(rng.integers(len(kinds)))]
    sub = lambda: random_formula(rng, regions, depth - 1, dt, until, negate_temporal)  # noqa: E731
    if kind == "atom":
        return random_atom(rng, regions)
    if kind in ("and", "or"):
        children = tuple(sub() for _ in range(int(rng.integers(2, 4))))
        return stl.And(children) if kind == "and" else stl.Or(children)
    if kind == "not":
        return stl.Not(sub())
    a, b = random_interval(rng, dt)
    if kind == "F":
        return stl.Eventually(sub(), a, b)
    if kind == "G":
        return stl.Always(sub(), a, b)
    return stl.Until(sub(), sub(), a, b)


def random_signal(rng, formula: stl.Formula, dt: float, extra: int = 3) -> np.ndarray:
    steps = stl.required_steps(formula, dt) + int(rng.integers(0, extra + 1))
    return rng.uniform(-2, 12, size=(steps, STATE_DIM))


def naive_rho(node: stl.Formula, signal: np.ndarray, k: int, dt: float) -> float:
    """A direct, loop-by-loop transcription of eqs. (stl_pred)-(stl_until), sample ``k``."""
    if isinstance(node, stl.Predicate):
        return node.bound - sum(c * signal[k, i] for i, c in node.terms)
    if isinstance(node, stl.InRegion):
        box = node.box
        return min(min(signal[k, d] - lo, hi - signal[k, d]) for d, lo, hi in zip(box.dims, box.lo, box.hi))
    if isinstance(node, stl.Not):
        return -naive_rho(node.child, signal, k, dt)
    if isinstance(node, stl.And):
        return min(naive_rho(c, signal, k, dt) for c in node.children)
    if isinstance(node, stl.Or):
        return max(naive_rho(c, signal, k, dt) for c in node.children)
    a, b = round(node.a / dt), round(node.b / dt)
    if isinstance(node, stl.Eventually):
        return max(naive_rho(node.child, signal, j, dt) for j in range(k + a, k + b + 1))
    if isinstance(node, stl.Always):
        return min(naive_rho(node.child, signal, j, dt) for j in range(k + a, k + b + 1))
    if isinstance(node, stl.Until):
        return max(
            min(naive_rho(node.right, signal, tp, dt),
                min(naive_rho(node.left, signal, tpp, dt) for tpp in range(k, tp + 1)))
            for tp in range(k + a, k + b + 1)
        )
    raise TypeError(node)
