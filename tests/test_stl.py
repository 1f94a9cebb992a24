"""STL core: robustness against stlpy and against a direct transcription of the paper's equations,
parser round trips, and the error messages a user sees."""

import re

import numpy as np
import pytest
from random_formulas import naive_rho, random_formula, random_regions, random_signal

from stlreach_lite import scenarios, stl
from stlreach_lite.regions import Box

REGIONS = {
    "T1": Box.from_extent(1, 2, 6, 7),
    "T2": Box.from_extent(7, 8, 4.5, 5.5),
    "O": Box.from_extent(3, 5, 4, 6),
    "goal": Box.from_extent(7, 8, 8, 9),
}


def stlpy_rho(formula, signal, dt, k=0):
    return float(np.asarray(stl.to_stlpy(formula, dt).robustness(signal.T, k)).ravel()[0])


def node_kinds(formula):
    kinds, stack = set(), [formula]
    while stack:
        node = stack.pop()
        kinds.add(type(node).__name__)
        stack.extend(stl.children(node))
    return kinds


@pytest.mark.parametrize("dt", [1.0, 0.5])
def test_robustness_matches_stlpy_on_random_formulas_without_until(dt):
    rng = np.random.default_rng(20261214 + int(dt * 10))
    seen = set()
    for trial in range(120):
        regions = random_regions(rng)
        formula = random_formula(rng, regions, depth=int(rng.integers(1, 4)), dt=dt, until=False,
                                 negate_temporal=True)
        signal = random_signal(rng, formula, dt)
        seen |= node_kinds(formula)
        ours = stl.robustness(formula, signal, dt)
        theirs = stlpy_rho(formula, signal, dt)
        assert abs(ours - theirs) <= 1e-9, f"trial {trial}: {formula}: ours {ours}, stlpy {theirs}"
    assert {"Predicate", "InRegion", "Not", "And", "Or", "Eventually", "Always"} <= seen


def test_until_matches_stlpy_where_the_definitions_coincide():
    # With a = 0 and rho(left) >= rho(right) pointwise (left = right | psi), eq. (stl_until) and
    # stlpy 0.3.0's until (left only on [t, t'-1]) give the same value.
    rng = np.random.default_rng(7)
    for trial in range(60):
        regions = random_regions(rng)
        right = random_formula(rng, regions, depth=int(rng.integers(0, 3)), until=False)
        psi = random_formula(rng, regions, depth=int(rng.integers(0, 2)), until=False)
        b = float(rng.integers(0, 6))
        formula = stl.Until(stl.Or((right, psi)), right, 0.0, b)
        if rng.random() < 0.5:
            formula = stl.Eventually(formula, 0.0, float(rng.integers(0, 3)))
        signal = random_signal(rng, formula, 1.0)
        ours, theirs = stl.robustness(formula, signal, 1.0), stlpy_rho(formula, signal, 1.0)
        assert abs(ours - theirs) <= 1e-9, f"trial {trial}: {formula}: ours {ours}, stlpy {theirs}"


def test_stlpy_until_differs_from_the_paper_in_general():
    # phi1 fails at the switching instant t' = 0 itself: the paper's until is violated, stlpy's is not
    a = stl.parse("px <= 1")
    b = stl.parse("px >= 2")
    formula = stl.Until(a, b, 0.0, 2.0)
    signal = np.array([[3.0, 0, 0, 0], [3.0, 0, 0, 0], [3.0, 0, 0, 0]])
    ours = stl.robustness(formula, signal, 1.0)
    assert ours == pytest.approx(-2.0)  # min(rho_b = 1, rho_a = -2)
    assert stlpy_rho(formula, signal, 1.0) == pytest.approx(1.0)  # stlpy ignores phi1 at t' = t


def test_robustness_matches_direct_transcription_of_the_paper_including_until():
    rng = np.random.default_rng(11)
    seen = set()
    for trial in range(250):
        dt = float(rng.choice([1.0, 0.5]))
        regions = random_regions(rng)
        formula = random_formula(rng, regions, depth=int(rng.integers(1, 4)), dt=dt, until=True)
        signal = random_signal(rng, formula, dt)
        seen |= node_kinds(formula)
        trace = stl.robustness_trace(formula, signal, dt)
        for k in {0, len(trace) - 1}:
            assert trace[k] == pytest.approx(naive_rho(formula, signal, k, dt), abs=1e-9), f"trial {trial}: {formula}"
    assert "Until" in seen


