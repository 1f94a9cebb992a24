"""stlpy's box benchmarks as scenarios: :func:`from_stlpy` turns ``ReachAvoid``, ``EitherOr``,
``NarrowPassage``, ``DoorPuzzle``, ``RandomMultitarget`` and ``SteppingStones`` into a
:class:`~stlreach_lite.scenarios.Scenario` every layer takes, with the same specification.
"""

from __future__ import annotations

from .scenarios import Scenario
from .stl import format_number


def from_stlpy(benchmark, *, dt: float = 1.0, v_max: float = 1.0, a_max: float = 0.5,
               name: str | None = None) -> Scenario:
    """One of stlpy's box benchmarks as a scenario: its regions, its roles and its specification, with
    windows of ``benchmark.T`` steps read as ``T * dt`` seconds.

    ``ReachAvoid``, ``EitherOr``, ``NarrowPassage``, ``DoorPuzzle`` (its ``N`` doors), ``RandomMultitarget``
    and ``SteppingStones``. stlpy gives no bounds; these are ours: the map is the field of view stlpy
    draws the benchmark in (``[0, 10]^2``; ``NarrowPassage`` ``[0, 12]^2``; ``DoorPuzzle`` ``[0, 15] x
    [0, 10]``), ``|v_i| <= v_max`` and ``|u_i| <= a_max`` (scenario 1's 1 m/s and 0.5 m/s^2 by default).
    Regions are named ``O1, O2, ...`` (obstacles), ``T1, T2`` (either-or targets), ``G1, G2`` (goals of
    the narrow passage), ``D1, K1, ...`` (doors and keys), ``T<group>_<j>`` (multitarget groups) and
    ``S1, S2, ...`` (stepping stones, the last one the target). The spec is the same formula as stlpy's
    ``GetSpecification()``, checked on stlpy's signal layout ``[p; v; u]`` in ``tests/test_scenarios.py``.
    """
    kind = type(benchmark).__name__
    T = float(benchmark.T) * dt
    t = format_number(T)
    regions: dict[str, tuple] = {}
    roles: dict[str, str] = {}

    def add(region: str, extent, role: str) -> str:
        regions[region], roles[region] = tuple(float(v) for v in extent), role
        return region

    def avoid(names: list[str]) -> str:
        return "(" + " & ".join(f"!{n}" for n in names) + ")"

    def any_of(names: list[str]) -> str:
        return "(" + " | ".join(names) + ")"

    hi = (10.0, 10.0)
    if kind == "ReachAvoid":
        add("goal", benchmark.goal_bounds, "goal")
        add("O", benchmark.obstacle_bounds, "obstacle")
        text = f"G[0,{t}] !O & F[0,{t}] goal"
    elif kind == "EitherOr":
        add("goal", benchmark.goal, "goal")
        add("T1", benchmark.target_one, "target")
        add("T2", benchmark.target_two, "target")
        add("O", benchmark.obstacle, "obstacle")
        dwell = format_number(benchmark.T_dwell * dt)
        text = (f"F[0,{format_number(T - benchmark.T_dwell * dt)}] (G[0,{dwell}] T1 | G[0,{dwell}] T2) & G[0,{t}] !O"
                f" & F[0,{t}] goal")
    elif kind == "NarrowPassage":
        hi = (12.0, 12.0)
        obstacles = [add(f"O{i + 1}", b, "obstacle") for i, b in enumerate(benchmark.obstacles)]
        goals = [add(f"G{i + 1}", b, "goal") for i, b in enumerate(benchmark.goals)]
        text = f"F[0,{t}] {any_of(goals)} & G[0,{t}] {avoid(obstacles)}"
    elif kind == "DoorPuzzle":
        hi = (15.0, 10.0)
        obstacles = [add(f"O{i}", getattr(benchmark, f"obs{i}_bounds"), "obstacle") for i in range(1, 6)]
        add("goal", benchmark.goal_bounds, "goal")
        keys = []
        for i in range(1, benchmark.N + 1):
            add(f"D{i}", getattr(benchmark, f"door{i}_bounds"), "door")
            add(f"K{i}", getattr(benchmark, f"key{i}_bounds"), "key")
            keys.append(f"(!D{i} U[0,{t}] K{i})")
        text = f"G[0,{t}] {avoid(obstacles)} & {' & '.join(keys)} & F[0,{t}] goal"
    elif kind == "RandomMultitarget":
        obstacles = [add(f"O{i + 1}", b, "obstacle") for i, b in enumerate(benchmark.obstacles)]
        groups = [[add(f"T{g + 1}_{j + 1}", b, "target") for j, b in enumerate(group)]
                  for g, group in enumerate(benchmark.targets)]
        text = " & ".join([f"G[0,{t}] {avoid(obstacles)}"] + [f"F[0,{t}] {any_of(group)}" for group in groups])
    elif kind == "SteppingStones":
        stones = [add(f"S{i + 1}", b, "road") for i, b in enumerate(benchmark.stones)]
        roles[stones[-1]] = "goal"
        text = f"G[0,{t}] {any_of(stones)} & F[0,{t}] {stones[-1]}"
    else:
        raise ValueError(f"no scenario for stlpy's {kind}; from_stlpy takes ReachAvoid, EitherOr, NarrowPassage, "
                         "DoorPuzzle, RandomMultitarget and SteppingStones")
    return Scenario(
        name=name or f"stlpy_{kind}", title=f"stlpy's {kind}", regions=regions, roles=roles,
        state_bounds=([0, 0, -v_max, -v_max], [*hi, v_max, v_max]),  # Scenario makes float arrays of them
        input_bounds=([-a_max, -a_max], [a_max, a_max]), spec_template=_fixed_spec(text, T),
        default_T=T, paper_ref="stlpy.benchmarks", notes=f"stlpy's {kind}; windows of {benchmark.T} steps of {dt:g} s",
    )


def _fixed_spec(text: str, T: float):
    """A spec written for one mission time ``T`` (a benchmark's): asking another is an error."""

    def spec(asked: float) -> str:
        if abs(asked - T) > 1e-9:
            raise ValueError(f"this scenario's spec is written for T = {format_number(T)} s (the benchmark's); "
                             f"make the benchmark with another T for {format_number(asked)} s")
        return text

    return spec
