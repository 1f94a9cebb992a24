"""The paper's three scenarios and the two-target conflict toy.

Every scenario has named regions (boxes over ``(p_x, p_y)``, extents ``(xmin, xmax, ymin, ymax)``),
state bounds over ``(p_x, p_y, v_x, v_y)`` (``(p_x, p_y)`` for the single-integrator toy), input
bounds, and its specification as text and as a formula for a mission time ``T`` in seconds::

    sc = scenarios.get("either_or")
    sc.spec_text(10)   # 'F[0,5] (G[0,5] T1 | G[0,5] T2) & G[0,10] !O & F[0,10] goal'
    sc.spec(10)        # the parsed formula

The dynamics are the double integrator ``p' = v, v' = u`` of section 4.1 (``A = [[0, I], [0, 0]]`` in
continuous time; the paper's ``A = [[I, I], [0, I]]`` is stlpy's discrete model at ``dt = 1``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from . import stl
from .regions import Box
from .stl import format_number

#: Region roles, drawn in the paper's colours by :mod:`stlreach_lite.plotting`.
ROLES = ("target", "goal", "obstacle", "door", "key", "road", "gate")


DYNAMICS = ("double_integrator", "single_integrator")


class ReadOnlyMapping(dict):
    """A scenario's ``regions`` and ``roles``: a dict that refuses changes, so that a scenario (frozen,
    hashed by content, a cache key's input) cannot change under a cell that holds it. A changed map is
    a new scenario: :meth:`Scenario.moved`, :meth:`Scenario.grown`, :meth:`Scenario.with_regions`."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("a scenario's regions and roles are read-only: make a new scenario with "
                        "sc.moved({name: (dx, dy)}), sc.grown(...), sc.with_regions(...) or dataclasses.replace")

    __setitem__ = __delitem__ = __ior__ = update = pop = popitem = clear = setdefault = _refuse

    def __reduce__(self):  # pickles (to a worker) as a plain dict's items, without __setitem__
        return (type(self), (dict(self),))