def test_robustness_at_a_later_time_and_window_starting_after_zero():
    signal = np.zeros((6, 4))
    signal[:, 0] = [0, 1, 2, 3, 4, 5]
    f = stl.parse("F[2,3] px >= 3.5")
    assert stl.robustness(f, signal, 1.0) == pytest.approx(-0.5)  # best of px(2), px(3) = 3
    assert stl.robustness(f, signal, 1.0, t=1.0) == pytest.approx(0.5)  # px(4) = 4
    assert stl.robustness(stl.parse("G[0,5] px <= 4"), signal, 1.0) == pytest.approx(-1.0)


def test_nnf_keeps_robustness_and_puts_negation_on_atoms():
    rng = np.random.default_rng(3)
    for _ in range(100):
        regions = random_regions(rng)
        formula = stl.Not(random_formula(rng, regions, depth=3, until=False, negate_temporal=True))
        normal = formula.nnf()
        stack = [normal]
        while stack:
            node = stack.pop()
            if isinstance(node, stl.Not):
                assert isinstance(node.child, (stl.Predicate, stl.InRegion))
            stack.extend(stl.children(node))
        signal = random_signal(rng, formula, 1.0)
        assert stl.robustness(normal, signal, 1.0) == pytest.approx(stl.robustness(formula, signal, 1.0), abs=1e-12)


def test_negated_until_has_no_nnf():
    with pytest.raises(ValueError, match="release"):
        stl.parse("!(T1 U[0,2] T2)", REGIONS).nnf()


def test_sliding_max_equals_naive():
    rng = np.random.default_rng(5)
    for _ in range(50):
        x = rng.normal(size=int(rng.integers(1, 60)))
        w = int(rng.integers(1, len(x) + 1))
        naive = np.array([x[i : i + w].max() for i in range(len(x) - w + 1)])
        np.testing.assert_array_equal(stl._sliding_max(x, w), naive)


def test_parser_round_trips_random_formulas():
    rng = np.random.default_rng(17)
    for _ in range(300):
        regions = random_regions(rng)
        dt = float(rng.choice([1.0, 0.25, 0.1]))
        formula = random_formula(rng, regions, depth=int(rng.integers(0, 5)), dt=dt, until=True,
                                 negate_temporal=True)
        text = str(formula)
        assert stl.parse(text, regions) == formula, text


def test_parser_reads_the_design_example_and_precedence():
    f = stl.parse("F[0,5](G[0,2] T1 | G[0,2] T2) & G[0,10] !O & F[0,10] goal", REGIONS)
    assert isinstance(f, stl.And) and len(f.children) == 3
    assert isinstance(f.children[0], stl.Eventually) and isinstance(f.children[0].child, stl.Or)
    assert f.horizon() == 10
    g = stl.parse("T1 | T2 & O", REGIONS)
    assert isinstance(g, stl.Or) and isinstance(g.children[1], stl.And)
    u = stl.parse("!O U[0,3] T1 & goal", REGIONS)
    assert isinstance(u, stl.And) and isinstance(u.children[0], stl.Until)
    region_g = stl.parse("G & G[0,1] G", {"G": REGIONS["goal"]})
    assert isinstance(region_g.children[0], stl.InRegion) and isinstance(region_g.children[1], stl.Always)
    lin = stl.parse("2*px - vy >= -1.5")
    assert lin == stl.Predicate(((0, -2.0), (3, 1.0)), 1.5)


BAD_SPECS = [
    ("F[0,5](G[0,2] T1 |) & G[0,10] !O", r"unexpected '\)'.*column 19"),
    ("F[5,2] T1", r"lower bound 5 is greater than upper bound 2.*column 2"),
    ("G[-1,2] O", r"non-negative, got -1"),
    ("F[0,3] T3", r"unknown region 'T3'; known regions: O, T1, T2, goal.*column 8"),
    ("T1 &", r"unexpected end of input.*column 5"),
    ("(T1 | T2", r"expected '\)' to close the '\(' at column 1"),
    ("T1 $ T2", r"unexpected character '\$'.*column 4"),
    ("U[0,1] T1", r"needs a formula on its left"),
    ("F[0 5] T1", r"expected ',' but found '5'"),
    ("px + qq <= 1", r"expected a state variable .* found 'qq'"),
    ("px + vy", r"expected '<=' or '>=' after the linear expression"),
    ("px*py <= 1", r"non-linear term: '\*' after a state variable.*column 3"),
    ("T1 T2", r"unexpected 'T2': expected '&', '\|'"),
    ("", r"empty specification"),
]


