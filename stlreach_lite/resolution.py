r"""What a grid resolves of a map, said before anything is solved (``reach.resolution``).

An HJ value on a grid of cell ``\Delta x`` is exact only for geometry the grid can see. Three things
go wrong, not all in the same direction:

- **A narrow target or dwell set** (a region the spec must reach or stay in: a target, goal, key,
  gate or road) that spans fewer grid points on an axis than the scheme's stencil
  (:data:`~stlreach_lite.grid.STENCIL_POINTS`: WENO5 needs 5): the scheme's interpolant overshoots
  inside it, and values may lie *below* the truth, so the set may hold states that cannot meet the
  spec (not conservative).
- **A narrow passage** between two keep-out regions, or between one and the map's edge, narrower
  than :data:`~stlreach_lite.grid.MIN_GAP_CELLS` cells: each wall is inflated by half a cell, so the
  grid may close it (values *above* the truth: conservative), or, where its edges fall well between
  the nodes, keep it open. ``benchmarks/bench_resolution.py`` measures both, and one more thing: where
  ENO2 or WENO5 keeps a passage of a few cells open, the value beyond it lies *below* the truth (by
  about a cell at 1.5 to 2.5 cells wide, less at 4, none at 8; the first-order scheme does not), so
  a margin read there is optimistic even when the passage is resolved.
- **A thin wall**: a keep-out region thinner than :data:`~stlreach_lite.grid.MIN_WALL_CELLS` cell on
  an axis lets the value through (a start behind a solid wall half a cell thick reads feasible): below
  the truth.

:func:`resolution` counts all three for a scenario's regions (those of a spec, if given) on the grid
that ``reach.feasible_set`` would use with the same options; ``tube.describe()`` carries its lines.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import stl
from .grid import (
    MIN_GAP_CELLS,
    MIN_WALL_CELLS,
    STENCIL_POINTS,
    GridSpec,
    default_accuracy,
    default_grid,
    geometric_points,
    has_tuned_resolution,
    keep_out_regions,
    passages,
    points_inside,
    wall_thicknesses,
)
from .scenarios import Scenario


@dataclass(frozen=True)
class RegionSpan:
    """How many grid points of ``axis`` lie inside region ``name`` (``needed``: the stencil's)."""

    name: str
    axis: str
    points: int
    needed: int
    role: str = "target"

    @property
    def resolved(self) -> bool:
        return self.points >= self.needed

    def line(self) -> str:
        verdict = "resolved" if self.resolved else (
            f"under-resolved (< {self.needed}, the scheme's stencil): values inside may lie below the truth")
        return f"{self.role} {self.name} spans {self.points} grid points in {self.axis}: {verdict}"


@dataclass(frozen=True)
class Passage:
    """The free width between keep-out region ``wall`` and ``other`` (a region, or ``"edge"``) along ``axis``."""

    wall: str
    other: str
    axis: str
    metres: float
    cells: float

    @property
    def resolved(self) -> bool:
        return self.cells >= MIN_GAP_CELLS - 1e-9

    def line(self) -> str:
        between = f"{self.wall} and the map's edge" if self.other == "edge" else f"{self.wall} and {self.other}"
        verdict = "resolved" if self.resolved else (
            f"under-resolved (< {MIN_GAP_CELLS:g} cells): the inflated walls may close it (conservative), or "
            "it stays open where its edges fall between the nodes")
        return f"passage between {between} in {self.axis}: {self.metres:.3g} m = {self.cells:.2f} cells: {verdict}"


@dataclass(frozen=True)
class Wall:
    """How many position cells thick keep-out region ``name`` is along ``axis``."""

    name: str
    axis: str
    metres: float
    cells: float

    @property
    def resolved(self) -> bool:
        return self.cells >= MIN_WALL_CELLS - 1e-9

    def line(self) -> str:
        verdict = "resolved" if self.resolved else (
            f"under-resolved (< {MIN_WALL_CELLS:g} cell): values may leak through it (below the truth)")
        return f"wall {self.name} is {self.metres:.3g} m = {self.cells:.2f} cells thick in {self.axis}: {verdict}"


@dataclass(frozen=True)
class Resolution:
    """:func:`resolution`'s answer: every target's span and every passage's width on ``grid``."""

    scenario: str
    grid: GridSpec
    accuracy: str
    spans: tuple[RegionSpan, ...]
    passages: tuple[Passage, ...]
    walls: tuple[Wall, ...]
    source: str  # where the grid came from: "given", "tuned", "geometry" or "geometry, capped"
    wanted: tuple[int, ...] | None = None  # what the geometry asked for, where a cap cut it

    @property
    def unresolved(self) -> tuple[RegionSpan | Wall | Passage, ...]:
        return tuple(x for x in (*self.spans, *self.walls, *self.passages) if not x.resolved)

    @property
    def resolved(self) -> bool:
        return not self.unresolved

    def summary(self) -> str:
        """One line: the grid, and what it does not resolve."""
        head = (f"grid {'x'.join(map(str, self.grid.points))} cells ({self.source}, accuracy {self.accuracy}): "
                f"{len(self.spans)} target spans, {len(self.walls)} wall thicknesses, {len(self.passages)} passages")
        if self.resolved:
            return head + ", all resolved"
        return head + f"; under-resolved: {self.what_is_unresolved()}"

    def what_is_unresolved(self) -> str:
        """Each under-resolved span or passage in a few words, ``"; "``-separated ("" if none)."""
        return "; ".join(_short(x) for x in self.unresolved)

    def lines(self) -> list[str]:
        """The summary, then one line per under-resolved span or passage (what ``tube.describe()`` shows)."""
        out = [self.summary()]
        if self.wanted is not None:
            out.append(f"  the geometry asked for {'x'.join(map(str, self.wanted))} cells; this fidelity's cap "
                       "(grid.GRID_CAP) allows the grid above")
        out += [f"  {x.line()}" for x in self.unresolved]
        return out

    def __str__(self) -> str:
        rows = [self.summary()] + (self.lines()[1:2] if self.wanted is not None else [])
        rows += [f"  {x.line()}" for x in (*self.spans, *self.walls, *self.passages)]
        return "\n".join(rows)

    def _repr_pretty_(self, printer, cycle) -> None:
        printer.text(str(self))


def _short(x: RegionSpan | Wall | Passage) -> str:
    if isinstance(x, RegionSpan):
        return f"{x.name} {x.points} points in {x.axis} (< {x.needed}, values may lie below the truth)"
    if isinstance(x, Wall):
        return f"wall {x.name} {x.cells:.2f} cells thick in {x.axis} (values may leak through it)"
    other = "edge" if x.other == "edge" else x.other
    return f"{x.wall}-{other} passage {x.cells:.2f} cells in {x.axis} (may close: conservative)"


def _axis_name(sc: Scenario, dim: int) -> str:
    names = stl.STATE_NAMES if sc.dynamics == "double_integrator" and sc.state_dim == 4 else None
    if names is None:
        names = ("px", "py") if sc.state_dim == 2 and sc.dynamics == "single_integrator" else tuple(
            f"x{i}" for i in range(sc.state_dim))
    return names[dim]


def resolution(sc: Scenario, spec: stl.Formula | str | None = None, *, grid_points: tuple[int, ...] | None = None,
               accuracy: str | None = None, **ignored) -> Resolution:
    """How the grid that ``reach.feasible_set(sc, spec, grid_points=..., accuracy=...)`` would use
    resolves the map, without solving: the grid points inside each target or dwell set per axis
    (against the scheme's stencil), and the width in cells of each passage between keep-out regions and
    between each and the map's edge (against :data:`~stlreach_lite.grid.MIN_GAP_CELLS`). With ``spec``,
    only the regions it names count. Other ``feasible_set`` options are accepted and ignored."""
    accuracy = accuracy or default_accuracy(sc)
    if accuracy not in STENCIL_POINTS:
        raise ValueError(f"accuracy {accuracy!r}: use {', '.join(STENCIL_POINTS)}")
    named = set(sc.regions)
    if spec is not None:
        named = set((stl.parse(spec, sc.regions) if isinstance(spec, str) else spec).regions())
    grid = default_grid(sc, grid_points, accuracy)
    wanted = None
    if grid_points is not None:
        source = "given"
    elif has_tuned_resolution(sc):
        source = "tuned"
    else:
        chosen = geometric_points(sc, accuracy)
        source = "geometry, capped" if chosen.capped else "geometry"
        wanted = chosen.wanted if chosen.capped else None
    axes = grid.axes()
    keep_out = set(keep_out_regions(sc))
    spans = []
    for name, box in sc.regions.items():
        if name in keep_out or name not in named:
            continue
        for k, dim in enumerate(box.dims):
            spans.append(RegionSpan(name, _axis_name(sc, dim), points_inside(axes[dim], box.lo[k], box.hi[k]),
                                    STENCIL_POINTS[accuracy], sc.roles.get(name, "target")))
    found = [Passage(wall, other, _axis_name(sc, dim), width, width / float(grid.spacing[dim]))
             for wall, other, dim, width in passages(sc)
             if wall in named and (other == "edge" or other in named)]
    walls = [Wall(name, _axis_name(sc, dim), width, width / float(grid.spacing[dim]))
             for name, dim, width in wall_thicknesses(sc) if name in named]
    return Resolution(sc.name, grid, accuracy, tuple(spans), tuple(found), tuple(walls), source, wanted)
