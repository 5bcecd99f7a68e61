#!/usr/bin/env python
"""A trained policy, and the scripted baseline beside it, flown in conditions it was not trained in.

    python tools/conditions.py --run RUN [--conditions configs/conditions/air.yaml]
        [--episodes 100] [--seed 1000] [--no-baseline] [--workers N]
        [--json FILE|-] [--markdown FILE] [--figure PNG]

A conditions file maps a name to overrides of the run's config in the ``--set`` grammar, env keys
only (``env.overrides.wind__steady=[-10, 0, 0]``, ``env.backend=ode_numba``); ``calm: []`` is the
training condition. Every condition flies the same episodes (seeds seed .. seed + episodes - 1,
deterministic actions), one process per condition and policy, and the table gives the mean over
episodes of each metric.
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from majppo import cli_io
from majppo.evaluate import mean_metrics
from majppo.machine import machine

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = ("E_d", "E_h", "E_v", "collision", "success", "return")
PERCENT = ("collision", "success")


def read_conditions(path: str) -> dict[str, list[str]]:
    """The conditions of a file, or a UsageError naming what is wrong with it."""
    data = cli_io.read_yaml("--conditions", Path(path))
    if not isinstance(data, dict) or not data:
        raise cli_io.UsageError(f"--conditions {path}: expected a mapping of names to lists of overrides")
    for name, sets in data.items():
        if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
            raise cli_io.UsageError(f"--conditions {path}: {name}: expected a list of KEY=VALUE strings")
        for s in sets:
            if not s.startswith("env."):
                raise cli_io.UsageError(f"--conditions {path}: {name}: {s!r}: a condition changes env keys only")
    return {str(k): list(v) for k, v in data.items()}


def _cell(metric: str, v: float | None) -> str:
    if v is None:
        return ""
    return f"{100 * v:.1f} %" if metric in PERCENT else f"{v:,.0f}"


def markdown(report: dict) -> str:
    """The table: one row per condition, trained / scripted per metric."""
    pols = report["policies"]
    cols = [c for c in COLUMNS if any(c in r.get(pols[0], {}) for r in report["conditions"].values())]
    lines = [
        "| condition | " + " | ".join(cols) + " |",
        "|---|" + "---|" * len(cols),
    ]
    for name, r in report["conditions"].items():
        cells = [" / ".join(_cell(c, r[p].get(c)) for p in pols) for c in cols]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    m = report["machine"]
    lines.append("")
    lines.append(
        f"{' / '.join(pols)}: mean of {report['episodes']} episodes (seeds {report['seeds'][0]}-"
        f"{report['seeds'][-1]}, deterministic actions); machine: {m['cpu']}, {m['cores']} cores."
    )
    return "\n".join(lines)


def figure(report: dict, path: str) -> None:
    """Per metric, the conditions' means side by side for each policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pols, names = report["policies"], list(report["conditions"])
    cols = [c for c in COLUMNS[:5] if c in report["conditions"][names[0]][pols[0]]]
    fig, axes = plt.subplots(len(cols), 1, figsize=(max(8, 0.7 * len(names)), 2.2 * len(cols)), dpi=100, sharex=True)
    x, w = np.arange(len(names)), 0.8 / len(pols)
    for ax, c in zip(np.atleast_1d(axes), cols, strict=True):
        for k, p in enumerate(pols):
            scale = 100.0 if c in PERCENT else 1.0
            ax.bar(
                x + (k - (len(pols) - 1) / 2) * w, [report["conditions"][n][p][c] * scale for n in names], w, label=p
            )
        ax.set_ylabel(f"{c}{' (%)' if c in PERCENT else ''}")
        ax.grid(alpha=0.3, axis="y")
    axes = np.atleast_1d(axes)
    axes[0].legend(fontsize=8)
    axes[-1].set_xticks(x, names, rotation=30, ha="right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a training run directory")
    ap.add_argument("--conditions", default=str(ROOT / "configs/conditions/air.yaml"))
    ap.add_argument("--episodes", type=cli_io.positive_int, default=100)
    ap.add_argument("--seed", type=cli_io.nonnegative_int, default=1000, help="first seed (default: the held-out 1000)")
    ap.add_argument("--no-baseline", action="store_true", help="the trained policy only")
    ap.add_argument("--workers", type=cli_io.positive_int, help="processes (default: the CPU count)")
    ap.add_argument("--json", metavar="FILE|-", help="the report as JSON ('-': stdout alone, the table on stderr)")
    ap.add_argument("--markdown", metavar="FILE", help="the table as markdown")
    ap.add_argument("--figure", metavar="PNG", help="the table as bar charts")
    args = ap.parse_args(argv)
    try:
        cli_io.check_json_dest(args.json)
        conditions = read_conditions(args.conditions)
        cli_io.trained_policy(args.run)  # a bad --run is named before any episode
        policies = ["trained"] + ([] if args.no_baseline else ["scripted"])
        seeds = list(range(args.seed, args.seed + args.episodes))
        jobs = [(name, p) for name in conditions for p in policies]
        # spawned, not forked: torch's threads, started by the check above, do not survive a fork
        with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {j: pool.submit(mean_metrics, args.run, j[1], conditions[j[0]], seeds) for j in jobs}
            results = {j: f.result() for j, f in futures.items()}
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    except (ValueError, ImportError) as e:  # a condition the env rejects: its key and value named
        return cli_io.fail(cli_io.UsageError(f"--conditions {args.conditions}: {' '.join(str(e).split())}"))
    report = {
        "run": args.run,
        "conditions_file": args.conditions,
        "policies": policies,
        "episodes": args.episodes,
        "seeds": seeds,
        "machine": machine(),
        "conditions": {n: {p: results[n, p] for p in policies} for n in conditions},
    }
    table = markdown(report)
    print(table, file=cli_io.report_stream(args.json))
    if args.markdown:
        Path(args.markdown).write_text(table + "\n")
    if args.figure:
        figure(report, args.figure)
    if args.json:
        cli_io.write_json(report, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
