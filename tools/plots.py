#!/usr/bin/env python
"""The paper's figures as PNG files, from run directories.

    python tools/plots.py RUN_DIR [RUN_DIR ...] [--out DIR] [--metric return] [--smooth W]
                          [--policy trained|scripted|zero|random] [--seed S] [--backend B] [--no-episode]

- ``figure4_learning_curves.png`` (paper Figure 4): the summed reward of the UAVs (metrics.csv's
  ``return``, the mean over the iteration's episodes of the return summed over agents) against the
  training iteration, one curve per algorithm (config ``algo.name``): the mean across the seeds
  (run directories) and its 95 % confidence band (Student t over seeds; no band for one seed).
  Runs are aligned by iteration; at every iteration the runs that reached it count.
- ``figure6_xi.png`` (paper Figure 6): the same, grouped by algorithm and ``algo.xi``
  (MAIPPO, MAJPPO xi = ..., MAPPO).
- ``figure5_episode.png`` (paper Figure 5, a1-a5): one deterministic episode: the trajectories in
  3-D (east, north, up) with the obstacles, the inter-UAV distances against d_form, the altitudes
  against h_target, the airspeeds against V_target and each UAV's distance to its nearest obstacle
  surface. The policy is the first run's trained one (mean actions), or ``--policy scripted``.
"""

from __future__ import annotations

import argparse
import csv
import sys
import warnings
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from majppo import cli_io
from majppo.episode import play_episode
from majppo.run import Run

CURVE_SIZE = (8.0, 5.0)  # inches, at DPI: 800 x 500 pixels
EPISODE_SIZE = (15.0, 8.0)  # 1500 x 800 pixels
DPI = 100
ALGO_LABELS = {"maippo": "MAIPPO", "majppo": "MAJPPO", "mappo": "MAPPO"}


# ----------------------------------------------------------------------------- learning curves


