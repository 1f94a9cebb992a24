"""widgets.entry_horizons and widgets.HorizonTubes: a slider of T read from one long reach tube."""

import numpy as np

from stlreach_lite import reach, widgets, workers


def test_entry_horizons_finds_where_a_value_linear_in_the_time_to_go_crosses_zero():
    # a single integrator's reach value at distance d from the target: h = d - (time to go)
    times = np.arange(0.0, 12.5, 1.0)
    d = np.array([-1.0, 0.0, 3.4, 11.5, 13.0])
    values = d[None, :] - (times[-1] - times)[:, None]
    need = widgets.entry_horizons(times, values)
    np.testing.assert_allclose(need[:4], [0.0, 0.0, 3.4, 11.5])  # in the set already: 0; else exact (linear)
    assert np.isnan(need[4])  # never in the set within 12 s


def test_horizon_tubes_solve_once_and_read_the_long_tube_at_longest_minus_T(monkeypatch):
    solved, read_at = [], []

    class FakeTube:
        times, values = np.array([0.0, 1.0, 2.0]), np.array([[-1.0], [0.5], [1.5]])

        def contains(self, states, t):
            read_at.append(t)
            return np.zeros(len(states), bool)

    monkeypatch.setattr(workers, "solve_all", lambda questions, desc: solved.extend(questions))
    monkeypatch.setattr(reach, "feasible_set", lambda sc, spec, progress, **options: FakeTube())
    tubes = widgets.HorizonTubes({"A": ("scenario", "A"), ("B", 1.0): ("moved", "B")}, longest=12.0)
    assert [(sc, spec) for sc, spec, _ in solved] == [("scenario", "F[0,12] A"), ("moved", "F[0,12] B")]
    assert all(options == {"time_step": 1.0} for _, _, options in solved)
    tubes.brt(("B", 1.0), 7.0, np.zeros((3, 2)))
    assert read_at == [5.0]
    np.testing.assert_allclose(tubes.read("A")[1], [1 + 1 / 3])  # 0.5 at 1 s to go, -1 at 2 s: 0 a third on
    assert tubes.read("A") is tubes.read("A")  # kept in memory, not read again
