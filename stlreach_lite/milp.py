r"""Global planning: STL to a mixed-integer linear program (section 3.3.1, eqs. (mpc1)-(mpc3)).

The encoding (:mod:`stlreach_lite.milp_encoding`) maximises the robustness ``rho`` of the spec at
step 0 with one binary per distinct (predicate, step); eq. (mpc3) asks ``rho >= 0`` (``min_rho``).
Beyond the paper, keep-outs hold on the continuous trajectory between samples (``between_samples``),
every planned state can brake to rest inside the map (``brake_inside``), and a replan fixes the
states already executed (``executed``) with regions moved per step (``region_offsets``).
The solver-neutral programme and its back ends are :mod:`stlreach_lite.lp`.

Plans are cached under every input of the question (:class:`PlanOptions` and the scenario's
geometry); the reference plans ship with the package (:data:`SHIPPED_PLANS`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cache, stl
from .dynamics import plant_step
from .lp import SOLVERS, SolverUnavailable, solve_model
from .milp_encoding import MODELS, build_model
from .scenarios import Scenario
from .scenarios import get as get_scenario

__all__ = ["ENCODING_REVISION", "Plan", "PlanOptions", "REFERENCE_PLANS", "SHIPPED_PLANS", "SolverUnavailable",
           "encode", "plan", "reference_plan", "ship_plans"]

#: Bumped whenever the encoding changes, so that a cached plan is never one of an older encoding.
ENCODING_REVISION = 2

#: The reference plans drawn in notebook 07 and tracked in notebook 08: scenario -> (T, dt, x0).
#: The door puzzle takes T = 21 s, not the paper's 20: at dt = 1 s no plan kept out of the walls
#: between samples can also stop inside the map by T = 20 s (notebook 07 sets the paper's sampled plan
#: beside it).
REFERENCE_PLANS = {
    "either_or": (10.0, 1.0, (7.5, 5.0, 0.0, 0.0)),
    "intersection": (10.0, 1.0, (0.0, 1.0, 0.0, 0.0)),
    "door_key": (21.0, 1.0, (6.0, 5.0, 0.0, 0.0)),
}
#: A reference plan is the optimum however loaded the machine is: the door puzzle's can take HiGHS
#: longer than the default limit beside a test run.
REFERENCE_TIME_LIMIT = 1800.0
#: The plans that ship with the package, read when the plan cache has none (maintainers write them with
#: ``python -m stlreach_lite ship-plans``): ``(scenario, T, dt, x0, plan options)`` each. The reference
#: plans and, from the door puzzle's reference start, its plan in the paper's sampled encoding at
#: T = 20 s (notebook 07's comparison); the door puzzle's take HiGHS the longest.
SHIPPED_PLANS = tuple((name, T, dt, x0, {}) for name, (T, dt, x0) in REFERENCE_PLANS.items()) + (
    ("door_key", 20.0, *REFERENCE_PLANS["door_key"][1:], {"between_samples": False, "brake_inside": False}),)
SHIPPED_PLANS_DIR = Path(__file__).parent / "pretrained" / "plans"


# --------------------------------------------------------------------------------------------
# The planner


@dataclass
class Plan:
    """A MILP plan. ``states[k]`` is the state at ``k * dt``; ``inputs[k]`` acts on ``[k dt, (k+1) dt)``."""

    status: str  # optimal | infeasible | time_limit
    rho: float | None
    states: np.ndarray | None
    inputs: np.ndarray | None
    dt: float
    model: str
    solver: str
    solve_seconds: float
    build_seconds: float
    model_size: dict
    gap: float | None = None
    conflicts: list[str] | None = None
    spec: str = ""
    between_samples: bool = False  # keep-outs held on the continuous trajectory (else at the samples)
    brake_inside: bool = False  # every planned state can brake to rest inside the map
    source: str = "computed"  # cache.SOURCES (loaded: the seconds are those of the original solve)
    question: dict = field(default_factory=dict)  # every input the plan depends on: its cache key's inputs
    scenario: Scenario | None = field(default=None, repr=False)  # the map it was planned on

    @property
    def feasible(self) -> bool:
        return self.states is not None and self.status in ("optimal", "time_limit")

    @property
    def from_cache(self) -> bool:
        """Loaded (from the plan cache or the shipped plans), not solved by this call."""
        return self.source != "computed"

    @property
    def times(self) -> np.ndarray | None:
        return None if self.states is None else np.arange(len(self.states)) * self.dt

    def path(self, times) -> np.ndarray:
        """The plan's continuous trajectory at ``times``: its inputs held over each of its steps (``zoh``
        plans; linear interpolation for ``euler`` plans and the single integrator). After the plan
        ends it coasts at its final velocity, so that an MPC looking past the end does not brake early
        to a reference that stops."""
        if not self.feasible:
            raise ValueError(f"there is no plan to follow ({self.status})")
        times = np.maximum(np.asarray(times, dtype=float), 0.0)
        end = self.times[-1]
        inside = np.minimum(times, end)
        double = self.states.shape[1] == 2 * self.inputs.shape[1]
        if self.model == "zoh" and double and len(self.inputs):
            k = np.minimum((inside / self.dt + 1e-9).astype(int), len(self.inputs) - 1)
            out = np.array([plant_step(self.states[i], self.inputs[i], t) for i, t in zip(k, inside - k * self.dt)])
        else:
            out = np.column_stack([np.interp(inside, self.times, column) for column in self.states.T])
        after = times > end
        if np.any(after) and double:
            out[after] = plant_step(self.states[-1], np.zeros(self.inputs.shape[1]), times[after] - end)
        return out

    def clearance(self, *, substeps: int = 20, scenario: Scenario | None = None) -> float:
        """The least L-infinity distance of the continuous trajectory (``substeps`` points per step) to
        the obstacles of the map it was planned on (or of ``scenario``, say the map a plan made around
        grown obstacles runs on); ``+inf`` if there is none, negative inside one."""
        sc = scenario or self.scenario
        if sc is None:
            raise ValueError("this plan knows no map (it was not made by milp.plan): pass scenario=")
        names = sc.obstacles
        if not names:
            return math.inf
        times = np.linspace(0.0, self.times[-1], (len(self.states) - 1) * substeps + 1)
        positions = self.path(times)[:, :2]
        return float(min(np.min(sc.regions[n].value(positions)) for n in names))

    def __repr__(self) -> str:
        rho = "-" if self.rho is None else f"{self.rho:+.4f}"
        return (f"Plan({self.status}, rho={rho}, {self.solver}, model={self.model}, dt={self.dt:g}, "
                f"{self.model_size['variables']} vars / {self.model_size['binaries']} binaries / "
                f"{self.model_size['constraints']} rows, {self.solve_seconds:.2f} s)")


def reference_plan(name: str) -> Plan:
    """The reference plan of scenario ``name`` (:data:`REFERENCE_PLANS`): solved to optimality, cached,
    and shipped with the package (:data:`SHIPPED_PLANS`), so that it loads at once on a fresh clone."""
    T, dt, x0 = REFERENCE_PLANS[name]
    sc = get_scenario(name)
    return plan(sc, sc.spec(T), x0=x0, dt=dt, time_limit=REFERENCE_TIME_LIMIT)


def ship_plans() -> list[Plan]:
    """Solve every plan of :data:`SHIPPED_PLANS` anew, to optimality, and store it with the package
    (a maintainer's step, after an encoding change: ``python -m stlreach_lite ship-plans``), removing
    shipped plans of questions no longer asked."""
    shipped = []
    for name, T, dt, x0, options in SHIPPED_PLANS:
        sc = get_scenario(name)
        p = plan(sc, sc.spec(T), x0=x0, dt=dt, time_limit=REFERENCE_TIME_LIMIT, use_cache=False, **options)
        if p.status != "optimal":
            raise RuntimeError(f"the {name} plan at T = {T:g} s ended {p.status}, not optimal: nothing shipped")
        _save_plan(p, SHIPPED_PLANS_DIR)
        shipped.append(p)
    current = {cache.entry_path("plans", p.question, SHIPPED_PLANS_DIR) for p in shipped}
    for stale in set(SHIPPED_PLANS_DIR.glob("*.npz")) - current:
        stale.unlink()
    return shipped


@dataclass(frozen=True)
class PlanOptions:
    """How :func:`plan` plans (every field a keyword of it). ``dt``: the step in seconds; ``horizon``
    (seconds, default the spec's) sets the number of steps ``N = horizon / dt``; ``min_rho`` the lower
    bound on ``rho`` (0: the paper's ``rho >= 0``; ``None``: free, so that an unsatisfiable spec returns
    its best negative robustness); ``input_cost`` weighs ``sum_k |u_k|_1`` against ``rho``;
    ``explain=True`` asks an infeasible model why (Gurobi's IIS). Every field but ``time_limit`` and
    ``verbose`` enters the plan's cache key (:meth:`key_inputs`)."""

    dt: float = 1.0
    horizon: float | None = None
    solver: str = "highs"
    model: str = "zoh"
    min_rho: float | None = 0.0
    input_cost: float = 0.0
    time_limit: float = 120.0
    explain: bool = False
    verbose: bool = False
    between_samples: bool = True  # keep-outs held on the continuous trajectory (else at the samples)
    brake_inside: bool = True  # every planned state can brake to rest inside the map

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"unknown solver {self.solver!r}; use one of {', '.join(SOLVERS)}")
        if self.model not in MODELS:
            raise ValueError(f"unknown dynamics model {self.model!r}; use one of {', '.join(MODELS)}")
        stl.check_dt(self.dt)

    def key_inputs(self) -> dict:
        """The settings that change the answer, as they enter the cache key."""
        return {"dt": float(self.dt), "solver": self.solver, "model": self.model, "min_rho": self.min_rho,
                "input_cost": float(self.input_cost), "explain": bool(self.explain),
                "between_samples": bool(self.between_samples), "brake_inside": bool(self.brake_inside)}


def plan(sc: Scenario, spec: stl.Formula | str, x0, dt: float | None = None, *, executed=None,
         region_offsets: dict | None = None, use_cache: bool | str = True, options: PlanOptions | None = None,
         **settings) -> Plan:
    """Plan a trajectory from ``x0`` that maximises the robustness of ``spec`` (eqs. (mpc1)-(mpc3)),
    with ``options`` (:class:`PlanOptions`; ``dt`` and any of its fields as keywords override it).

    ``executed`` (states at ``0, dt, ..``, starting at ``x0``) fixes the part already run and
    ``region_offsets`` moves regions per step (a replan). A result always comes back for an answerable
    question: ``status`` is ``optimal``, ``infeasible`` (no plan), or ``time_limit`` (the best plan
    found and its gap, if any). Cached by every input that changes the answer (``use_cache``:
    :data:`stlreach_lite.cache.USE_CACHE`).
    """
    read, write = cache.policy(use_cache)
    options = _options(options, dt, settings)
    spec, x0, steps, executed, offsets = _question(sc, spec, x0, options, executed, region_offsets)
    inputs = _cache_inputs(sc, spec, x0, steps, options, executed, offsets)
    if read:
        hit = _load_plan(inputs)
        if hit is not None:
            hit.scenario = sc
            return hit
    start = time.perf_counter()
    m, x, u, rho = build_model(sc, spec, steps, executed, offsets, options)
    plan_ = _solve_plan(sc, spec, m, x, u, rho, options, time.perf_counter() - start)
    plan_.question, plan_.scenario = inputs, sc
    if write and plan_.status in ("optimal", "infeasible"):
        _save_plan(plan_)
    return plan_


def _options(options: PlanOptions | None, dt, settings: dict) -> PlanOptions:
    unknown = sorted(set(settings) - {f.name for f in dataclasses.fields(PlanOptions)})
    if unknown:
        raise TypeError(f"unknown plan option(s) {', '.join(unknown)}; PlanOptions has "
                        f"{', '.join(f.name for f in dataclasses.fields(PlanOptions))}")
    return dataclasses.replace(options or PlanOptions(), **settings, **({} if dt is None else {"dt": dt}))


def _question(sc: Scenario, spec, x0, options: PlanOptions, executed, region_offsets):
    """The planning question checked: ``(spec, x0, steps, executed, offsets)``, or a ``ValueError``
    that names what is wrong."""
    if isinstance(spec, str):
        spec = stl.parse(spec, sc.regions)
    dt, horizon = options.dt, options.horizon
    lo, hi = sc.state_bounds
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (sc.state_dim,):
        raise ValueError(f"x0 must have {sc.state_dim} components for scenario {sc.name}, got shape {x0.shape}")
    outside = np.flatnonzero((x0 < lo - 1e-9) | (x0 > hi + 1e-9))
    if outside.size:
        names = stl.STATE_NAMES
        detail = ", ".join(f"{names[i]} = {x0[i]:g} not in [{lo[i]:g}, {hi[i]:g}]" for i in outside)
        raise ValueError(f"x0 is outside the state bounds of scenario {sc.name}: {detail}")
    spec_steps = stl.required_steps(spec, dt) - 1
    steps = spec_steps if horizon is None else stl.whole_steps(horizon, dt)
    if steps < spec_steps:
        raise ValueError(f"horizon {horizon:g} s ({steps} steps) is shorter than the spec's horizon "
                         f"{spec.horizon():g} s ({spec_steps} steps at dt = {dt:g} s)")
    if spec.state_dim() > sc.state_dim:
        raise ValueError(f"the spec uses state index {spec.state_dim() - 1}, but scenario {sc.name} has "
                         f"{sc.state_dim} states")
    executed = x0[None] if executed is None else np.asarray(executed, dtype=float)
    if executed.ndim != 2 or executed.shape[1] != sc.state_dim or not np.array_equal(executed[0], x0):
        raise ValueError(f"executed must be the states at 0, dt, .. (shape (K + 1, {sc.state_dim})) starting at x0")
    if len(executed) > steps + 1 or not np.all(np.isfinite(executed)):
        raise ValueError(f"executed must be finite and at most {steps + 1} states long, got {len(executed)}")
    offsets = stl.check_offsets(spec, np.zeros((steps + 1, sc.state_dim)), region_offsets)
    return spec, x0, steps, executed, offsets


def encode(sc: Scenario, spec: stl.Formula | str, x0, dt: float | None = None, *, executed=None,
           region_offsets: dict | None = None, options: PlanOptions | None = None, **settings):
    """The MILP (:class:`stlreach_lite.lp.Model`) :func:`plan` would solve, without solving it:
    ``print(encode(...).describe())`` lists its rows."""
    options = _options(options, dt, settings)
    spec, x0, steps, executed, offsets = _question(sc, spec, x0, options, executed, region_offsets)
    return build_model(sc, spec, steps, executed, offsets, options)[0]


def _solve_plan(sc: Scenario, spec: stl.Formula, m, x: np.ndarray, u: np.ndarray, rho: int, options: PlanOptions,
                build_seconds: float) -> Plan:
    sol = solve_model(m, options.solver, options.time_limit, options.explain, options.verbose)
    states = inputs = rho_value = None
    if sol.x is not None:
        states = sol.x[x]
        inputs = sol.x[u] if len(u) else np.zeros((0, len(sc.input_limit)))
        rho_value = float(sol.x[rho])
    double = sc.dynamics == "double_integrator"
    return Plan(sol.status, rho_value, states, inputs, float(options.dt), options.model, options.solver, sol.seconds,
                build_seconds, m.size(), sol.gap, sol.conflicts, str(spec), bool(options.between_samples),
                bool(options.brake_inside and double))


# --------------------------------------------------------------------------------------------
# The plan cache


def _cache_inputs(sc: Scenario, spec: stl.Formula, x0, steps: int, options: PlanOptions, executed, offsets) -> dict:
    return {"what": "milp plan", "encoding": ENCODING_REVISION, "spec": str(spec),
            "regions": {name: list(box.extent) for name, box in sorted(spec.regions().items())},
            "state_bounds": [b.tolist() for b in sc.state_bounds],
            "input_bounds": [b.tolist() for b in sc.input_bounds],
            "dynamics": sc.dynamics, "x0": np.asarray(x0, float).tolist(), "steps": int(steps),
            "executed": np.asarray(executed, float).tolist(),
            "offsets": {name: np.asarray(v, float).tolist() for name, v in sorted(offsets.items())},
            **options.key_inputs()}


def _save_plan(p: Plan, folder: Path | None = None) -> None:
    """Into the plan cache, or into ``folder`` (:data:`SHIPPED_PLANS_DIR`) under the same key."""
    import json

    meta = {k: getattr(p, k) for k in ("status", "rho", "dt", "model", "solver", "solve_seconds", "build_seconds",
                                       "model_size", "gap", "conflicts", "spec", "between_samples", "brake_inside")}
    arrays = {"meta": np.array(json.dumps(meta))}
    if p.states is not None:
        arrays.update(states=p.states, inputs=p.inputs)
    cache.save("plans", p.question, arrays, folder)


def _load_plan(inputs: dict) -> Plan | None:
    """From the plan cache, else from the plans that ship with the package."""
    import json

    places = [("cache", cache.entry_path("plans", inputs)),
              ("shipped", cache.entry_path("plans", inputs, SHIPPED_PLANS_DIR))]
    hit, source = cache.first_stored(places, cache.read_arrays)
    if hit is None:
        return None
    meta = json.loads(str(hit["meta"]))
    return Plan(states=hit.get("states"), inputs=hit.get("inputs"), source=source, question=inputs, **meta)
