"""Notebook 01's exercises: robustness of scenario 1's spec on the example paths."""

from __future__ import annotations

import numpy as np

from .. import scenarios, signals, stl
from . import close_to, register, register_function


def _dwell_margin(distance: float) -> float:
    """rho of the dwell conjunct of ``signals.dwell_path`` with its waypoint ``distance`` metres from
    T1's centre (1.5, 6.5) along the straight line toward O's centre."""
    sc = scenarios.get("either_or")
    start, centre = np.array([1.5, 6.5]), np.array(sc.regions["O"].center)
    direction = (centre - start) / np.linalg.norm(centre - start)
    dwell = sc.spec(20).children[0]
    return stl.robustness(dwell, signals.dwell_path(start + distance * direction), signals.EXAMPLE_DT)


def _dwell_gives_way() -> float:
    """The distance along the line at which the dwell's robustness reaches zero, by bisection on the
    library's robustness; asserts that the other two conjuncts still hold there (the dwell is first)."""
    lo, hi = 0.0, 1.5
    if not (_dwell_margin(lo) > 0 > _dwell_margin(hi)):
        raise AssertionError("the dwell does not cross zero between 0 and 1.5 m")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _dwell_margin(mid) > 0 else (lo, mid)
    sc = scenarios.get("either_or")
    start, centre = np.array([1.5, 6.5]), np.array(sc.regions["O"].center)
    path = signals.dwell_path(start + lo * (centre - start) / np.linalg.norm(centre - start))
    others = [stl.robustness(c, path, signals.EXAMPLE_DT) for c in sc.spec(20).children[1:]]
    if min(others) <= 0:
        raise AssertionError(f"another conjunct fails before the dwell: {others}")
    return lo


register(
    "01.3", "The dwell waypoint moves from T1's centre (1.5, 6.5) straight toward O's centre (4, 5): after how many "
            "metres along that line does the dwell conjunct's robustness reach zero?",
    key=_dwell_gives_way, compare=close_to(0.03),
    hint="while the waypoint is inside T1 the dwell's robustness is its distance to T1's nearest face, 0.5 m at "
         "the centre. The line's direction is (2.5, -1.5) / |(2.5, -1.5)|: which face does the waypoint reach "
         "first, and after what distance along the line?",
    explanation="about 0.58 m: the unit direction is (0.857, -0.514), so the waypoint's x grows 0.857 m per metre "
                "moved and reaches the face x = 2 (0.5 m away) after 0.5 / 0.857 = 0.58 m, long before the face "
                "y = 6 (0.5 / 0.514 = 0.97 m). The other two conjuncts are still positive there.",
    wrong=(0.5, 0.97, np.hypot(0.5, 0.5)),
)


def _f_minus_g() -> float:
    sc = scenarios.get("either_or")
    path = signals.example_paths()["satisfies"]
    f = stl.robustness(stl.parse("F[0,20] goal", sc.regions), path, signals.EXAMPLE_DT)
    g = stl.robustness(stl.parse("G[0,20] goal", sc.regions), path, signals.EXAMPLE_DT)
    return f - g


register(
    "01.4", "For the 'satisfies' path of signals.example_paths(), rho of F[0,20] goal minus rho of G[0,20] goal?",
    key=_f_minus_g, compare=close_to(0.01),
    hint="F is the best sample's margin in the goal, G the worst one's. Where is the path deepest in the goal, and "
         "where is it farthest from it (past which face, by how much)? The start is not the farthest point.",
    explanation="6.0: F = +0.5 (the path ends at the goal's centre, 0.5 m from every face); G = -5.5, at the "
                "waypoint (1.5, 6.5), 5.5 m left of the face x = 7 (the start (2, 3) is only 5 m past its "
                "farthest face). The difference is never negative: a max over a window is at least its min, "
                "rho(F phi) >= rho(G phi) on every path.",
    wrong=(5.5, -6.0, 0.0),
)


