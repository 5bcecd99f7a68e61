#!/usr/bin/env python
"""Trained policies, and the scripted baseline beside them, flown in conditions they were not trained in.

    python tools/conditions.py --run [LABEL=]RUN [--run [LABEL=]RUN ...]
        [--conditions configs/conditions/air.yaml] [--episodes 100] [--seed 1000] [--no-baseline]
        [--against NAME] [--keep REPORT] [--workers N] [--json FILE|-] [--markdown FILE] [--figure PNG]

A conditions file maps a name to overrides in the ``--set`` grammar, env keys only
(``env.overrides.wind__steady=[-10, 0, 0]``, ``env.backend=ode_numba``), of the env of the first
``--run``: every policy flies that env so changed (``calm: []`` is the first run's training
condition; the baseline flies it without the keys of the learner's action, ``action.*``), on the
same episodes (seeds seed .. seed + episodes - 1, deterministic actions), one process per condition
and run. Runs with the same label are the seeds of one policy (e.g. ``--run
calm=A/seed_1 --run calm=A/seed_2 --run gusts=B/seed_1 ...``): the table gives per condition and
policy the mean over its runs of each run's mean over the episodes, with rliable's 95 % CI.
``--against NAME`` adds what each other condition changes against condition NAME: per run, the
difference of its two means (the same run on the same episodes), over the runs with rliable's CI;
e.g. a policy's transfer gap, flown on the other backend against its own (``configs/conditions/
backends.yaml``). ``--keep REPORT`` takes into this report the runs of an earlier one (its JSON) that
are not flown here, with their figures, when both fly the same conditions file and episodes: a
label's seeds need not be on one machine or of one session (each run's machine is kept).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from majppo import cli_io
from majppo.evaluate import mean_metrics
from majppo.machine import machine, machine_name
from majppo.stats import interval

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


def baseline_sets(sets: list[str]) -> list[str]:
    """A condition's overrides as the baseline flies them: without those of the learner's action
    (``action.*``: a correction's bound or fade), which the baseline, flying its own commands, has not."""
    return [s for s in sets if not s.startswith("env.overrides.action__")]


def parse_runs(values: list[str]) -> dict[str, list[str]]:
    """``--run [LABEL=]DIR`` arguments as {label: [run dirs]}, in the order given (label: "trained")."""
    runs: dict[str, list[str]] = {}
    for v in values:
        label, sep, path = v.partition("=")
        if not sep or not label or "/" in label:
            label, path = "trained", v
        if label == "scripted":
            raise cli_io.UsageError(f"--run {v}: the label 'scripted' is the baseline's")
        runs.setdefault(label, []).append(path)
    return runs


def _cell(metric: str, s: dict, signed: bool = False) -> str:
    def num(v: float) -> str:
        return f"{100 * v:{'+' if signed else ''}.1f}" if metric in PERCENT else f"{v:{'+' if signed else ''},.0f}"

    unit = (" pp" if signed else " %") if metric in PERCENT else ""
    if len(s["per_run"]) == 1:
        return num(s["mean"]) + unit
    lo, hi = s["ci95"]
    return f"{num(s['mean'])} [{num(lo)}, {num(hi)}]{unit}"


def markdown(report: dict) -> str:
    """The table: per condition, one row per policy (the mean over its runs, with its CI)."""
    pols = report["policies"]
    first = next(iter(report["conditions"].values()))[pols[0]]
    cols = [c for c in COLUMNS if c in first]
    lines = ["| condition | policy | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    for name, r in report["conditions"].items():
        for p in pols:
            lines.append(f"| {name} | {p} | " + " | ".join(_cell(c, r[p][c]) for c in cols) + " |")
    if "against" in report:
        lines += ["", f"| condition - {report['against']} | policy | " + " | ".join(cols) + " |"]
        lines.append("|---|---|" + "---|" * len(cols))
        for name, r in report["differences"].items():
            for p in pols:
                lines.append(f"| {name} | {p} | " + " | ".join(_cell(c, r[p][c], signed=True) for c in cols) + " |")
    runs = report["runs"]
    who = "; ".join(f"{label}: {', '.join(dirs)}" for label, dirs in runs.items())
    paired = (
        f"; condition - {report['against']}: per run, the difference of its two means" if "against" in report else ""
    )
    lines += [
        "",
        f"Each run: the mean of {report['episodes']} episodes (seeds {report['seeds'][0]}-{report['seeds'][-1]}, "
        f"deterministic actions) in the env of {report['env_run']} changed by the condition; a policy of several "
        f"runs: mean over runs [95 % stratified-bootstrap CI, rliable]{paired}. Runs: {who}; scripted: the baseline. "
        f"{_machines(report)}.",
    ]
    return "\n".join(lines)


def _machines(report: dict) -> str:
    """The machine of the report, or of each run where they differ (runs kept from an earlier report)."""

    by: dict[str, list[str]] = {}
    for run, m in report.get("run_machines", {}).items():
        by.setdefault(machine_name(m), []).append(run)
    if len(by) <= 1:
        return f"Machine: {machine_name(report['machine'])}"
    return "Machines: " + "; ".join(f"{m} ({', '.join(runs)})" for m, runs in by.items())


def figure(report: dict, path: str) -> None:
    """Per metric, the conditions' means side by side for each policy (bars: the CI over runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pols, names = report["policies"], list(report["conditions"])
    cols = [c for c in COLUMNS[:5] if c in report["conditions"][names[0]][pols[0]]]
    fig, axes = plt.subplots(len(cols), 1, figsize=(max(8, 0.7 * len(names)), 2.2 * len(cols)), dpi=100, sharex=True)
    x, w = np.arange(len(names)), 0.8 / len(pols)
    for ax, c in zip(np.atleast_1d(axes), cols, strict=True):
        scale = 100.0 if c in PERCENT else 1.0
        for k, p in enumerate(pols):
            s = [report["conditions"][n][p][c] for n in names]
            mean = np.array([v["mean"] for v in s]) * scale
            err = np.abs(np.array([v["ci95"] for v in s]).T * scale - mean)
            ax.bar(x + (k - (len(pols) - 1) / 2) * w, mean, w, yerr=err, capsize=2, label=p)
        ax.set_ylabel(f"{c}{' (%)' if c in PERCENT else ''}")
        ax.grid(alpha=0.3, axis="y")
    axes = np.atleast_1d(axes)
    axes[0].legend(fontsize=8)
    axes[-1].set_xticks(x, names, rotation=30, ha="right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def check_policies_fit(env_run: str, runs: list[str]) -> None:
    """A UsageError naming the --run that is not a readable run, or whose policy's observations and
    actions are not those of the env of the first --run (the env every policy flies)."""
    from majppo.policy import EnvSpec
    from majppo.replay import replay_setup
    from majppo.run import Run

    policies = {run: Run(run).policy() for run in runs}
    env = replay_setup(run=env_run, policy="trained")[0]()
    try:
        spec = EnvSpec.from_env(env)
    finally:
        env.close()
    for run, pol in policies.items():
        if not pol.spec.fits(spec):
            raise cli_io.UsageError(
                f"--run {run}: its policy's agents, observations or actions are not those of the env of {env_run}"
            )


def summary(per_run: list[dict[str, float]]) -> dict[str, dict]:
    """{metric: {mean, ci95, per_run}} over a policy's runs (rliable's interval)."""
    out = {}
    for metric in per_run[0]:
        values = [r[metric] for r in per_run]
        mean, lo, hi = interval(np.array(values))
        out[metric] = {"mean": mean, "ci95": [lo, hi], "per_run": values}
    return out


def differences(report: dict, against: str) -> dict:
    """{condition: {policy: summary}} of each other condition less `against`, paired per run."""
    base = report["conditions"][against]
    out: dict[str, dict] = {}
    for name, r in report["conditions"].items():
        if name == against:
            continue
        out[name] = {}
        for p in report["policies"]:
            runs = range(len(next(iter(base[p].values()))["per_run"]))
            per_run = [{m: r[p][m]["per_run"][k] - base[p][m]["per_run"][k] for m in base[p]} for k in runs]
            out[name][p] = summary(per_run)
    return out


def kept_runs(
    path: str, conditions_file: str, conditions: dict, seeds: list[int], here: dict
) -> tuple[dict, dict, dict]:
    """From an earlier report: its runs not among `here` ({label: dirs}) as {label: dirs}, and their
    figures as {(condition, label, run): metrics} and machines; a UsageError if it is not a report of
    the same conditions and episodes."""
    try:
        earlier = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise cli_io.UsageError(f"--keep {path}: cannot read a report: {e}") from None
    same = (
        earlier.get("conditions_file") == conditions_file
        and earlier.get("condition_overrides", conditions) == conditions
        and earlier.get("seeds") == seeds
        and set(conditions) <= set(earlier.get("conditions", {}))
    )
    if not same:
        raise cli_io.UsageError(f"--keep {path}: not a report of {conditions_file} on episodes {seeds[0]}-{seeds[-1]}")
    runs, figures, machines = {}, {}, {}
    for label, dirs in earlier["runs"].items():
        for k, run in enumerate(dirs):
            if run in here.get(label, []):
                continue
            runs.setdefault(label, []).append(run)
            machines[run] = earlier.get("run_machines", {}).get(run, earlier["machine"])
            for name in conditions:
                per = earlier["conditions"][name][label]
                figures[(name, label, run)] = {m: v["per_run"][k] for m, v in per.items()}
    return runs, figures, machines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--run",
        required=True,
        action="append",
        metavar="[LABEL=]DIR",
        help="a training run; repeated: several runs (a label's runs are its seeds; default label: trained)",
    )
    ap.add_argument("--conditions", default=str(ROOT / "configs/conditions/air.yaml"))
    ap.add_argument("--episodes", type=cli_io.positive_int, default=100)
    ap.add_argument("--seed", type=cli_io.nonnegative_int, default=1000, help="first seed (default: the held-out 1000)")
    ap.add_argument("--no-baseline", action="store_true", help="the trained policies only")
    ap.add_argument("--against", metavar="NAME", help="also each other condition less this one, paired per run")
    ap.add_argument("--keep", metavar="REPORT", help="an earlier report (JSON) whose other runs join this one")
    ap.add_argument("--workers", type=cli_io.positive_int, help="processes (default: the CPU count)")
    ap.add_argument("--json", metavar="FILE|-", help="the report as JSON ('-': stdout alone, the table on stderr)")
    ap.add_argument("--markdown", metavar="FILE", help="the table as markdown")
    ap.add_argument("--figure", metavar="PNG", help="the table as bar charts")
    args = ap.parse_args(argv)
    try:
        cli_io.check_json_dest(args.json)
        conditions = read_conditions(args.conditions)
        if args.against is not None and args.against not in conditions:
            raise cli_io.UsageError(
                f"--against {args.against}: not a condition of {args.conditions}: {sorted(conditions)}"
            )
        runs = parse_runs(args.run)
        env_run = next(iter(runs.values()))[0]  # the first --run's
        check_policies_fit(env_run, [run for dirs in runs.values() for run in dirs])
        jobs = [(name, label, run) for name in conditions for label, dirs in runs.items() for run in dirs]
        if not args.no_baseline:
            jobs += [(name, "scripted", env_run) for name in conditions]
        seeds = list(range(args.seed, args.seed + args.episodes))
        kept, results, run_machines = ({}, {}, {})
        if args.keep:
            kept, results, run_machines = kept_runs(args.keep, args.conditions, conditions, seeds, runs)
        # spawned, not forked: torch's threads, started by the checks above, do not survive a fork
        with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            policy = {j: "scripted" if j[1] == "scripted" else "trained" for j in jobs}
            sets = {j: conditions[j[0]] if j[1] != "scripted" else baseline_sets(conditions[j[0]]) for j in jobs}
            futures = {j: pool.submit(mean_metrics, j[2], policy[j], sets[j], seeds, env_run) for j in jobs}
            results.update({j: f.result() for j, f in futures.items()})
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    except (ValueError, ImportError) as e:  # a condition the env rejects: its key and value named
        return cli_io.fail(cli_io.UsageError(f"--conditions {args.conditions}: {' '.join(str(e).split())}"))
    for label, dirs in kept.items():  # a label's runs in the order of their directories' names
        runs[label] = sorted(runs.get(label, []) + dirs)
    here = machine()
    run_machines = {run: run_machines.get(run, here) for dirs in runs.values() for run in dirs}
    policies = list(runs) + ([] if args.no_baseline else ["scripted"])
    report = {
        "runs": runs,
        "env_run": env_run,
        "conditions_file": args.conditions,
        "condition_overrides": conditions,
        "policies": policies,
        "episodes": args.episodes,
        "seeds": seeds,
        "machine": here,
        "run_machines": run_machines,
        "conditions": {
            n: {p: summary([results[(n, p, r)] for r in (runs.get(p) or [env_run])]) for p in policies}
            for n in conditions
        },
    }
    if args.against is not None:
        report["against"], report["differences"] = args.against, differences(report, args.against)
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
