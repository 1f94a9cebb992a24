"""STL atoms and keep-out regions as values on the grid (section 2.2 of the paper).

An atom's value is ``-rho`` (a box: the L-infinity signed distance; a half-plane ``a.x <= b``:
``(a.x - b) / |a|``); ``and`` is ``max``, ``or`` is ``min``.

- The state bounds (positions and ``|v_i| <= v_max``) are a constraint of every stage, not only the
  grid's edge; the grid extends two cells past them so that the constraint is resolved.
- Regions to keep out of (``!O``, a closed door) are inflated by half a grid cell, so that a thin
  wall cannot leak between grid nodes: the computed sets err on the safe (smaller) side.
- A region's faces on or outside the map's edge are moved out to the grid's edge
  (:func:`box_beyond_bounds`), so that a wall along the edge stays deep there and the grid's padding
  outside the map is no way around it; inside a region to keep out of the value is at least
  :data:`KEEP_OUT_FLOOR` of the map, so that the seam where two walls meet is no way through. Both
  change values only where the spec is infeasible anyway, never a sign.
"""

from __future__ import annotations

import numpy as np

from . import stl
from .regions import Box
from .scenarios import Scenario
from .tube import BIG

#: Strictly inside a region to keep out of (``!O``; its half-cell inflation keeps the plain distance,
#: so that the zero level is a ramp, not a jump), the value is at least this share of the map's
#: shorter side. Where two walls meet (stlpy's door overlaps the walls beside it by 0.01 m) the
#: ``max`` of their distances is only a few centimetres deep along the seam, and over a long horizon
#: the scheme's dissipation, about ``|v| dx / 2`` in the positions, would wear such small positive
#: values down and open the seam (``tests/test_reach.py`` keeps a closed door closed). The sign, hence
#: every set, is unchanged.
KEEP_OUT_FLOOR = 0.1


def box_beyond_bounds(box: Box, sc: Scenario) -> Box:
    """``box`` with every face that lies on or outside the scenario's state bound moved out to
    ``+-BIG``: the box the grid sees.

    Outside the state bounds nothing is feasible, so this changes no sign inside the map; it changes
    the value inside a region that touches the map's edge. Without it a wall along the edge
    (stlpy's obstacles end 0.01 beyond the map) is only as deep as its distance to that edge, and the
    grid's padding outside the map (where only the state bounds, one or two cells' distance, hold)
    is a strip around the wall: the door puzzle's goal was reached around a closed door that way.
    """
    lo, hi = sc.state_bounds
    new_lo = tuple(-BIG if b <= lo[d] + 1e-9 else b for b, d in zip(box.lo, box.dims))
    new_hi = tuple(BIG if b >= hi[d] - 1e-9 else b for b, d in zip(box.hi, box.dims))
    return Box(new_lo, new_hi, box.dims)


def atom_value(node: stl.Formula, states: np.ndarray, sc: Scenario) -> np.ndarray:
    if isinstance(node, stl.InRegion):
        return box_beyond_bounds(node.box, sc).value(states)
    if isinstance(node, stl.Predicate):
        a = node.vector(states.shape[-1])
        return (states @ a - node.bound) / np.linalg.norm(a)
    raise TypeError(node)


def keep_out_value(depth: np.ndarray, spacing: np.ndarray, dims, sc: Scenario) -> np.ndarray:
    """The value of ``!R`` from the depth inside ``R`` (``-h_R``): inflated by half a grid cell, since
    between grid nodes a wall two or three cells thick is not resolved and the scheme's overshoot let
    values leak through its corners (door puzzle, fast grid), and floored strictly inside ``R``."""
    inflated = depth + 0.5 * max(spacing[d] for d in dims)
    lo, hi = sc.state_bounds
    floor = KEEP_OUT_FLOOR * float(np.min(hi[:2] - lo[:2]))
    return np.where(depth > 0, np.maximum(inflated, floor), inflated).astype(np.float32)