def _finer_sampling() -> float:
    """rho of G[0,20] !O on the obstacle-crossing path sampled every dt / 2; asserts that it is no larger
    than at dt on both that path and the satisfying one (the finer samples hold the coarse ones)."""
    sc = scenarios.get("either_or")
    formula = stl.parse("G[0,20] !O", sc.regions)
    fine_dt = signals.EXAMPLE_DT / 2
    for label in ("satisfies", "crosses the obstacle"):
        coarse = stl.robustness(formula, signals.example_paths(signals.EXAMPLE_DT)[label], signals.EXAMPLE_DT)
        fine = stl.robustness(formula, signals.example_paths(fine_dt)[label], fine_dt)
        if fine > coarse + 1e-12:
            raise AssertionError(f"finer sampling raised G's robustness on {label!r}: {coarse} -> {fine}")
    return stl.robustness(formula, signals.example_paths(fine_dt)["crosses the obstacle"], fine_dt)


register(
    "01.5", "The 'crosses the obstacle' path sampled every 0.25 s instead of 0.5 s: rho of G[0,20] !O?",
    key=_finer_sampling, compare=close_to(0.01),
    hint="G is the minimum over the samples of rho(!O) = minus the distance to O's nearest face inside O. The path "
         "moves 5.5 m in 6 s: list the samples' x near the obstacle's middle x = 4 (every 0.25 s) and take the "
         "deepest one.",
    explanation="-0.9375: at 0.9167 m/s the samples are 0.229 m apart; the one at 2.25 s, x = 4.0625, is 0.9375 m "
                "from the right face (1 m from the top and bottom ones), deeper than the old deepest, x = 3.83 "
                "at 2 s (-0.83). The finer samples include every old one, so G can only fall or stay; the "
                "continuous path reaches -1 at x = 4, which no sample hits. A plan checked only at its samples "
                "can hide a collision (notebook 07).",
    wrong=(-0.8333, -1.0, 0.9375),
)


#: exercise 01.6: a half-plane whose normal (2, 0) is not a unit vector, and the state's p_x
PREDICATE_0106 = "2*x0 <= 4"
PX_0106 = 3.0


def _scaled_half_plane() -> float:
    """rho of ``2*x0 <= 4`` for the state (3, 7.5, 0, 0), one sample, as stl.robustness computes it."""
    state = np.array([[PX_0106, 7.5, 0.0, 0.0]])
    return stl.robustness(stl.parse(PREDICATE_0106), state, signals.EXAMPLE_DT)


register(
    "01.6", "rho of the predicate 2*x0 <= 4 (p_x <= 2) for a state held still at p_x = 3, as stl.robustness "
            "computes it?",
    key=_scaled_half_plane, compare=close_to(0.01),
    hint="a half-plane a . x <= b has rho = b - a . x(t) (eq. stl_pred), with no division by |a|: it is the signed "
         "distance to the line only when |a| = 1. What are a, b and a . x here?",
    explanation="-2: rho = 4 - 2 * 3. The point is 1 m past the line p_x = 2, but the normal (2, 0) has length 2, "
                "so rho is twice the distance: scaling a predicate scales its robustness, which is why our regions "
                "are written with unit normals (a conjunction's min compares margins in metres only then).",
    wrong=(-1.0, 2.0, -0.5),
)


# Build it: F, G and U on a sampled signal ------------------------------------------------------
#
# The student gets the children's robustness as arrays, one value per sample (rho[k] at t = k dt),
# and a window [a, b] in samples. The reference is stl.robustness_trace on a 1-D (or 2-D) signal
# whose column i IS those values, read by the predicate x_i >= 0 (robustness x_i, eq. stl_pred):
# the library's own evaluation of the formula, not a second copy of the loop.

#: the sampling step the references use: a window of a..b samples is [a dt, b dt] seconds
BUILD_DT = 0.5


