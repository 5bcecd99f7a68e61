"""Statistics over training runs, from rliable: the mean and its 95 % stratified-bootstrap CI, the
interquartile mean, and the probability of improvement of one set of runs over another. Each
interval is seeded, so the same runs give the same interval in any process."""

from __future__ import annotations

import warnings

import numpy as np


def interval(values: np.ndarray, reps: int = 20000, seed: int = 0) -> tuple[float, float, float]:
    """Mean over runs and its 95 % stratified-bootstrap CI (rliable)."""
    from rliable import library as rly

    scores = {"x": np.asarray(values, float).reshape(-1, 1)}
    if len(values) == 1:
        v = float(values[0])
        return v, v, v
    # rliable draws its resamples from numpy's global generator (its random_state only reaches arch):
    # seed that one for the call, so that the same runs give the same interval in any process
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():  # rliable passes arch a RandomState, which arch deprecates
            warnings.simplefilter("ignore", FutureWarning)
            point, ci = rly.get_interval_estimates(
                scores, lambda s: np.array([np.mean(s)]), reps=reps, random_state=np.random.RandomState(seed)
            )
    finally:
        np.random.set_state(saved)
    return float(point["x"][0]), float(ci["x"][0, 0]), float(ci["x"][1, 0])


def iqm(per_run_episodes: list[list[float]]) -> float:
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(per_run_episodes, float)))


def improvement(x: np.ndarray, y: np.ndarray, reps: int = 20000, seed: int = 0) -> tuple[float, float, float]:
    """P(X > Y) of one run of X against one of Y from their per-run scores (higher is better), with
    its 95 % stratified-bootstrap CI (rliable's probability of improvement; a tie counts one half)."""
    from rliable import library as rly
    from rliable import metrics

    if len(x) == 1 and len(y) == 1:  # every resample is the same pair: the bootstrap's answer, exactly
        p = 0.5 if x[0] == y[0] else float(x[0] > y[0])
        return p, p, p
    pair = {"x,y": (np.asarray(x, float).reshape(-1, 1), np.asarray(y, float).reshape(-1, 1))}
    saved = np.random.get_state()  # as in interval(): the same runs give the same interval anywhere
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            point, ci = rly.get_interval_estimates(
                pair, metrics.probability_of_improvement, reps=reps, random_state=np.random.RandomState(seed)
            )
    finally:
        np.random.set_state(saved)
    lo, hi = np.ravel(ci["x,y"])
    return float(point["x,y"]), float(lo), float(hi)