@dataclass(frozen=True, eq=False)
class Scenario:
    """A map of boxes, its bounds, its dynamics and its mission: what every layer (HJ, MILP, MPC, the
    Monte Carlo and the monitor) reads. Build your own with the constructor::

        sc = Scenario("corridor", "A corridor", regions={"A": (1, 2, 1, 2), "wall": (4, 5, 0, 6),
                      "goal": Box.from_extent(8, 9, 1, 2)}, roles={"A": "target", "wall": "obstacle",
                      "goal": "goal"}, state_bounds=([0, 0, -1, -1], [10, 10, 1, 1]),
                      input_bounds=([-0.5, -0.5], [0.5, 0.5]),
                      spec_template="F[0,{T}] A & G[0,{T}] !wall & F[0,{T}] goal", default_T=20)

    - ``regions``: name -> :class:`~stlreach_lite.regions.Box`, or its extent ``(xmin, xmax, ymin,
      ymax)``; each must lie at least partly on the map (the position bounds).
    - ``roles``: name -> one of :data:`ROLES` for every region (``obstacle`` regions are what the MPC's
      barriers keep out of).
    - ``state_bounds``: ``(lo, hi)`` over the state, ``(p, v)`` per axis for the double integrator
      (``(p_x, p_y, v_x, v_y)``), ``p`` for the single integrator; ``lo < hi``.
    - ``input_bounds``: ``(lo, hi)`` per axis, symmetric (``lo = -hi``): the HJ Hamiltonian, the MPC's
      braking set and the monitor all read ``|u_i| <= a_max_i`` (:attr:`input_limit`), so asymmetric
      bounds are refused rather than read four ways.
    - ``spec_template``: the mission as text with ``{T}`` for the mission time (or a callable
      ``T -> text``); it may name only the scenario's regions. ``None``: no spec of its own.
    - ``dynamics``: one of :data:`DYNAMICS`.

    Scenarios compare and hash by content (the spec as written at ``default_T``).
    """

    name: str
    title: str
    regions: dict[str, Box]
    roles: dict[str, str]
    state_bounds: tuple[np.ndarray, np.ndarray]
    input_bounds: tuple[np.ndarray, np.ndarray]
    spec_template: Callable[[float], str] | str | None = field(repr=False)
    default_T: float
    dynamics: str = "double_integrator"
    paper_ref: str = ""
    notes: str = ""

    def __post_init__(self) -> None:
        if self.dynamics not in DYNAMICS:
            raise ValueError(f"scenario {self.name}: unknown dynamics {self.dynamics!r}; use one of "
                             f"{', '.join(DYNAMICS)}")
        state, inputs = _checked_bounds(self.name, "state", self.state_bounds), _checked_bounds(
            self.name, "input", self.input_bounds)
        axes = len(state[0]) // 2 if self.dynamics == "double_integrator" else len(state[0])
        if self.dynamics == "double_integrator" and len(state[0]) % 2:
            raise ValueError(f"scenario {self.name}: a double integrator's state is (p, v) per axis, "
                             f"got {len(state[0])} state bounds")
        if len(inputs[0]) != axes:
            raise ValueError(f"scenario {self.name}: {axes} axes need {axes} input bounds, got {len(inputs[0])}")
        if not np.allclose(inputs[0], -inputs[1]):
            raise ValueError(f"scenario {self.name}: input bounds must be symmetric (lo = -hi), got lo "
                             f"{inputs[0].tolist()} and hi {inputs[1].tolist()}: the HJ Hamiltonian, the MPC's "
                             "braking set and the monitor read |u_i| <= a_max_i")
        object.__setattr__(self, "state_bounds", state)
        object.__setattr__(self, "input_bounds", inputs)
        regions = {name: _as_box(self.name, name, box) for name, box in dict(self.regions).items()}
        for name, box in regions.items():
            if max(box.dims) >= axes:
                raise ValueError(f"scenario {self.name}: region {name!r} is over dims {box.dims}, but the map has "
                                 f"{axes} position axes")
            lo, hi = state[0][list(box.dims)], state[1][list(box.dims)]
            if not (np.all(np.array(box.lo) < hi) and np.all(np.array(box.hi) > lo)):
                raise ValueError(f"scenario {self.name}: region {name!r} at extent {box.extent} lies off the map "
                                 f"(position bounds {lo.tolist()} to {hi.tolist()})")
        object.__setattr__(self, "regions", ReadOnlyMapping(regions))
        roles = dict(self.roles)
        missing, extra = sorted(set(regions) - set(roles)), sorted(set(roles) - set(regions))
        if missing or extra:
            raise ValueError(f"scenario {self.name}: every region needs one role"
                             + (f"; no role for {', '.join(missing)}" if missing else "")
                             + (f"; roles for unknown regions {', '.join(extra)}" if extra else ""))
        unknown = sorted({r for r in roles.values() if r not in ROLES})
        if unknown:
            raise ValueError(f"scenario {self.name}: unknown role(s) {', '.join(unknown)}; roles are "
                             f"{', '.join(ROLES)}")
        object.__setattr__(self, "roles", ReadOnlyMapping(roles))
        if not (isinstance(self.default_T, (int, float)) and math.isfinite(self.default_T) and self.default_T > 0):
            raise ValueError(f"scenario {self.name}: default_T must be a positive number of seconds, "
                             f"got {self.default_T!r}")
        object.__setattr__(self, "default_T", float(self.default_T))
        if isinstance(self.spec_template, str) and "{T}" not in self.spec_template:
            raise ValueError(f"scenario {self.name}: the spec template must say {{T}} where the mission time "
                             f"goes, got {self.spec_template!r}")
        if self.spec_template is not None:
            stl.parse(self.spec_text(), regions)  # names only known regions, or a pointed STLSyntaxError

    def _content(self) -> tuple:
        return (self.name, self.title, tuple((n, b.lo, b.hi, b.dims) for n, b in sorted(self.regions.items())),
                tuple(sorted(self.roles.items())), tuple(tuple(b.tolist()) for b in self.state_bounds),
                tuple(tuple(b.tolist()) for b in self.input_bounds), self.dynamics, self.default_T,
                None if self.spec_template is None else self.spec_text(), self.paper_ref, self.notes)

    def __eq__(self, other) -> bool:
        return isinstance(other, Scenario) and self._content() == other._content()

    def __hash__(self) -> int:
        return hash(self._content())

    @property
    def input_limit(self) -> np.ndarray:
        """``a_max``: ``|u_i| <= a_max_i``, the one reading of the (symmetric) input bounds."""
        return self.input_bounds[1].copy()

    @property
    def state_dim(self) -> int:
        return len(self.state_bounds[0])

    @property
    def position_bounds(self) -> tuple[float, float, float, float]:
        lo, hi = self.state_bounds
        return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))

    def spec_text(self, T: float | None = None) -> str:
        """The spec's text for mission time ``T`` seconds (default :attr:`default_T`)."""
        if self.spec_template is None:
            raise ValueError(f"scenario {self.name} has no spec of its own: parse one with "
                             "stl.parse(text, sc.regions)")
        T = self.default_T if T is None else float(T)
        if isinstance(self.spec_template, str):
            return self.spec_template.replace("{T}", format_number(T))
        return self.spec_template(T)

    def spec(self, T: float | None = None) -> stl.Formula:
        """The specification for mission time ``T`` seconds (default :attr:`default_T`)."""
        T = self.default_T if T is None else float(T)
        return stl.parse(self.spec_text(T), self.regions)

    @property
    def obstacles(self) -> list[str]:
        """The regions of role ``obstacle``, in the scenario's order: what the MPC's barriers keep out of
        and a plan's clearance is measured to, whether or not the spec names them."""
        return [name for name, role in self.roles.items() if role == "obstacle"]

    def in_bounds(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        lo, hi = self.state_bounds
        return np.all((x >= lo - 1e-12) & (x <= hi + 1e-12), axis=-1)

    def moved(self, offsets: dict[str, tuple[float, float]]) -> Scenario:
        """The same scenario (spec, bounds, grid) with the named regions translated: ``sc.moved({"O": (1.0,
        -0.5)})`` moves the obstacle 1 m right and 0.5 m down. A region that lay inside the map must stay
        inside it; any region must keep some part on the map."""
        moved = dict(self.regions)
        for name, offset in offsets.items():
            if name not in self.regions:
                raise ValueError(f"scenario {self.name} has no region {name!r}; its regions are "
                                 f"{', '.join(sorted(self.regions))}")
            box = self.regions[name]
            shift = np.asarray(offset, dtype=float).reshape(-1)
            if shift.shape != (len(box.dims),) or not np.all(np.isfinite(shift)):
                raise ValueError(f"the move of {name!r} must be {len(box.dims)} finite numbers (metres per axis "
                                 f"{box.dims}), got {offset!r}")
            new = box.shifted(shift)
            lo, hi = self.state_bounds[0][list(box.dims)], self.state_bounds[1][list(box.dims)]
            was_inside = bool(np.all(np.array(box.lo) >= lo - 1e-9) and np.all(np.array(box.hi) <= hi + 1e-9))
            out = np.maximum(lo - np.array(new.lo), np.array(new.hi) - hi).max()
            overlaps = bool(np.all(np.array(new.lo) < hi) and np.all(np.array(new.hi) > lo))
            if (was_inside and out > 1e-9) or not overlaps:
                raise ValueError(f"moving {name!r} by {tuple(shift.tolist())} puts it at extent {new.extent}, "
                                 f"{out:g} m beyond the map {self.position_bounds}")
            moved[name] = new
        label = ", ".join(f"{n} by ({', '.join(f'{v:+g}' for v in o)})" for n, o in offsets.items())
        return replace(self, regions=moved, title=f"{self.title}, {label} m" if offsets else self.title)

    def grown(self, margins: dict[str, float]) -> Scenario:
        """The same scenario with the named regions grown by ``margins[name]`` metres on every side:
        ``milp.plan(sc.grown({"O": 1.0}), ...)`` plans around an obstacle that may move with that much
        room (the plan's spec still names ``O``; execute and evaluate it on ``sc``)."""
        grown = dict(self.regions)
        for name, margin in margins.items():
            if name not in self.regions:
                raise ValueError(f"scenario {self.name} has no region {name!r}; its regions are "
                                 f"{', '.join(sorted(self.regions))}")
            if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 0):
                raise ValueError(f"the margin of {name!r} must be a finite number of metres >= 0, got {margin!r}")
            box = self.regions[name]
            grown[name] = Box(tuple(np.subtract(box.lo, margin).tolist()), tuple(np.add(box.hi, margin).tolist()),
                              box.dims)
        label = ", ".join(f"{n} grown by {m:g} m" for n, m in margins.items())
        return replace(self, regions=grown, title=f"{self.title}, {label}" if margins else self.title)

    def without(self, *names: str) -> Scenario:
        """The same map without the named regions, and without a spec (which may name them): to draw
        the rest of a map."""
        unknown = sorted(set(names) - set(self.regions))
        if unknown:
            raise ValueError(f"scenario {self.name} has no region {', '.join(map(repr, unknown))}")
        return replace(self, regions={k: v for k, v in self.regions.items() if k not in names},
                       roles={k: v for k, v in self.roles.items() if k not in names}, spec_template=None)

    def with_regions(self, regions: dict[str, Box], name: str | None = None) -> Scenario:
        """The same dynamics and bounds with other regions, each a target, and no spec of its own
        (pass a spec text to :func:`stl.parse` with ``sc.regions``): toy instances for tests and notebooks.
        The new name picks the grid: a name with a tuned resolution (:data:`reach.RESOLUTION`) keeps it, any
        other gets one from the map's geometry (:func:`stlreach_lite.grid.geometric_points`)."""
        return replace(self, name=name or f"{self.name}_variant", title=name or f"{self.title} (variant)",
                       regions=dict(regions), roles={k: "target" for k in regions}, spec_template=None,
                       paper_ref="", notes="")