@pytest.mark.parametrize("text, message", BAD_SPECS)
def test_bad_specs_name_token_and_column(text, message):
    with pytest.raises(stl.STLSyntaxError, match=re.compile(message, re.S)) as info:
        stl.parse(text, REGIONS)
    # the caret sits under the offending column
    lines = str(info.value).splitlines()
    assert lines[-1].index("^") - 2 == info.value.column - 1


def test_bad_signals_say_what_is_expected():
    f = stl.parse("F[0,10] goal & G[0,10] !O", REGIONS)
    with pytest.raises(ValueError, match=r"shape \(steps, n\) with n >= 2.*got shape \(11,\)"):
        stl.robustness(f, np.zeros(11), 1.0)
    with pytest.raises(ValueError, match=r"has 5 steps but the formula needs 11"):
        stl.robustness(f, np.zeros((5, 4)), 1.0)
    with pytest.raises(ValueError, match=r"needs 14 from t = 3"):
        stl.robustness(f, np.zeros((12, 4)), 1.0, t=3.0)
    with pytest.raises(ValueError, match=r"not a whole number of samples at dt = 0.3"):
        stl.robustness(f, np.zeros((50, 4)), 0.3)
    with pytest.raises(ValueError, match="dt must be a positive"):
        stl.robustness(f, np.zeros((50, 4)), 0.0)


def test_interval_checks_in_the_constructors():
    with pytest.raises(ValueError, match="greater than upper bound"):
        stl.Eventually(stl.parse("T1", REGIONS), 3, 1)
    with pytest.raises(ValueError, match="non-negative"):
        stl.Always(stl.parse("T1", REGIONS), -1, 1)


def test_non_finite_signals_are_refused_with_their_place():
    sc = scenarios.get("either_or")
    signal = np.zeros((41, 4))
    signal[7, 2] = np.nan
    with pytest.raises(ValueError, match=r"1 non-finite value\(s\), the first nan at sample 7 \(t = 3.5 s\), state 2"):
        stl.robustness(sc.spec(10), signal, dt=0.5)
    signal[7, 2] = np.inf
    with pytest.raises(ValueError, match="non-finite"):
        stl.robustness_trace(sc.spec(10), signal, dt=0.5)


def test_a_prefix_is_seen_to_fail_when_no_continuation_can_save_it():
    spec = stl.parse("F[0,2] px >= 1 & G[0,3] px <= 2")
    rising = np.zeros((31, 4))
    rising[:, 0] = np.linspace(0, 3, 31)  # px = 0.1 k: reaches 1 at 1 s, passes 2 after 2 s
    assert stl.violation_time(spec, rising, 0.1) == pytest.approx(2.1)
    resting = np.zeros((31, 4))  # px = 0: the eventually runs out at 2 s
    assert stl.violation_time(spec, resting, 0.1) == pytest.approx(2.0)
    assert stl.robustness_bounds(spec, resting, 0.1, 5) == (-np.inf, 2.0)  # G's part known, F's open
    satisfied = np.zeros((31, 4))
    satisfied[:, 0] = 1.5
    assert stl.violation_time(spec, satisfied, 0.1) is None
    with pytest.raises(ValueError, match="known must count"):
        stl.robustness_bounds(spec, resting, 0.1, 0)


def test_prefix_bounds_hold_the_robustness_of_every_continuation():
    """Random formulas (with negations and until) and signals: the interval of each prefix contains
    the robustness of the whole signal and of a continuation drawn afresh, narrows as samples become
    known, and is the robustness once all are."""
    rng = np.random.default_rng(7)
    regions = random_regions(rng)
    for _ in range(60):
        dt = float(rng.choice([0.5, 1.0]))
        formula = random_formula(rng, regions, depth=int(rng.integers(1, 4)), dt=dt, negate_temporal=True)
        signal = random_signal(rng, formula, dt)
        rho = stl.robustness(formula, signal, dt)
        previous = (-np.inf, np.inf)
        for known in range(1, len(signal) + 1):
            lo, hi = stl.robustness_bounds(formula, signal, dt, known)
            other = signal.copy()
            other[known:] = rng.uniform(-2, 12, size=other[known:].shape)
            assert lo <= rho <= hi and lo <= stl.robustness(formula, other, dt) <= hi
            assert previous[0] <= lo and hi <= previous[1]
            previous = (lo, hi)
        assert previous == pytest.approx((rho, rho))
