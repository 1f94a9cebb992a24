r"""How far the engine's value can lie above the truth on a grid: the allowance the monitor's alarm adds
to its unsafe margin (beyond the paper).

The grid's sets lie inside the true ones: the engine's value :math:`V_\Delta` on a grid of cell
:math:`\Delta` is conservative, :math:`V_\Delta \ge V` near the set (notebook 05). A family's unsafe margin
:math:`\delta_u(t)` bounds the network's error against :math:`V_\Delta`
(:class:`~stlreach_lite.set_metrics.TimeMargins`), not :math:`V_\Delta`'s against :math:`V`: a value
above :math:`\delta_u(t)` says "infeasible on the grid", and where what remains is feasible by less than
the grid resolves, that is a false alarm. So the monitor's alarm asks

.. math::

    \tilde h_\theta(t, x, c) > \delta_u(t) + e_\Delta, \qquad e_\Delta \ge \sup (V_\Delta - V),

with :math:`e_\Delta` (:func:`bound`) made of what the engine does to a value, each part measured
against a truth no one here wrote:

- **keep-out inflation**: every region to keep out of is inflated by half the largest position cell
  (:func:`stlreach_lite.values.keep_out_value`), a shift of that constraint's value by exactly
  :math:`\Delta_p / 2`. The value is a min over controls of maxima of the constraints along the path
  (eq. HJ-VI), so a shift of a constraint by :math:`d` moves it by at most :math:`d`.
- **the scheme's dissipation**: the largest value above the closed form
  (:func:`stlreach_lite.closed_form.dwell_then_touch_margin`) on scenario 1's p_y axis
  (:func:`stlreach_lite.convergence.axis_refinement`) at the grid's position and velocity cells, its
  scheme and its stored-time spacing, at T2's rest states with 8 s to go, where the closed form is the
  truth.
- **the MILP's witnesses** (``benchmarks/bench_engine_error.py``, shipped in
  :data:`MILP_MEASUREMENTS`): at states near the moving region, at whole seconds of the mission, a MILP
  plan whose continuous path keeps the spec with robustness :math:`\rho` shows :math:`V \le -\rho`, so
  :math:`V_\Delta + \rho` is a lower bound of the error there. Where one is larger than the sum of
  the first two parts, the bound takes it.

The sum of the first two parts is an estimate, not a theorem: the axis measures the dissipation at one
time to go and without obstacles, and the MILP checks it where the alarms of a moving region are
decided. None of it is calibrated on the runs the monitor is tested on.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scenarios import Scenario

#: ``benchmarks/bench_engine_error.py``'s states near the moving region and the MILP's lower bounds of the
#: grid's error there, for the grid it names
MILP_MEASUREMENTS = Path(__file__).parent / "pretrained" / "engine_error_milp.json"


def grid_key(sc: Scenario, grid_points, accuracy: str, time_step: float) -> dict:
    """What the engine's error depends on: the map, the grid's cells, the scheme and the stored times."""
    return {"scenario": sc.name, "grid_points": [int(n) for n in grid_points], "accuracy": str(accuracy),
            "time_step": float(time_step)}


@dataclass(frozen=True)
class EngineError:
    """:math:`e_\\Delta` of one grid (module docstring): its parts and their sum."""

    grid: dict
    keep_out: float  # half the largest position cell
    scheme: float  # the p_y axis's value above the closed form at this grid's cells and scheme
    witnessed: float | None = None  # the MILP's largest lower bound near the moving region (None: not measured)
    witnesses: int = 0  # the states where the MILP found a plan

    @property
    def bound(self) -> float:
        estimate = self.keep_out + self.scheme
        return estimate if self.witnessed is None else max(estimate, self.witnessed)

    def describe(self) -> str:
        milp = ("not checked against the MILP on this grid" if self.witnessed is None else
                f"MILP witnesses near the moving region: at least {self.witnessed:+.3f} at worst over "
                f"{self.witnesses} states")
        return (f"engine error bound {self.bound:.3f} on grid {'x'.join(map(str, self.grid['grid_points']))} "
                f"({self.grid['accuracy']}): keep-out inflation {self.keep_out:.3f} + scheme {self.scheme:.3f} "
                f"(p_y axis against the closed form); {milp}")

    def __str__(self) -> str:
        return self.describe()


def closed_form_bound(sc: Scenario, grid_points, accuracy: str, time_step: float) -> EngineError:
    """The keep-out and scheme parts of :math:`e_\\Delta` for a double-integrator map on ``grid_points``
    cells (no MILP witness)."""
    key = grid_key(sc, grid_points, accuracy, time_step)
    return _closed_form_bound(json.dumps(key, sort_keys=True), tuple(map(tuple, sc.state_bounds)), sc.dynamics)


@functools.lru_cache(maxsize=16)
def _closed_form_bound(key: str, state_bounds: tuple, dynamics: str) -> EngineError:
    from . import convergence, scenarios

    grid = json.loads(key)
    if dynamics != "double_integrator":
        raise ValueError(f"the engine-error bound is measured on the double integrator's p_y axis; "
                         f"{grid['scenario']} is a {dynamics}")
    lo, hi = np.asarray(state_bounds[0], float), np.asarray(state_bounds[1], float)
    cells = (hi - lo) / np.asarray(grid["grid_points"], float)
    axis = scenarios.either_or_vertical()
    axis_lo, axis_hi = axis.state_bounds
    axis_points = tuple(max(5, int(round(float(axis_hi[i] - axis_lo[i]) / cells[j]))) for i, j in ((0, 1), (1, 3)))
    study = convergence.axis_refinement(levels=(axis_points,), accuracy=grid["accuracy"], time_step=grid["time_step"])
    return EngineError(grid, keep_out=0.5 * float(cells[:2].max()), scheme=max(0.0, study.levels[0].worst))


def milp_witnesses(grid: dict, path: Path = MILP_MEASUREMENTS) -> tuple[float | None, int]:
    """The MILP's largest lower bound of the grid's error and the number of states it rests on, if
    ``benchmarks/bench_engine_error.py`` measured this grid (else ``(None, 0)``)."""
    try:
        stored = json.loads(path.read_text())
    except (OSError, ValueError):
        return None, 0
    if stored.get("grid") != grid:
        return None, 0
    found = [r["error_at_least"] for r in stored.get("rows", []) if r.get("error_at_least") is not None]
    return (max(found), len(found)) if found else (None, 0)


def bound(sc: Scenario, grid_points, accuracy: str, time_step: float) -> EngineError:
    """:math:`e_\\Delta` of a grid: the closed-form parts, and the MILP's witnesses where they were measured."""
    parts = closed_form_bound(sc, grid_points, accuracy, time_step)
    witnessed, count = milp_witnesses(parts.grid)
    return EngineError(parts.grid, parts.keep_out, parts.scheme, witnessed, count)