def _checked_bounds(scenario: str, kind: str, bounds) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` as float arrays of one length, finite, with ``lo < hi``; else a pointed error."""
    try:
        lo, hi = (np.asarray(b, dtype=float).reshape(-1) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"scenario {scenario}: {kind} bounds must be (lo, hi), two sequences of numbers, "
                         f"got {bounds!r}") from None
    if lo.shape != hi.shape or not lo.size:
        raise ValueError(f"scenario {scenario}: {kind} bounds lo and hi must have one length, got {lo.size} "
                         f"and {hi.size}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError(f"scenario {scenario}: {kind} bounds must be finite, got {lo.tolist()} and {hi.tolist()}")
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        raise ValueError(f"scenario {scenario}: {kind} bound {int(bad[0])} has lo {lo[bad[0]]:g} >= hi {hi[bad[0]]:g}")
    return lo, hi


def _as_box(scenario: str, name: str, region) -> Box:
    if isinstance(region, Box):
        return region
    try:
        values = [float(v) for v in region]
    except (TypeError, ValueError):
        values = []
    if len(values) != 4:
        raise ValueError(f"scenario {scenario}: region {name!r} must be a Box or an extent (xmin, xmax, ymin, ymax), "
                         f"got {region!r}")
    return Box.from_extent(*values)


def free_space(regions: dict[str, Box], hi: tuple[float, float] = (10.0, 10.0)) -> Scenario:
    """The double integrator of scenario 1 (``|v_i| <= 1``, ``|u_i| <= 0.5``) on the map
    ``[0, hi_x] x [0, hi_y]`` with only ``regions`` (targets): the closed-form checks of the HJ engine."""
    return replace(_either_or().with_regions(regions, "free_space"), state_bounds=_bounds([0, 0, -1, -1], [*hi, 1, 1]))


def either_or_vertical() -> Scenario:
    """Scenario 1 along ``p_y`` alone: the state ``(p_y, v_y)`` in ``[0, 15] x [-1, 1]``, ``|u| <= 0.5``,
    T2 as ``4.5 <= p_y <= 5.5`` and the goal as ``8 <= p_y <= 9``, and the spec
    ``F[0,T-5] G[0,5] T2 & F[0,T] goal``. A state with ``p_x`` inside T2's and the goal's common
    range and ``v_x = 0`` meets scenario 1's spec through T2 exactly when this one does, and a grid of
    ``n`` cells here has the full map's grid lines in ``p_y``: the engine's convergence is measured on it
    at a thousandth of the cost (:func:`stlreach_lite.closed_form.dwell_then_touch_margin` is its truth)."""
    regions = {"T2": Box((4.5,), (5.5,), (0,)), "goal": Box((8.0,), (9.0,), (0,))}

    def spec(T: float) -> str:
        if T < 5:
            raise ValueError(f"scenario either_or_vertical needs T >= 5 s (the dwell is 5 s), got {T}")
        return f"F[0,{_n(T - 5)}] G[0,5] T2 & F[0,{_n(T)}] goal"

    return Scenario(
        name="either_or_vertical",
        title="Scenario 1 along p_y: the T2 dwell, then the goal",
        regions=regions,
        roles={"T2": "target", "goal": "goal"},
        state_bounds=_bounds([0, -1], [15, 1]),
        input_bounds=_bounds([-0.5], [0.5]),
        spec_template=spec,
        default_T=10.0,
        paper_ref="Fig. 1 (its p_y axis through T2)",
    )


def _n(value: float) -> str:
    return format_number(value)


def _bounds(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    return (np.array(lo, dtype=float), np.array(hi, dtype=float))


def _either_or() -> Scenario:
    """Scenario 1 (section 4.2), stlpy's ``EitherOr`` benchmark with the paper's bounds.

    ``F[0,T-5](G[0,5] T1 | G[0,5] T2) & G[0,T] !O & F[0,T] goal``, ``p in [0,15]^2``,
    ``|v_i| <= 1``, ``|u_i| <= 0.5``; the paper shows ``T = 8`` (Fig. 1 centre) and ``T = 10``.
    """
    regions = {
        "T1": Box.from_extent(1, 2, 6, 7),
        "T2": Box.from_extent(7, 8, 4.5, 5.5),
        "O": Box.from_extent(3, 5, 4, 6),
        "goal": Box.from_extent(7, 8, 8, 9),
    }

    def spec(T: float) -> str:
        if T < 5:
            raise ValueError(f"scenario either_or needs T >= 5 s (the dwell is 5 s), got {T}")
        return f"F[0,{_n(T - 5)}] (G[0,5] T1 | G[0,5] T2) & G[0,{_n(T)}] !O & F[0,{_n(T)}] goal"

    return Scenario(
        name="either_or",
        title="Scenario 1: either-or",
        regions=regions,
        roles={"T1": "target", "T2": "target", "O": "obstacle", "goal": "goal"},
        state_bounds=_bounds([0, 0, -1, -1], [15, 15, 1, 1]),
        input_bounds=_bounds([-0.5, -0.5], [0.5, 0.5]),
        spec_template=spec,
        default_T=10.0,
        paper_ref="Fig. 1, eq. (scen1_stl)",
        notes="Geometry from stlpy's examples/either_or.py; bounds from the paper.",
    )


def _intersection() -> Scenario:
    """Scenario 2 (section 4.3), the paper's own intersection; the geometry below is ours.

    The paper gives only ``p_x in [-1,1]``, ``p_y in [-2,2]``, ``|v_i| <= 0.3``, ``|u_i| <= 1`` and
    the roads ``r1: |p_y| <= 0.5`` and ``r2: |p_x| <= 0.5`` (a plus-shaped crossing). We chose:

    - goals ``g1 = (-0.3, 0.3, 1.4, 1.8)`` at the top of the vertical road and
      ``g2 = (0.6, 0.95, -0.3, 0.3)`` at the right end of the horizontal road;
    - gates ``t1 = (0.5, 0.6, -0.5, 0.5)``, the mouth of the right arm (no entry before ``g1``, so
      ``g1`` must come before ``g2``), and ``t2 = (-0.5, 0.5, -1.1, -1.0)`` across the lower arm
      (no passage before ``g2``: states below it start behind a closed gate);
    - obstacles ``O1 = (-0.5, -0.15, 0.8, 1.0)`` and ``O2 = (0.15, 0.5, 0.8, 1.0)`` leaving a
      0.3 m gap on the way to ``g1``, and ``O3 = (-1.0, -0.7, -0.5, -0.2)`` in the left arm.

    At ``|v| <= 0.3`` m/s the tour g1 -> g2 from the crossing takes about 7 s, so ``T = 10`` and
    ``T = 11`` feasible sets differ by a visible band. The paper's formula repeats
    ``(!t1 U g1)``; it means ``(!t1 U[0,T] g1) & (!t2 U[0,T] g2)``, used here.
    """
    regions = {
        "r1": Box.from_extent(-1, 1, -0.5, 0.5),
        "r2": Box.from_extent(-0.5, 0.5, -2, 2),
        "g1": Box.from_extent(-0.3, 0.3, 1.4, 1.8),
        "g2": Box.from_extent(0.6, 0.95, -0.3, 0.3),
        "t1": Box.from_extent(0.5, 0.6, -0.5, 0.5),
        "t2": Box.from_extent(-0.5, 0.5, -1.1, -1.0),
        "O1": Box.from_extent(-0.5, -0.15, 0.8, 1.0),
        "O2": Box.from_extent(0.15, 0.5, 0.8, 1.0),
        "O3": Box.from_extent(-1.0, -0.7, -0.5, -0.2),
    }

    def spec(T: float) -> str:
        t = _n(T)
        return (
            f"G[0,{t}] (!O1 & !O2 & !O3) & G[0,{t}] (r1 | r2) & (!t1 U[0,{t}] g1) & (!t2 U[0,{t}] g2)"
        )

    return Scenario(
        name="intersection",
        title="Scenario 2: intersection",
        regions=regions,
        roles={
            "r1": "road", "r2": "road", "g1": "goal", "g2": "goal", "t1": "gate", "t2": "gate",
            "O1": "obstacle", "O2": "obstacle", "O3": "obstacle",
        },
        state_bounds=_bounds([-1, -2, -0.3, -0.3], [1, 2, 0.3, 0.3]),
        input_bounds=_bounds([-1, -1], [1, 1]),
        spec_template=spec,
        default_T=10.0,
        paper_ref="Fig. 2, section 4.3",
        notes="Geometry chosen here (the paper gives only bounds and roads); see the docstring.",
    )


def _door_key() -> Scenario:
    """Scenario 3 (appendix A), stlpy's ``DoorPuzzle`` with two doors.

    ``(!D1 U[0,T] K1) & (!D2 U[0,T] K2) & F[0,T] goal & G[0,T] (!O1 & ... & !O5)``,
    ``p in [0,15] x [0,10]``, ``|v_i| <= 2``, ``|u_i| <= 0.5``, ``T = 20``.
    """
    regions = {
        "goal": Box.from_extent(14.1, 14.9, 4.1, 5.9),
        "O1": Box.from_extent(8, 15.01, -0.01, 4),
        "O2": Box.from_extent(8, 15.01, 6, 10.01),
        "O3": Box.from_extent(3.5, 5, -0.01, 2.5),
        "O4": Box.from_extent(-0.01, 2.5, 4, 6),
        "O5": Box.from_extent(3.5, 5, 7.5, 10.01),
        "D1": Box.from_extent(12.8, 14, 3.99, 6.01),
        "D2": Box.from_extent(11.5, 12.7, 3.99, 6.01),
        "K1": Box.from_extent(1, 2, 1, 2),
        "K2": Box.from_extent(1, 2, 8, 9),
    }

    def spec(T: float) -> str:
        t = _n(T)
        return (
            f"(!D1 U[0,{t}] K1) & (!D2 U[0,{t}] K2) & F[0,{t}] goal"
            f" & G[0,{t}] (!O1 & !O2 & !O3 & !O4 & !O5)"
        )

    roles = {name: "obstacle" for name in ("O1", "O2", "O3", "O4", "O5")}
    roles.update({"goal": "goal", "D1": "door", "D2": "door", "K1": "key", "K2": "key"})
    return Scenario(
        name="door_key",
        title="Scenario 3: door and key",
        regions=regions,
        roles=roles,
        state_bounds=_bounds([0, 0, -2, -2], [15, 10, 2, 2]),
        input_bounds=_bounds([-0.5, -0.5], [0.5, 0.5]),
        spec_template=spec,
        default_T=20.0,
        paper_ref="Fig. 3, appendix A",
        notes="Geometry from stlpy's DoorPuzzle (N=2); bounds from the paper.",
    )


def _conflict() -> Scenario:
    """The conflict toy of section 3.2.1: ``F[0,T] A & F[0,T] B`` for a single integrator.

    ``p' = u``, ``|u_i| <= 1``, ``p in [-5,5]^2``, ``A = (-3.5,-2.5,-0.5,0.5)``,
    ``B = (2.5,3.5,-0.5,0.5)``, ``T = 7``. Each target alone is reachable from most of the map, but
    visiting both takes the sum of two legs: the intersection of the two single-target sets
    wrongly accepts the states far from the segment between them.
    """
    regions = {"A": Box.from_extent(-3.5, -2.5, -0.5, 0.5), "B": Box.from_extent(2.5, 3.5, -0.5, 0.5)}

    def spec(T: float) -> str:
        return f"F[0,{_n(T)}] A & F[0,{_n(T)}] B"

    return Scenario(
        name="conflict",
        title="Conflict toy: F A and F B",
        regions=regions,
        roles={"A": "target", "B": "target"},
        state_bounds=_bounds([-5, -5], [5, 5]),
        input_bounds=_bounds([-1, -1], [1, 1]),
        spec_template=spec,
        default_T=7.0,
        dynamics="single_integrator",
        paper_ref="section 3.2.1, 'Example of conflict'",
    )


_FACTORIES = {
    "either_or": _either_or,
    "intersection": _intersection,
    "door_key": _door_key,
    "conflict": _conflict,
}

NAMES = tuple(_FACTORIES)


def get(name: str) -> Scenario:
    """``either_or``, ``intersection``, ``door_key`` or ``conflict``."""
    try:
        return _FACTORIES[name]()
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known scenarios: {', '.join(NAMES)}") from None