def _child(i: int) -> stl.Predicate:
    """``x_i >= 0``: its robustness at sample k is the signal's column i there."""
    return stl.parse(f"x{i} >= 0")


def _signal(*columns) -> np.ndarray:
    return np.stack([np.asarray(c, dtype=float) for c in columns], axis=1)


def library_window(rho, a: int, b: int, op) -> np.ndarray:
    """``stl.robustness_trace`` of ``F[a dt, b dt]`` (``op = np.max``) or ``G[a dt, b dt]`` (``np.min``)
    of a child whose robustness per sample is ``rho``: one value per sample that the window fits."""
    operator = stl.Eventually if op is np.max else stl.Always
    return stl.robustness_trace(operator(_child(0), a * BUILD_DT, b * BUILD_DT), _signal(rho), BUILD_DT)


def library_until(rho1, rho2, a: int, b: int) -> np.ndarray:
    """``stl.robustness_trace`` of ``phi1 U[a dt, b dt] phi2`` for children with robustness ``rho1``,
    ``rho2`` per sample (eq. stl_until)."""
    formula = stl.Until(_child(0), _child(1), a * BUILD_DT, b * BUILD_DT)
    return stl.robustness_trace(formula, _signal(rho1, rho2), BUILD_DT)


def _windows(rng: np.random.Generator, count: int, longest: int = 24) -> list[tuple[int, int, int]]:
    """``count`` random ``(samples, a, b)`` with ``0 <= a <= b < samples``; a few with ``a = b`` or
    with ``b = samples - 1`` (one value left) come up among them."""
    out = []
    for _ in range(count):
        n = int(rng.integers(4, longest + 1))
        a = int(rng.integers(0, 4))
        b = int(min(n - 1, a + rng.integers(0, 7)))
        out.append((n, min(a, b), b))
    return out


def _window_cases() -> list[tuple]:
    rng = np.random.default_rng(105)
    ramp = np.array([0.0, 1.0, 3.0, 2.0, -1.0, 0.5, 4.0, -2.0])
    cases = [(ramp, 0, 2, np.max), (ramp, 1, 3, np.min), (ramp, 2, 2, np.max), (ramp, 0, 7, np.min)]
    for i, (n, a, b) in enumerate(_windows(rng, 12)):
        cases.append((rng.normal(0.0, 1.0, n).round(2), a, b, np.max if i % 2 else np.min))
    return cases


def _describe_window(case) -> str:
    rho, a, b, op = case
    return f"{'F' if op is np.max else 'G'} over samples [{a}, {b}] of rho = {np.array2string(rho, precision=2)}"


def _window_solution(rho, a, b, op):
    return np.array([op(rho[k + a : k + b + 1]) for k in range(len(rho) - b)])


def _window_end_excluded(rho, a, b, op):  # the window's last sample left out (Python's half-open slice)
    return np.array([op(rho[k + a : max(k + b, k + a + 1)]) for k in range(len(rho) - b)])


def _window_from_now(rho, a, b, op):  # the window starts at k, not at k + a
    return np.array([op(rho[k : k + b + 1]) for k in range(len(rho) - b)])


def _window_cut_at_the_end(rho, a, b, op):  # every sample that sees part of its window, cut at the end
    return np.array([op(rho[k + a : k + b + 1]) for k in range(len(rho) - a)])


def _window_always_max(rho, a, b, op):  # F's max for G as well
    return np.array([np.max(rho[k + a : k + b + 1]) for k in range(len(rho) - b)])


