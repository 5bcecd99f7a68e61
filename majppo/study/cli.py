"""``majppo study``: its arguments, the run of a grid (train, evaluate, tabulate, write) and its
exit status (errors: one line on stderr, exit 2; stopped by a signal: 130)."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

from ..cli_io import UsageError, check_json_dest, fail, report_stream, write_json
from .grid import RESULTS, StudyError, check_run_dir, load_grid

DESCRIPTION = "A learning study from one YAML grid: train every row x seed, evaluate, tabulate with CIs."


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("grid")
    ap.add_argument(
        "--out", default="runs/study", help="run directories go to OUT/NAME/ROW/seed_S (NAME: the grid's runs)"
    )
    ap.add_argument("--workers", type=int, default=1, help="rollout workers per run")
    ap.add_argument(
        "--jobs", type=int, default=None, help="runs at once, and bootstraps (default: CPU count // workers)"
    )
    ap.add_argument("--rows", nargs="*", help="only these rows")
    ap.add_argument("--seeds", nargs="*", type=int, help="only these of the grid's seeds")
    ap.add_argument(
        "--no-train",
        action="store_true",
        help="tabulate what is finished (here, or in the last results JSON), train nothing",
    )
    ap.add_argument(
        "--progress",
        action="store_true",
        help="show the training's progress bar on the terminal (with --jobs 1: one run at a time)",
    )
    ap.add_argument(
        "--results",
        default=str(RESULTS),
        help="where NAME.json/.md/_curves.png go (the docs pages' table follows only the default)",
    )
    ap.add_argument("--json", help="also write the results JSON here ('-': stdout alone, the table on stderr)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="majppo study", description=DESCRIPTION)
    add_arguments(ap)
    return run(ap.parse_args(argv))


def chains(rows: list[str], extends: dict) -> list[list[str]]:
    """The rows as groups each run in one job, a row after the row it extends (among `rows`): an
    extension must start from its base's finished run, not train from the start beside it."""

    def base(r: str) -> str | None:
        return extends.get(r) if extends.get(r) in rows else None

    def depth(r: str) -> int:
        return 0 if base(r) is None else 1 + depth(base(r))

    groups: dict[str, list[str]] = {}
    for r in rows:
        root = r
        while base(root) is not None:
            root = base(root)
        groups.setdefault(root, []).append(r)
    return [sorted(g, key=depth) for g in groups.values()]


def run(args) -> int:
    # the running and the figures (numpy, rliable, matplotlib) when a study runs, not when majppo's parser is built
    from concurrent.futures import ThreadPoolExecutor

    from . import report, runner
    from .report import curves, markdown, read_results
    from .summary import Stats, tabulate

    def log(msg: str) -> None:  # one write per line: runs log from several threads
        sys.stderr.write(f"{time.strftime('%H:%M:%S')} {msg}\n")
        sys.stderr.flush()

    try:
        grid = load_grid(args.grid)
        if args.workers < 1 or (args.jobs is not None and args.jobs < 1):
            raise UsageError("--workers and --jobs: must be >= 1")
        if args.progress and args.jobs != 1:
            raise UsageError("--progress: one run at a time, with --jobs 1")
        rows = args.rows or list(grid["rows"])
        for r in rows:
            if r not in grid["rows"]:
                raise StudyError(f"--rows: unknown row {r!r}; rows: {list(grid['rows'])}")
        seeds = args.seeds or grid["seeds"]
        for sd in seeds:
            if sd not in grid["seeds"]:
                raise StudyError(f"--seeds: {sd} is not one of the grid's seeds {grid['seeds']}")
        check_json_dest(args.json)
        runs_dir = Path(args.out) / grid["runs"]
        for r in grid["rows"]:  # every run of the grid is tabulated, not only those trained now
            for s in grid["seeds"]:
                check_run_dir(grid, r, runs_dir / r / f"seed_{s}")
    except (StudyError, UsageError) as e:
        return fail(e)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, runner.stop)
    jobs = args.jobs or max(1, (os.cpu_count() or 1) // args.workers)
    tasks = [(r, s) for s in seeds for r in rows]  # seeds outer: every row gets its first seeds first

    def run_chain(chain: list[str], seed: int) -> dict:  # a row after the row it extends, in one job
        return {
            (r, seed): runner.run_one(
                grid, r, seed, runs_dir / r / f"seed_{seed}", args.workers, not args.no_train, log, args.progress
            )
            for r in chain
        }

    with ThreadPoolExecutor(jobs) as pool:
        futures = [pool.submit(run_chain, c, s) for s in seeds for c in chains(rows, grid["extends"])]
        baseline = (
            runner.scripted_baseline(grid, runs_dir) if grid["baseline"] and not runner.stopping.is_set() else None
        )
        done = {k: v for f in futures for k, v in f.result().items()}
    if runner.stopping.is_set():
        log("stopped by a signal: runs checkpointed; run the study again to continue")
        return 130
    out = Path(args.results)
    earlier = read_results(out / f"{grid['name']}.json")
    # a grid that shares another's runs shares the figures it keeps of them too
    shared = read_results(out / f"{grid['runs']}.json") if grid["runs"] != grid["name"] else None
    stats = Stats(earlier, shared)
    stats.collect()  # a first pass names the bootstraps the tables need, computed side by side
    tabulate(grid, runs_dir, done, baseline, earlier, shared, stats, log=lambda msg: None)
    stats.compute(jobs)
    results = tabulate(grid, runs_dir, done, baseline, earlier, shared, stats, log)
    if results is None:  # nothing here nor kept: the last results stay
        log(f"no finished run of the grid here and none kept from {out / (grid['name'] + '.json')}: nothing written")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(results, indent=1)
    (out / f"{grid['name']}.json").write_text(text)
    table = markdown(results)
    (out / f"{grid['name']}.md").write_text(table + "\n")
    curves(results, out / f"{grid['name']}_curves.png")
    if grid["train_curve"] is not None:
        curves(results, out / f"{grid['name']}_train_curves.png", "train_curve")
    report.growth(results, out / f"{grid['name']}_growth.png")
    if out.resolve() == RESULTS.resolve():  # the docs pages show the committed results, not a probe's
        report.update_docs(grid["name"], table)  # by the module: a test stands in for it
    print(table, file=report_stream(args.json))
    if args.json:
        write_json(results, args.json)
    missing = [  # tabulating alone: the runs started, not every run of the grid
        f"{r} seed {s}"
        for r, s in tasks
        if not done.get((r, s)) and (not args.no_train or (runs_dir / r / f"seed_{s}").exists())
    ]
    if missing:
        log(f"not finished: {', '.join(missing)}; run the study again to continue")
    return 0
