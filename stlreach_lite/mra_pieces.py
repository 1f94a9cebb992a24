r"""The pieces of multiple reach-avoid for two reach obligations, to compose by hand and compare with
the engine (section 3.2.1; notebook 04's Build it).

For :math:`\Diamond_{[0,T]} A \wedge \Diamond_{[0,T]} B` and the ordering "A, then B" the paper's
steps are: solve the last stage, the tube :math:`W_B(t, x)` of reaching :math:`B` by :math:`T`
(step 1); intersect the first target with it *at the same time*,
:math:`\bar h_A(t, x) = \max(h_A, W_B)(t, x)` (step 2, time-coupled); solve the first stage for
that target; and the same for "B, then A". The feasible set is the union (``min``) over the two
orderings. :func:`two_obligations` gives the inputs of that composition as the engine computes them
(the targets :math:`h_A, h_B` on the grid, the last stages' tubes :math:`W_A, W_B`, a solver for one
reach stage) and the engine's own answer, its full enumeration of the orderings
(``MRAOptions(share_suffixes=False)``), which solves exactly these stages.

The grid is small by default (:data:`SMALL_GRID_POINTS`, stored times every :data:`SMALL_TIME_STEP`
seconds), so that one stage solve takes a few hundredths of a second; every tube is cached on disk
like the engine's.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import reach, stl
from .mra import MRAOptions
from .programme import compile_formula
from .scenarios import Scenario

#: cells per axis of the pieces' grid: 0.4 m cells on the conflict toy's 10 m map
SMALL_GRID_POINTS = (25, 25)
#: seconds between the stored times of the pieces' tubes (a time-coupled target is linear in between)
SMALL_TIME_STEP = 0.25
#: the engine's scheme that solves exactly the stages of the composition: every ordering apart
ENUMERATION = MRAOptions(share_suffixes=False)


class ReachStage:
    r"""One reach stage on the pieces' grid: ``reach(target)`` is the tube :math:`V(t, x)` of reaching
    :math:`\{\text{target}(s) < 0\}` at some :math:`s \in [t, T]` within the state bounds, eq.
    (Bellman) without another constraint, solved backward from :math:`T` by the engine's stage solver.
    ``target`` has shape ``(K, *grid)``, its value at each stored time ``times[k]`` (linear in between),
    or ``grid``'s shape for a target that does not change; the tube has shape ``(K, *grid)``."""

    def __init__(self, sc: Scenario, spec: str, grid_points: tuple[int, ...], time_step: float, progress: bool):
        from .tube_store import context  # JAX, only once pieces are asked for

        self.scenario, self.spec, self.progress = sc, spec, progress
        self.settings = {"grid_points": tuple(grid_points), "time_step": float(time_step)}
        settled = reach.settled_options(sc, **self.settings)
        self._ctx = context(sc, reach.default_grid(sc, settled["grid_points"]), settled["accuracy"],
                            settled["time_step"], False, True, options=ENUMERATION)
        formula = stl.parse(spec, sc.regions)
        self.horizon = formula.horizon()
        self.times = self._ctx.times(self.horizon, compile_formula(formula, ENUMERATION).edges)
        self.shape = self._ctx.shape

    def target_value(self, name: str) -> np.ndarray:
        """:math:`h(x)` of the region ``name`` on the grid (negative inside), as the engine has it."""
        from .executor import invariant_value

        return invariant_value(self._ctx, stl.parse(name, self.scenario.regions))

    def __call__(self, target) -> np.ndarray:
        from . import hjsolve

        target = np.asarray(target, dtype=np.float32)
        if target.shape == self.shape:
            target = np.broadcast_to(target, (len(self.times),) + self.shape)
        if target.shape != (len(self.times),) + self.shape:
            raise ValueError(f"a target has shape {(len(self.times),) + self.shape} (one value per stored time and "
                             f"grid point) or {self.shape}, got {target.shape}")
        term = hjsolve.ArrayTerm(target, (0.0, self.horizon), over_time=True)
        return self._ctx.solve("reach stage", self.times, [[term]], [])

    def engine(self, spec: str | None = None, mra_options: MRAOptions = ENUMERATION):
        """The engine's tube of ``spec`` (default the two obligations) on the same grid and times."""
        return reach.feasible_set(self.scenario, spec or self.spec, mra_options=mra_options, progress=self.progress,
                                  **self.settings)

    def __repr__(self) -> str:
        return f"<reach stage on {'x'.join(map(str, self.shape))} grid points, {len(self.times)} stored times>"


@dataclass(frozen=True)
class TwoObligations:
    r"""The pieces of :math:`\Diamond_{[0,T]} A \wedge \Diamond_{[0,T]} B` on a grid (``A``, ``B`` the
    two region names): ``targets[A]`` is :math:`h_A(x)`, ``alone[B]`` the tube :math:`W_B(t, x)` of
    the stage with only :math:`B` left (the tube of :math:`\Diamond_{[0,T]} B`), ``reach`` a
    :class:`ReachStage`, and ``union`` the engine's MRA value at :math:`t = 0` by full enumeration."""

    names: tuple[str, str]
    targets: dict[str, np.ndarray]
    alone: dict[str, np.ndarray]
    reach: ReachStage
    union: np.ndarray

    @property
    def times(self) -> np.ndarray:
        return self.reach.times

    @property
    def axes(self) -> tuple[np.ndarray, ...]:
        return self.reach._ctx.axes

    def arguments(self) -> tuple:
        """``(h_A, h_B, W_A, W_B, reach)``: what a composition of the two orderings takes."""
        a, b = self.names
        return self.targets[a].copy(), self.targets[b].copy(), self.alone[a].copy(), self.alone[b].copy(), self.reach


def two_obligations(sc: Scenario, T: float | None = None, names: tuple[str, str] = ("A", "B"),
                    grid_points: tuple[int, ...] = SMALL_GRID_POINTS, time_step: float = SMALL_TIME_STEP,
                    progress: bool = True) -> TwoObligations:
    """The pieces of ``F[0,T] A & F[0,T] B`` for scenario ``sc`` (its regions ``names``; ``T`` defaults
    to the scenario's), solved (or read from the cache) on ``grid_points`` with stored times every
    ``time_step`` seconds."""
    return _two_obligations(sc, float(T if T is not None else sc.default_T), tuple(names), tuple(grid_points),
                            float(time_step), progress)


@functools.cache
def _two_obligations(sc, T, names, grid_points, time_step, progress) -> TwoObligations:
    a, b = names
    spec = f"F[0,{stl.format_number(T)}] {a} & F[0,{stl.format_number(T)}] {b}"
    stage = ReachStage(sc, spec, grid_points, time_step, progress)
    alone = {}
    for name in names:
        tube = stage.engine(f"F[0,{stl.format_number(T)}] {name}")
        if not np.allclose(tube.times, stage.times, rtol=0, atol=1e-9):
            raise AssertionError(f"the tube of F {name} is on other stored times than the stage solver's")
        alone[name] = tube.values
    union = stage.engine().values[0]
    return TwoObligations(names, {name: stage.target_value(name) for name in names}, alone, stage, union)
