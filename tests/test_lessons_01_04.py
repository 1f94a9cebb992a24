"""The lesson figures of notebooks 01 and 04: a predicate's robustness over the plane, the course's
block diagram and the MRA lattice."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.patches import FancyBboxPatch  # noqa: E402

from stlreach_lite import mra, plotting, scenarios, stl  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_the_robustness_map_is_the_predicates_signed_distance_point_by_point():
    sc = scenarios.get("either_or")
    xs, ys, rho = plotting.robustness_map(sc, "T1", points=151)  # 0.1 m spacing over [0, 15]
    assert rho.shape == (151, 151)
    j, i = np.argmin(abs(ys - 6.5)), np.argmin(abs(xs - 1.5))
    assert rho[j, i] == pytest.approx(0.5)  # the centre of the 1 m box
    j, i = np.argmin(abs(ys - 7.5)), np.argmin(abs(xs - 3.0))
    assert rho[j, i] == pytest.approx(-1.0)  # 1 m past the face p_x = 2, 0.5 m past p_y = 7
    # the same as stl.robustness of a state held still, at every point of a coarse subgrid
    formula = stl.parse("!O", sc.regions)
    _, _, rho_not_o = plotting.robustness_map(sc, formula, points=151)
    for j, i in [(0, 0), (50, 40), (75, 150), (44, 31)]:
        held = np.array([[xs[i], ys[j], 0.0, 0.0]])
        assert rho_not_o[j, i] == pytest.approx(stl.robustness(formula, held, 0.5))


def test_the_robustness_map_refuses_a_temporal_formula():
    with pytest.raises(ValueError, match="temporal"):
        plotting.robustness_map(scenarios.get("either_or"), "F[0,5] T1")


def test_draw_robustness_map_draws_the_zero_level():
    ax = plotting.draw_robustness_map(scenarios.get("either_or"), "T1", limit=3)
    assert ax.collections  # the heat map and the zero level
    assert "T1" in ax.get_title()


@pytest.mark.parametrize("n", [2, 3, 4])
def test_the_lattice_has_a_node_per_subset_and_an_edge_per_obligation_and_subset(n):
    ax = plotting.draw_mra_lattice(n)
    nodes = [t for t in ax.texts if t.get_text() and not t.get_text().startswith("stage solves")]
    assert len(nodes) == 2**n  # the non-empty subsets and keep
    assert len(ax.get_lines()) == mra.schedule(n).stage_solves == mra.solves_with_sharing(n)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"reach o{i + 1} first" for i in range(n)]  # each with its coloured edges
    counts = next(t.get_text() for t in ax.texts if t.get_text().startswith("stage solves"))
    assert f"= {2**n - 1}" in counts and f"= {mra.solves_full_enumeration(n)}" in counts


def test_the_lattice_names_the_obligations():
    ax = plotting.draw_mra_lattice(3, names=["A", "B", "C"])
    assert any("to do: A, B, C" in t.get_text() for t in ax.texts)
    with pytest.raises(ValueError):
        plotting.draw_mra_lattice(3, names=["A", "B"])


def test_the_architecture_has_its_seven_blocks_each_naming_its_notebooks():
    ax = plotting.draw_architecture()
    assert sum(isinstance(p, FancyBboxPatch) for p in ax.patches) == 7
    text = " ".join(t.get_text() for t in ax.texts)
    for taught in ("notebook 01", "02-05", "06 network", "notebook 07", "notebook 08", "notebook 09"):
        assert taught in text