register_function(
    "01.1", "rho of F[a,b] (op = np.max) and of G[a,b] (op = np.min) at every sample, from the child's robustness "
            "per sample rho and a window of a..b samples",
    solution=_window_solution, reference=library_window, cases=_window_cases, describe=_describe_window,
    hint="at sample k the window is the samples k + a to k + b, both included (in Python rho[k + a : k + b + 1]); "
         "the formula has a value only where the whole window is inside the signal, at k = 0 .. len(rho) - b - 1.",
    explanation="out[k] = op(rho[k + a : k + b + 1]) for k = 0 .. len(rho) - b - 1, as stl.robustness_trace "
                "computes it (with a sliding-window maximum in linear time, where this loop takes b - a + 1 "
                "steps per sample). G is F of the negated child, negated: min(r) = -max(-r).",
    wrong=(_window_end_excluded, _window_from_now, _window_cut_at_the_end, _window_always_max),
)


def _until_cases() -> list[tuple]:
    rng = np.random.default_rng(106)
    # phi1 fails at sample 1, before the window [2, 4] opens: only an until read from t itself sees it
    rho1 = np.array([1.0, -0.5, 2.0, 2.0, 2.0, 1.5, -1.0, 2.0, 2.0])
    rho2 = np.array([-3.0, -2.0, -1.0, 0.5, 1.0, -1.0, 2.0, -0.5, 3.0])
    cases = [(rho1, rho2, 2, 4), (rho1, rho2, 0, 3), (rho1, rho2, 0, 0)]
    for n, a, b in _windows(rng, 12):
        cases.append((rng.normal(0.0, 1.0, n).round(2), rng.normal(0.0, 1.0, n).round(2), a, b))
    return cases


def _describe_until(case) -> str:
    rho1, rho2, a, b = case
    return (f"U over samples [{a}, {b}] with rho1 = {np.array2string(rho1, precision=2)}, "
            f"rho2 = {np.array2string(rho2, precision=2)}")


def _until_solution(rho1, rho2, a, b):
    return np.array([max(min(rho2[k + j], rho1[k : k + j + 1].min()) for j in range(a, b + 1))
                     for k in range(len(rho1) - b)])


def _smallest(values) -> float:
    return float(np.min(values)) if len(values) else np.inf


def _until_from_window_start(rho1, rho2, a, b):  # phi1 asked only from t + a, not from t
    return np.array([max(min(rho2[k + j], _smallest(rho1[k + a : k + j + 1])) for j in range(a, b + 1))
                     for k in range(len(rho1) - b)])


def _until_stlpy(rho1, rho2, a, b):  # stlpy 0.3.0's until: phi1 on [t + a, t' - 1]
    return np.array([max(min(rho2[k + j], _smallest(rho1[k + a : k + j])) for j in range(a, b + 1))
                     for k in range(len(rho1) - b)])


def _until_only_at_switch(rho1, rho2, a, b):  # phi1 at the switching sample t' only
    return np.array([max(min(rho2[k + j], rho1[k + j]) for j in range(a, b + 1)) for k in range(len(rho1) - b)])


def _until_min_max_swapped(rho1, rho2, a, b):  # the worst switching time instead of the best
    return np.array([min(min(rho2[k + j], rho1[k : k + j + 1].min()) for j in range(a, b + 1))
                     for k in range(len(rho1) - b)])


register_function(
    "01.2", "rho of phi1 U[a,b] phi2 at every sample, from the children's robustness per sample rho1, rho2 and a "
            "window of a..b samples (eq. stl_until)",
    solution=_until_solution, reference=library_until, cases=_until_cases, describe=_describe_until,
    hint="for each switching sample k + j (j = a .. b, both included) take min(rho2[k + j], the smallest rho1 "
         "from sample k itself to k + j, both included), then the max over j; values at k = 0 .. len - b - 1.",
    explanation="out[k] = max_{j=a..b} min(rho2[k+j], min(rho1[k : k+j+1])): phi1 must hold from t itself up to "
                "and including the switching time t' (eq. stl_until), which is what stl.robustness computes "
                "(keeping the running min of rho1 as j grows). stlpy 0.3.0 asks phi1 only on [t + a, t' - 1].",
    wrong=(_until_from_window_start, _until_stlpy, _until_only_at_switch, _until_min_max_swapped),
)