def read_run(run_dir: Path, metric: str = "return") -> dict:
    """{"name", "algo", "xi", "iteration": array, "value": array} of one run directory."""
    cfg = Run(run_dir, arg="run").config_dict()  # as written: the figures read its algo section only
    algo = cfg.get("algo", {}) or {}
    with open(run_dir / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    if rows and metric not in rows[0]:
        raise KeyError(f"{run_dir}/metrics.csv has no column {metric!r}; columns: {', '.join(rows[0])}")
    it = np.array([int(r["iteration"]) for r in rows], dtype=int)
    val = np.array([float(r[metric]) if r[metric] != "" else np.nan for r in rows])
    return {
        "name": run_dir.name,
        "algo": str(algo.get("name", "majppo")),
        "xi": float(algo.get("xi", 0.9)),
        "iteration": it,
        "value": val,
    }


def group_label(run: dict, by_xi: bool) -> str:
    name = ALGO_LABELS.get(run["algo"], run["algo"])
    if by_xi and run["algo"] == "majppo":
        return f"{name} ξ = {run['xi']:g}"
    return name


def smooth(y: np.ndarray, w: int) -> np.ndarray:
    """Trailing moving average over w iterations (w <= 1: unchanged)."""
    if w <= 1 or len(y) == 0:
        return y
    c = np.cumsum(np.insert(np.nan_to_num(y), 0, 0.0))
    out = np.empty_like(y, dtype=float)
    for i in range(len(y)):
        lo = max(0, i + 1 - w)
        out[i] = (c[i + 1] - c[lo]) / (i + 1 - lo)
    return out


def mean_band(runs: list[dict], w: int = 1):
    """Iterations, mean across runs, and the 95 % t-interval half-width (0 where fewer than 2 runs)."""
    from scipy import stats

    its = sorted(set().union(*[set(r["iteration"].tolist()) for r in runs]))
    table = np.full((len(runs), len(its)), np.nan)
    pos = {it: k for k, it in enumerate(its)}
    for j, r in enumerate(runs):
        v = smooth(r["value"], w)
        for it, x in zip(r["iteration"], v, strict=True):
            table[j, pos[int(it)]] = x
    n = np.sum(~np.isnan(table), axis=0)
    with warnings.catch_warnings():  # columns with one run: no spread (0 below)
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(table, axis=0)
        sd = np.nanstd(table, axis=0, ddof=1) if len(runs) > 1 else np.zeros(len(its))
    sd = np.where(n > 1, np.nan_to_num(sd), 0.0)
    half = np.where(n > 1, stats.t.ppf(0.975, np.maximum(n - 1, 1)) * sd / np.sqrt(np.maximum(n, 1)), 0.0)
    return np.array(its), mean, half, n


def plot_curves(runs: list[dict], path: Path, by_xi: bool, metric: str, w: int, title: str) -> Path:
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in runs:
        groups[group_label(r, by_xi)].append(r)
    fig, ax = plt.subplots(figsize=CURVE_SIZE, dpi=DPI)
    for k, (label, rs) in enumerate(sorted(groups.items())):
        it, mean, half, n = mean_band(rs, w)
        color = f"C{k}"
        ax.plot(it, mean, color=color, lw=1.5, label=f"{label} (n = {len(rs)} seed{'s' if len(rs) > 1 else ''})")
        if len(rs) > 1:
            ax.fill_between(it, mean - half, mean + half, color=color, alpha=0.25, lw=0)
    ax.set_xlabel("training iteration")
    what = "summed reward of the UAVs (mean episode return)" if metric == "return" else metric
    ax.set_ylabel(what)
    ax.set_title(
        title + (f", moving average over {w} iterations" if w > 1 else "") + "; bands: 95 % CI across seeds",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- one episode (Figure 5)


def run_episode_trace(env, policy, seed: int) -> dict:
    """States (S, N, 12) from the reset to the end of one episode, and the scenario's constants."""
    xs = []
    ep = play_episode(env, policy, seed, on_step=lambda t, e, *_: xs.append(e.uav_states))
    s = env.scenario
    return {
        "x": np.array(xs),
        "obstacles": np.array(env.obstacles).reshape(-1, 3),
        "radius": s.obstacle_radius,
        "target": dict(s.target),
        "d_form": s.d_form,
        "V_target": s.V_target,
        "dt": s.agent_step,
        "agents": list(env.possible_agents),
        "seed": int(seed),
        "end": ep.end,
    }


def plot_episode(tr: dict, path: Path, title: str) -> Path:
    X = tr["x"]
    S, N, _ = X.shape
    t = np.arange(S) * tr["dt"]
    pn, pe, h = X[:, :, 0], X[:, :, 1], X[:, :, 2]
    fig = plt.figure(figsize=EPISODE_SIZE, dpi=DPI)
    fig.suptitle(f"{title}: seed {tr['seed']}, {S - 1} steps ({tr['end']})", fontsize=11)
    colors = [f"C{i}" for i in range(N)]

    ax = fig.add_subplot(2, 3, 1, projection="3d")
    u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 9j]
    for c in tr["obstacles"]:
        r = tr["radius"]
        ax.plot_wireframe(
            c[1] + r * np.cos(u) * np.sin(v),
            c[0] + r * np.sin(u) * np.sin(v),
            c[2] + r * np.cos(v),
            color="0.5",
            lw=0.4,
        )
    for i in range(N):
        ax.plot(pe[:, i], pn[:, i], h[:, i], color=colors[i], lw=1.5, label=tr["agents"][i])
        ax.scatter(pe[0, i], pn[0, i], h[0, i], color=colors[i], marker="o", s=12)
    tg = tr["target"]
    ax.scatter(tg["pe"], tg["pn"], tg["h"], color="green", marker="*", s=80, label="target")
    ax.set_xlabel("east pe (m)")
    ax.set_ylabel("north pn (m)")
    ax.set_zlabel("up h (m)")
    pts = np.concatenate(
        [np.c_[pe.ravel(), pn.ravel(), h.ravel()], tr["obstacles"][:, [1, 0, 2]], [[tg["pe"], tg["pn"], tg["h"]]]]
    )
    span = np.maximum(pts.max(0) - pts.min(0), 1.0)
    aspect = span / span.max()
    aspect[2] = max(aspect[2], 0.4)  # metres the same on the horizontal axes, the vertical exaggerated
    ax.set_box_aspect(tuple(aspect))
    ax.set_title(
        "(a1) trajectories and obstacles" + (" (vertical exaggerated)" if aspect[2] > span[2] / span.max() else ""),
        fontsize=10,
    )
    ax.legend(fontsize=7, loc="upper left")

    def panel(k, title, ylabel):
        ax = fig.add_subplot(2, 3, k)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        return ax

    ax = panel(2, "(a2) distances between UAVs", "distance (m)")
    for k, (i, j) in enumerate(zip(*np.triu_indices(N, 1), strict=True)):
        ax.plot(
            t,
            np.linalg.norm(X[:, i, 0:3] - X[:, j, 0:3], axis=1),
            color=f"C{k}",
            label=f"{tr['agents'][i]}-{tr['agents'][j]}",
        )
    ax.axhline(tr["d_form"], color="k", ls="--", lw=1, label="d_form")
    ax.legend(fontsize=8)

    ax = panel(3, "(a3) altitudes", "altitude h (m)")
    for i in range(N):
        ax.plot(t, h[:, i], color=colors[i], label=tr["agents"][i])
    ax.axhline(tg["h"], color="k", ls="--", lw=1, label="h_target")
    ax.legend(fontsize=8)

    ax = panel(4, "(a4) airspeeds", "airspeed V (m/s)")
    V = np.linalg.norm(X[:, :, 3:6], axis=2)
    for i in range(N):
        ax.plot(t, V[:, i], color=colors[i], label=tr["agents"][i])
    ax.axhline(tr["V_target"], color="k", ls="--", lw=1, label="V_target")
    ax.legend(fontsize=8)

    ax = panel(5, "(a5) distance to the nearest obstacle surface", "distance (m)")
    if len(tr["obstacles"]):
        d = np.linalg.norm(X[:, :, None, 0:3] - tr["obstacles"][None, None], axis=3) - tr["radius"]
        for i in range(N):
            ax.plot(t, d[:, :, :].min(axis=2)[:, i], color=colors[i], label=tr["agents"][i])
        ax.axhline(0.0, color="r", ls=":", lw=1, label="contact")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no obstacles", ha="center", va="center", transform=ax.transAxes)

    ax = panel(6, "ground track (top view)", "north pn (m)")
    ax.set_xlabel("east pe (m)")
    for c in tr["obstacles"]:
        ax.add_patch(plt.Circle((c[1], c[0]), tr["radius"], color="0.6", alpha=0.5))
    for i in range(N):
        ax.plot(pe[:, i], pn[:, i], color=colors[i], label=tr["agents"][i])
    ax.plot(tg["pe"], tg["pn"], "g*", ms=10, label="target")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)

    fig.subplots_adjust(left=0.05, right=0.98, bottom=0.07, top=0.9, wspace=0.28, hspace=0.35)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def episode_figure(run: Path | None, policy: str | None, seed: int, backend: str | None, out: Path, sets=()) -> Path:
    import torch

    from majppo.replay import replay_setup

    torch.set_num_threads(1)
    factory, name, make_policy = replay_setup(str(run) if run else None, policy, sets=sets, backend=backend)
    try:
        env = factory()
    except (ValueError, TypeError) as e:  # an unknown backend or scenario key
        raise cli_io.UsageError(f"--backend {backend}: {e}" if backend else f"--set {' '.join(sets)}: {e}") from None
    try:
        tr = run_episode_trace(env, make_policy(env), seed)
    finally:
        env.close()
    title = f"{run.name if run else 'default env'}, policy {name}"
    return plot_episode(tr, out / "figure5_episode.png", title)


