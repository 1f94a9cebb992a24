"""The pieces of a two-obligation MRA (notebook 04's Build it) are the engine's: composed by hand they
give the engine's values exactly, by full enumeration and by one stage per subset."""

import numpy as np
import pytest

from stlreach_lite import mra_pieces, scenarios


@pytest.fixture(scope="module")
def pieces():
    return mra_pieces.two_obligations(scenarios.get("conflict"), progress=False)


def test_the_pieces_composed_by_hand_are_the_engines_full_enumeration_and_its_default(pieces):
    h_A, h_B, W_A, W_B, reach = pieces.arguments()
    assert W_A.shape == (len(pieces.times),) + h_A.shape and pieces.times[-1] == 7.0
    a_then_b, b_then_a = reach(np.maximum(h_A, W_B)), reach(np.maximum(h_B, W_A))
    assert np.array_equal(np.minimum(a_then_b, b_then_a)[0], pieces.union)  # the same stages, the same floats
    # the default, one stage per subset: one solve of the union of the two orderings' targets
    merged = reach(np.minimum(np.maximum(h_A, W_B), np.maximum(h_B, W_A)))[0]
    default = reach.engine(mra_options=mra_pieces.MRAOptions()).values[0]
    assert np.array_equal(merged, default)
    # the time-invariant variant, W read at time 0, accepts every state of the map; the coupled set is smaller
    invariant = np.minimum(reach(np.maximum(h_A, W_B[0])), reach(np.maximum(h_B, W_A[0])))[0]
    assert 0 < (pieces.union < 0).sum() < (invariant < 0).sum()
    assert not np.any((pieces.union < 0) & (invariant >= 0))


def test_a_target_has_one_value_per_stored_time_or_one_for_all(pieces):
    h_A, _, W_A, _, reach = pieces.arguments()
    assert np.array_equal(reach(h_A), reach(np.broadcast_to(h_A, W_A.shape)))
    with pytest.raises(ValueError, match="a target has shape"):
        reach(W_A[:3])
