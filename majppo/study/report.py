"""A study's outputs: the markdown tables, the learning-curve figures, the earlier results JSON and
the docs pages' study blocks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..machine import machine_name
from .grid import ROOT, TRAIN_WINDOW
from .runs import curve_of
from .summary import column

DOCS = ROOT / "docs"  # the pages whose study blocks the tables replace (docs/*.md; never the README)


def _fmt(m: str, s: dict) -> str:
    if m not in s:
        return ""
    if "mean" not in s[m]:  # some seed has no value (never succeeded, or too short a run)
        missing = sum(not np.isfinite(v) for v in s[m]["per_seed"])
        return f"none in {missing} of {len(s[m]['per_seed'])} seeds"
    mean, (lo, hi) = s[m]["mean"], s[m]["ci95"]
    if m in ("collision", "success", "obstacle_contact", "crash"):
        return f"{100 * mean:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"
    return f"{mean:,.0f} [{lo:,.0f}, {hi:,.0f}]" if abs(mean) >= 100 else f"{mean:.1f} [{lo:.1f}, {hi:.1f}]"


def _machines(results: dict) -> str:
    """Which machine trained and evaluated which rows (a row kept from earlier results keeps its)."""

    by: dict[str, list[str]] = {}
    for row, r in results["rows"].items():
        seeds: dict[str, list[str]] = {}  # a row whose seeds ran on several machines: its seeds on each
        for s, m in r.get("seed_machines", {}).items():
            seeds.setdefault(machine_name(m), []).append(s)
        if len(seeds) > 1:
            for m, ss in seeds.items():
                by.setdefault(m, []).append(f"{row} seed{'s' * (len(ss) > 1)} {', '.join(ss)}")
        else:
            by.setdefault(machine_name(r.get("machine", results["machine"])), []).append(row)
    if len(by) <= 1:
        return f"machine: {next(iter(by), machine_name(results['machine']))}."
    return "machines: " + "; ".join(f"{m} ({', '.join(rows)})" for m, rows in by.items()) + "."


def markdown(results: dict, part: str | None = None) -> str:
    """The tables of `part` (default the grid's ``part``: the held-out episodes, or the validation
    episodes of a grid that chooses a setting)."""
    part = part or results["grid"].get("part", "test")
    ep, table = results["grid"][part], results["grid"]["table"]
    head = ["row", "seeds"] + table + ["worst seed: collision / success", "train wall time (min)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row, r in results["rows"].items():
        s = r[part]
        n = len(s.get("seeds", []))
        worst = ""
        if "collision" in s and "success" in s:
            worst = f"{100 * max(s['collision']['per_seed']):.0f} % / {100 * min(s['success']['per_seed']):.0f} %"
        wt = [w for w in r.get("wall_time", []) if w]
        wall = f"{np.mean(wt) / 60:.1f}" if wt else ""
        cells = [_fmt(m, column(r, part, m)) for m in table]
        lines.append("| " + " | ".join([row, str(n)] + cells + [worst, wall]) + " |")
    lines.append("")
    lines.append(
        f"Mean over seeds [95 % stratified-bootstrap CI, rliable], each seed the mean of {ep['episodes']} "
        f"episodes (seeds {ep['seed']}-{ep['seed'] + ep['episodes'] - 1}, deterministic actions); "
        + ("collision = obstacle contact or crash; " if "collision" in table else "")
        + (
            "train_return: the training episodes' return, its mean over the run's iterations; "
            f"train_return_drop: its best mean over {TRAIN_WINDOW} successive iterations "
            f"less the last {TRAIN_WINDOW}'s; "
            if {"train_return", "train_return_drop"} & set(table)
            else ""
        )
        + _machines(results)
    )
    pairs = results.get("comparisons", {}).get(part, {})
    if pairs:
        lines += ["", "| probability of improvement | " + " | ".join(table) + " |", "|" + "---|" * (len(table) + 1)]
        for name, cols in pairs.items():
            cells = [
                f"{c['p']:.2f} [{c['ci95'][0]:.2f}, {c['ci95'][1]:.2f}]" if c else ""
                for c in (cols.get(m) for m in table)
            ]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines += [
            "",
            "P(a run of the first row scores better than a run of the second) on the per-seed means, lower "
            "being better for the errors"
            + (", collisions and train_return_drop" if "train_return_drop" in table else " and collisions")
            + " [95 % stratified-bootstrap CI, rliable]; 0.5: no difference.",
        ]
    gap = results.get("gap", {})
    if gap.get(part):
        here, there = gap["of"]
        cols = [m for m in table if any(m in g for g in gap[part].values())]
        lines += [
            "",
            f"| gap: {here} less {there} | seeds | " + " | ".join(cols) + " |",
            "|" + "---|" * (len(cols) + 2),
        ]
        for row, g in gap[part].items():
            lines.append(f"| {row} | {len(g['seeds'])} | " + " | ".join(_fmt(m, g) for m in cols) + " |")
        lines += [
            "",
            f"The same runs' per-seed means judged on {here} less those judged on {there}, their mean "
            "[95 % stratified-bootstrap CI, rliable] over the seeds both hold; collision and success in points.",
        ]
    return "\n".join(lines)


def curves(results: dict, path: Path, name: str = "curve") -> None:
    """The learning-curve figure from the rows' curves `name` (a key of CURVES: the columns of the
    file it names, when tabulated)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = results["grid"][name]
    drawn = {r: v[name] for r, v in results["rows"].items() if v.get(name, {}).get("of") == curve_of(c)}
    if not drawn:  # no run wrote the file (train.eval_episodes 0): no empty figure, nor a stale one
        path.unlink(missing_ok=True)
        return
    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    cmap = plt.cm.tab10 if len(drawn) <= 10 else plt.cm.tab20  # tab20's pairs of shades: for many rows only
    for k, (row, curve) in enumerate(drawn.items()):
        x, y = np.array(curve["x"]), np.array(curve["y"])
        color = cmap(k % cmap.N)
        ax.plot(x / 1e3, y.mean(0), color=color, label=f"{row} ({len(y)} seeds)")
        ax.fill_between(x / 1e3, y.min(0), y.max(0), color=color, alpha=0.12)
    ax.set_xlabel(f"{'env steps' if c['x'] == 'env_steps' else 'training episodes'} (thousands)")
    what = "return (sum over UAVs)" if c["y"] == "return" else c["y"]
    if name == "curve":
        ax.set_ylabel(f"evaluation {what}, trainer's eval episodes")
    else:
        ax.set_ylabel(f"training {what}, mean over {c['window']} iterations")
    ax.set_title(f"study {results['grid']['name']}: mean and range over seeds")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def read_results(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def update_docs(name: str, table: str, docs: Path = DOCS) -> list[Path]:
    """Replace the block of grid `name` by `table` in every page of docs/*.md that holds its markers;
    the pages written."""
    start, end = f"<!-- study:{name} -->", f"<!-- /study:{name} -->"
    written = []
    for page in sorted(docs.glob("*.md")):
        text = page.read_text()
        if start not in text or end not in text:
            continue
        a, b = text.index(start) + len(start), text.index(end)
        page.write_text(text[:a] + "\n" + table + "\n" + text[b:])
        written.append(page)
    return written


def growth(results: dict, path: Path) -> None:
    """The figure of how learning grows with experience: per metric of the grid's ``growth``, each
    row's mean over seeds on the grid's episodes with its 95 % CI as a band, against the row's mean
    env steps (rows of one configuration at growing budgets, ``extends``), the baseline as a line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid, part = results["grid"], results["grid"].get("part", "test")
    metrics = grid.get("growth") or []
    rows = {r: v for r, v in results["rows"].items() if all(v.get("env_steps") or [None])}
    points = sorted(
        (float(np.mean(v["env_steps"])), r)
        for r, v in rows.items()
        if all(m in v[part] and "mean" in v[part][m] for m in metrics)
    )
    if not metrics or len(points) < 2:  # no growth to draw: no figure, nor a stale one
        path.unlink(missing_ok=True)
        return
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.5 * len(metrics), 4), dpi=100, squeeze=False)
    x = np.array([p for p, _ in points]) / 1e6
    for ax, m in zip(axes[0], metrics, strict=True):
        scale = 100.0 if m in ("collision", "success", "obstacle_contact", "crash") else 1.0
        s = [results["rows"][r][part][m] for _, r in points]
        mean = scale * np.array([v["mean"] for v in s])
        lo, hi = (scale * np.array([v["ci95"][k] for v in s]) for k in (0, 1))
        seeds = sorted({len(results["rows"][r][part]["seeds"]) for _, r in points})
        ax.plot(x, mean, "o-", color="C0", label=f"{grid['name']} ({'-'.join(map(str, seeds))} seeds a budget)")
        ax.fill_between(x, lo, hi, color="C0", alpha=0.2)
        base = results["rows"].get("scripted", {}).get(part, {}).get(m, {})
        if "mean" in base:
            ax.axhline(scale * base["mean"], color="C3", ls="--", label="scripted baseline")
        ax.set_xlabel("env steps of training (millions)")
        ax.set_ylabel(f"{m}{' (%)' if scale != 1.0 else ''}")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize="small")
    ep = grid[part]
    fig.suptitle(
        f"study {grid['name']}: mean and 95 % CI over seeds, episodes {ep['seed']}-{ep['seed'] + ep['episodes'] - 1}",
        fontsize="medium",
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