# ----------------------------------------------------------------------------- main


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="*", type=Path, help="run directories (config.yaml, metrics.csv, checkpoints/)")
    p.add_argument("--out", type=Path, default=Path("plots"), help="output directory (default: plots)")
    p.add_argument("--metric", default="return", help="metrics.csv column of the learning curves (default: return)")
    p.add_argument("--smooth", type=int, default=1, help="moving average over this many iterations (default 1: none)")
    p.add_argument(
        "--policy",
        choices=("trained", "scripted", "zero", "random"),
        help="policy of the Figure 5 episode (default: trained, the first run's)",
    )
    p.add_argument("--seed", type=cli_io.nonnegative_int, default=1_000_000_000, help="seed of the Figure 5 episode")
    p.add_argument("--backend", help="override env.backend for the Figure 5 episode")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="configuration override for the Figure 5 env, e.g. env.overrides.episode_steps=20",
    )
    p.add_argument("--no-episode", action="store_true", help="skip Figure 5")
    args = p.parse_args(argv)
    if not args.runs and (args.no_episode or args.policy in (None, "trained")):
        p.error("give run directories, or --policy scripted|zero|random for Figure 5 alone")
    args.out.mkdir(parents=True, exist_ok=True)
    written = []
    try:
        runs = [read_run(r, args.metric) for r in args.runs]
    except (cli_io.UsageError, FileNotFoundError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if runs:
        written.append(
            plot_curves(
                runs,
                args.out / "figure4_learning_curves.png",
                False,
                args.metric,
                args.smooth,
                "Learning curves per algorithm (Figure 4)",
            )
        )
        written.append(
            plot_curves(
                runs,
                args.out / "figure6_xi.png",
                True,
                args.metric,
                args.smooth,
                "Learning curves per algorithm and ξ (Figure 6)",
            )
        )
    if not args.no_episode:
        policy = args.policy or "trained"
        run = args.runs[0] if args.runs else None
        if policy == "trained" and run is not None and not (run / "checkpoints").is_dir():
            print(
                f"error: {run} has no checkpoints/ for the Figure 5 episode (use --policy or --no-episode)",
                file=sys.stderr,
            )
            return 2
        from majppo.config import ConfigError

        try:
            written.append(episode_figure(run, policy, args.seed, args.backend, args.out, args.set))
        except (cli_io.UsageError, ConfigError, ImportError) as e:  # names the argument or the config key
            return cli_io.fail(e)
    for w in written:
        print(f"wrote {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
