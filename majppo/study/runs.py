"""What a study's run directory holds: its evaluations on the grid's episodes, its training figures
(metrics.csv) and its learning curves."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from .grid import TRAIN_WINDOW


def eval_file(grid: dict | None, part: str) -> str:
    """The file of a run's (or the baseline's) evaluation on `part`: ``PART.json`` in the env it was
    trained in, ``PART-NAME.json`` in the grid's ``evaluate`` env, so one run keeps both."""
    name = grid["evaluate"]["name"] if grid else ""
    return f"{part}-{name}.json" if name else f"{part}.json"


def evaluated(path: Path, episodes: dict) -> bool:
    """Whether `path` holds an evaluation on the episodes `episodes` ({seed, episodes}) of the grid:
    one on other episodes (the grid's set changed since it was written) is made again."""
    try:
        seeds = json.loads(path.read_text()).get("seeds")
    except (OSError, ValueError):
        return False
    return seeds == list(range(episodes["seed"], episodes["seed"] + episodes["episodes"]))


def finished(run_dir: Path, grid: dict | None = None) -> dict | None:
    """A run's evaluations (and wall time, env steps) once both are written (on the grid's episodes,
    given a grid), else None."""
    paths = {part: run_dir / eval_file(grid, part) for part in ("validation", "test")}
    if not all(p.exists() for p in paths.values()):
        return None
    if grid is not None and not all(evaluated(p, grid[part]) for part, p in paths.items()):
        return None
    result = {part: json.loads(p.read_text())["episodes"] for part, p in paths.items()}
    rows = _metrics(run_dir)
    last = {k: float(v) for k, v in rows[-1].items() if v not in ("", None)} if rows else {}
    result["wall_time"], result["env_steps"] = last.get("wall_time"), last.get("env_steps")
    result["training"] = {"episodes_to_success": episodes_to_success(run_dir, rows), **training_return(rows)}
    return result


def _metrics(run_dir: Path) -> list[dict]:
    """The rows of a run's metrics.csv, one an iteration (none without the file)."""
    path = run_dir / "metrics.csv"
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def training_return(rows: list[dict]) -> dict:
    """The training return's mean over the run's iterations (the height of the learning curve) and
    how far it fell back: the best mean of TRAIN_WINDOW successive iterations less the last's."""
    r = np.array([float(row["return"]) for row in rows])
    if len(r) < TRAIN_WINDOW:
        return {"train_return": float(r.mean()) if len(r) else float("nan"), "train_return_drop": float("nan")}
    window = np.convolve(r, np.ones(TRAIN_WINDOW) / TRAIN_WINDOW, mode="valid")
    return {"train_return": float(r.mean()), "train_return_drop": float(window.max() - window[-1])}


def episodes_to_success(run_dir: Path, rows: list[dict]) -> float:
    """Training episodes until the end of the first iteration in which one succeeded (the run's
    metrics rows; at the resolution of an iteration); NaN if none did."""
    from ..run import Run

    per_iteration = Run(run_dir).config.train.episodes_per_iteration
    for r in rows:
        if float(r.get("success") or 0.0) > 0.0:
            return float(int(r["iteration"]) * per_iteration)
    return float("nan")


def learning_curves(
    rows,
    runs_dir: Path,
    y: str = "return",
    x: str = "env_steps",
    seeds=None,
    source: str = "eval.csv",
    window: int = 1,
    grid: dict | None = None,
) -> dict:
    """Per row: (x, the column y of `source` (seeds, points)) from that file of its finished runs (of
    `seeds` if given: the table's), aligned by iteration; x is env steps (episodes that end early
    make them differ between seeds: their mean) or training episodes. With a `window`, the means of
    y over blocks of that many successive rows from the first (the rows of a last, shorter block
    left out), each at the block's last x."""
    from ..run import Run

    out = {}
    for row in rows:
        series = []
        dirs = (
            sorted((runs_dir / row).glob("seed_*")) if seeds is None else [runs_dir / row / f"seed_{s}" for s in seeds]
        )
        for seed_dir in dirs:
            f = seed_dir / source
            if f.exists() and finished(seed_dir, grid) is not None:
                per_iteration = Run(seed_dir).config.train.episodes_per_iteration
                with open(f, newline="") as fh:
                    series.append(
                        {
                            int(r["iteration"]): (
                                float(r["env_steps"]) if x == "env_steps" else int(r["iteration"]) * per_iteration,
                                float(r[y]),
                            )
                            for r in csv.DictReader(fh)
                        }
                    )
        if series:
            its = sorted(set.intersection(*[set(s) for s in series]))
            xs = np.array([[s[i][0] for i in its] for s in series]).mean(0)
            ys = np.array([[s[i][1] for i in its] for s in series])
            blocks = len(its) // window
            if blocks:
                n = blocks * window
                out[row] = (xs[:n][window - 1 :: window], ys[:, :n].reshape(len(series), blocks, window).mean(2))
    return out


def curve_of(spec: dict) -> list:
    """What a curve of the grid's `spec` is of, as a results JSON keeps it with the curve."""
    return [spec["y"], spec["x"], *([spec["window"]] if "window" in spec else [])]


def eval_points(cfg) -> int:
    """How many evaluations a run of `cfg` makes (eval.csv's rows): the initial policy's, one every
    train.checkpoint_every iterations and the last iteration's."""
    t = cfg.train
    return len({0, t.iterations, *range(t.checkpoint_every, t.iterations + 1, t.checkpoint_every)})


def head_of_curve(curve: dict, points: int) -> dict:
    """A row's curve up to its first `points` evaluations."""
    return {**curve, "x": curve["x"][:points], "y": [y[:points] for y in curve["y"]]}
