"""majppo.stats: rliable's intervals and probability of improvement on small inputs with known answers."""

import numpy as np

from majppo import stats


def test_interval_is_rliable_bootstrap_of_the_mean():
    mean, lo, hi = stats.interval(np.array([1.0, 2.0, 3.0, 4.0, 10.0]))
    assert mean == 4.0 and 1.0 <= lo < 4.0 < hi <= 10.0
    assert stats.interval(np.array([2.5])) == (2.5, 2.5, 2.5)
    values = np.random.default_rng(0).normal(size=12)
    found = []
    for global_seed in (1, 2):  # whatever numpy's global generator did before, the interval is the same
        np.random.seed(global_seed)
        found.append(stats.interval(values, reps=2000))
    assert found[0] == found[1]


def test_probability_of_improvement_on_known_scores():
    assert stats.improvement([3.0, 4.0, 5.0], [0.0, 1.0, 2.0], reps=2000) == (1.0, 1.0, 1.0)
    assert stats.improvement([0.0, 1.0, 2.0], [3.0, 4.0, 5.0], reps=2000) == (0.0, 0.0, 0.0)
    from rliable import library as rly
    from rliable import metrics

    for x, y in (
        ([2.0], [1.0]),
        ([1.0], [1.0]),
        ([1.0], [2.0]),
    ):  # one run each: rliable's answer, without its resamples
        point, ci = rly.get_interval_estimates(
            {"p": (np.array([x]), np.array([y]))}, metrics.probability_of_improvement, reps=200
        )
        assert stats.improvement(x, y) == (point["p"], *np.ravel(ci["p"])) == (1.0 * (x > y) + 0.5 * (x == y),) * 3
    p, lo, hi = stats.improvement([1.0, 3.0], [2.0], reps=2000)  # one win, one loss
    assert p == 0.5 and lo == 0.0 and hi == 1.0
    # of the 25 pairs, 6 are wins and 4 ties (half each): 8 / 25
    p, lo, hi = stats.improvement([1.0, 2.0, 3.0, 4.0, 5.0], [2.0, 3.0, 4.0, 5.0, 6.0], reps=2000)
    assert np.isclose(p, 8 / 25) and lo < p < hi
