"""STL compiled to stage programmes (section 3.2.1 made visible), checked without solving anything."""

import subprocess
import sys

import pytest

from stlreach_lite import mra, reach, scenarios, stl
from stlreach_lite.programme import SetRef, Stage, TubeRead, Union, end_anchored_horizon, horizon_family, with_horizon
from stlreach_lite.regions import Box

BOXES = {"A": Box.from_extent(1, 2, 1, 2), "B": Box.from_extent(6, 7, 6, 7), "C": Box.from_extent(1, 2, 6, 7),
         "D": Box.from_extent(4, 5, 0, 8), "K": Box.from_extent(7, 8, 1, 2)}
SC = scenarios.free_space(BOXES)  # compiled only: the map just has to hold the boxes


def compiled(text: str, **options):
    return reach.programme(SC, text, reach.MRAOptions(**options) if options else None)


def stage(prog, name: str) -> Stage:
    return next(s for s in prog.stages if s.name == name)


def targets(stage: Stage, obligation: int) -> list[str]:
    """The target terms of the reach of ``obligation`` (1-based, in the spec's order)."""
    return [str(t.source) for t in next(r for r in stage.reaches if r.obligation == obligation - 1).targets]


def test_two_reach_obligations_give_one_stage_per_subset():
    prog = compiled("F[0,7] A & F[0,7] B")
    assert [s.name for s in prog.stages] == ["keep", "W{A}", "W{B}", "W{A,B}"]
    assert not any(isinstance(n, Union) for n in prog.nodes)
    assert prog.parts == ("W{A,B}",)
    # A first while B's tube (read at the same time t) still holds, or B first while A's does
    top = stage(prog, "W{A,B}")
    assert [r.obligation for r in top.reaches] == [0, 1]
    assert targets(top, 1) == ["A", "W{B}(t)"] and targets(top, 2) == ["B", "W{A}(t)"]
    assert stage(prog, "W{A}").reads == (TubeRead("keep", "t"),)
    assert prog.schedule.stage_solves == mra.solves_with_sharing(2, one_per_subset=True) == 3


def test_a_stage_per_obligation_full_enumeration_and_the_time_invariant_variant():
    # with until constraints in their own stage only, the stages of a subset differ: one per obligation
    per_obligation = compiled("F[0,7] A & F[0,7] B", until_scope="own")
    assert [s.name for s in per_obligation.stages] == ["keep", "A first in W{A}", "B first in W{B}",
                                                       "A first in W{A,B}", "B first in W{A,B}"]
    top = next(n for n in per_obligation.nodes if isinstance(n, Union) and n.name == "W{A,B}")
    assert top.members == ("A first in W{A,B}", "B first in W{A,B}")
    assert set(per_obligation.named) == {"first F[0,7] A", "first F[0,7] B"}
    assert per_obligation.schedule.stage_solves == mra.solves_with_sharing(2) == 4
    full = compiled("F[0,7] A & F[0,7] B & F[0,7] C", share_suffixes=False)
    assert full.schedule.stage_solves == mra.solves_full_enumeration(3) == 18
    assert len(full.named) == 6 and all(label.startswith("order ") for label in full.named)
    # each ordering a chain: C's stage of the ordering B, A, C ends in keep; A's reads it at time t
    assert targets(stage(full, "C in order B->A->C"), 3) == ["C", "keep(t)"]
    assert targets(stage(full, "A in order B->A->C"), 1) == ["A", "[C in order B->A->C](t)"]
    invariant = reach.programme(SC, "F[0,7] A & F[0,7] B", reach.TIME_INVARIANT_MRA)
    assert targets(stage(invariant, "A first in W{A,B}"), 1) == ["A", "W{B}(0)"]


def test_an_until_constraint_holds_until_its_own_target():
    text = "(!D U[0,12] K) & F[0,12] B"
    pending, own = compiled(text), compiled(text, until_scope="own")
    # with K still to do, the until's constraint !D holds on the way to B (the merged stage), and
    # in the paper's pairing only in K's own stage
    assert "!D" in [str(t.source) for t in stage(pending, "W{K,B}").constraints]
    assert "!D" not in [str(t.source) for t in stage(own, "B first in W{K,B}").constraints]
    assert "!D" in [str(t.source) for t in stage(own, "K first in W{K,B}").constraints]
    assert "!D" not in [str(t.source) for t in stage(pending, "W{B}").constraints]  # K already done
    assert [str(t.source) for t in stage(pending, "W{K}").constraints] == ["!D"]


def test_a_dwell_ends_in_the_next_tube_and_its_stage_is_solved_over_its_window_only():
    prog = compiled("F[0,3] G[0,2] A & F[0,9] B")
    top = stage(prog, "W{A,B}")
    dwell = top.reaches[0].dwell
    assert dwell is not None and dwell.then == "W{B}"
    assert dwell.window == (0.0, 3.0) and dwell.duration(dwell.disjuncts[0]) == 2
    assert top.reaches[0].active_until == 3.0
    # B first, then the dwell: B's target meets the dwell's tube, which is +BIG after 3 s
    assert top.reaches[1].active_until == 3.0 and top.active_until == 3.0
    assert stage(prog, "W{B}").active_until == 9.0 and stage(prog, "keep").active_until == 9.0
    assert TubeRead("W{B}", "s + d") in top.reads and TubeRead("W{A}", "t") in top.reads


def test_a_nested_spec_compiles_inside_out():
    prog = compiled("F[0,10] (A & F[0,3] B)")
    (only,) = prog.obligations
    assert only.target == SetRef(stl.parse("A & F[0,3] B", SC.regions)) and only.target.temporal
    assert prog.nested() == (stl.parse("A & F[0,3] B", SC.regions),)
    separate = compiled("F[0,5] A & (G[0,2] B | F[0,3] C)")
    assert [str(f) for f in separate.separate] == ["G[0,2] B | F[0,3] C"]
    assert "solved as its own programme" in str(separate)


def test_scenario_one_prints_one_line_per_stage_without_jax():
    code = ("import sys; sys.modules['jax'] = None; sys.modules['hj_reachability'] = None\n"
            "from stlreach_lite import reach, scenarios\n"
            "sc = scenarios.get('either_or'); print(reach.programme(sc, sc.spec(10)))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    lines = out.splitlines()
    assert sum(line.strip().startswith(("keep", "W{")) for line in lines) == 4
    assert "MRA over 2 obligations (T1|T2 = F[0,5] (G[0,5] T1 | G[0,5] T2); goal = F[0,10] goal)" in out
    assert any(line.strip().startswith("W{T1|T2,goal}") and "dwell (G[0,5] T1 | G[0,5] T2)" in line
               and "then W{goal}(s + d)" in line and "goal: goal on [0, 10] & W{T1|T2}(t)" in line
               for line in lines)
    assert lines[-1] == "result: W{T1|T2,goal}"


def test_obligations_are_named_by_their_target_regions_and_stage_names_stay_unique():
    """The printout names each obligation by its target's regions (``W{A,C}``: A and C still to do), a
    target without a region by its number, and two obligations on one region apart."""
    prog = compiled("F[0,3] A & F[4,7] A & F[0,7] px <= 1 & (!D U[0,7] (K | C))")
    assert [s.name for s in prog.stages if len(s.pending) == 1] == ["W{A#1}", "W{A#2}", "W{o3}", "W{K|C}"]
    names = [node.name for node in prog.nodes]
    assert len(set(names)) == len(names) and prog.parts == ("W{A#1,A#2,o3,K|C}",)
    three = str(compiled("F[0,12] A & F[0,12] B & F[0,12] C"))
    assert "(A = F[0,12] A; B = F[0,12] B; C = F[0,12] C)" in three
    line = next(row for row in three.splitlines() if row.strip().startswith("W{A,C} "))
    assert "A: A on [0, 12] & W{C}(t)" in line and "C: C on [0, 12] & W{A}(t)" in line
    for options in ({"until_scope": "own"}, {"share_suffixes": False}):
        nodes = [node.name for node in compiled("F[0,12] A & F[0,12] B & F[0,12] C", **options).nodes]
        assert len(set(nodes)) == len(nodes), options
    assert mra.subset_name(frozenset({0, 2})) == "W{1,3}"  # without names, the obligations' numbers
    with pytest.raises(ValueError, match="unique"):
        mra.schedule(2, labels=["A", "A"])


def test_bad_specs_are_refused_before_compiling():
    with pytest.raises(stl.STLSyntaxError, match="unknown region 'E'"):
        compiled("F[0,2] E")


def test_end_anchored_horizon_and_with_horizon():
    parse = lambda text: stl.parse(text, BOXES)  # noqa: E731
    assert end_anchored_horizon(parse("F[0,10] A & G[0,10] !B & (!A U[0,10] B)")) == 10
    assert end_anchored_horizon(parse("F[0,5] G[0,5] A & F[0,10] B")) == 10  # windows end 5 s and 0 s before H
    for text in ("F[1,10] A", "A & F[0,10] B", "F[0,10] A | G[0,10] B", "!F[0,10] A"):
        assert end_anchored_horizon(parse(text)) is None, text
    assert str(with_horizon(parse("F[0,5] G[0,5] A & F[0,10] B"), 12)) == str(parse("F[0,7] G[0,5] A & F[0,12] B"))
    assert horizon_family(parse("F[0,5] G[0,5] A & F[0,10] B")) == str(parse("F[0,0] G[0,5] A & F[0,5] B"))
    assert horizon_family(parse("F[0,7] G[0,5] A & F[0,12] B")) == horizon_family(parse("F[0,3] G[0,5] A & F[0,8] B"))
    # the time-invariant MRA reads the next stage at t = 0, with the whole horizon left: tied to T
    assert end_anchored_horizon(parse("F[0,10] A & F[0,10] B"), reach.TIME_INVARIANT_MRA) is None
    assert str(with_horizon(parse("F[0,5] A"), 5.3)) == "F[0,5.3] A"  # no float noise in the key
    with pytest.raises(ValueError, match="not end-anchored"):
        with_horizon(parse("F[1,10] A"), 15)
    with pytest.raises(ValueError, match="no member with horizon 4"):
        with_horizon(parse("F[0,5] G[0,5] A & F[0,10] B"), 4)


def test_a_brief_printout_keeps_the_stage_lines_and_drops_the_mra_counts():
    programme = compiled("G[0,7] !B & F[0,7] A")
    full, brief = str(programme).splitlines(), programme.text(brief=True).splitlines()
    assert any(line.startswith("MRA over 1 obligations") for line in full)
    assert not any(line.startswith("MRA over") for line in brief)
    assert brief == [line for line in full if not line.startswith("MRA over")]
