"""A study's figures: per row and episode set the per-seed means, their rliable intervals and the
probabilities of improvement (``Stats``: each bootstrap computed once), joined with those an
earlier results JSON keeps of runs that are not here (``tabulate``)."""

from __future__ import annotations

import functools
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ..machine import machine, machine_name
from ..stats import improvement, interval, iqm
from .grid import CURVES, LOWER_IS_BETTER, ROOT, TRAINING, row_key, same_test
from .runs import curve_of, eval_points, finished, head_of_curve, learning_curves


class Stats:
    """rliable's intervals and probabilities of improvement, each computed once per set of inputs:
    a bootstrap takes seconds and is seeded, so the figures an earlier results JSON holds for the
    same per-seed values (with the same bootstrap settings, ``STATS``) are its, and are taken from
    it. A JSON written before it recorded its settings was computed with these (20,000 reps, seed 0,
    which the study has always used)."""

    def __init__(self, *earlier: dict | None):
        self.intervals: dict[tuple, tuple[float, float, float]] = {}
        self.improvements: dict[tuple, tuple[float, float, float]] = {}
        self.pending: dict[str, set] | None = None  # while collecting: the figures asked for, not known
        for e in earlier:
            if e and e.get("stats", STATS) == STATS:
                self._take(e)

    def _take(self, earlier: dict) -> None:
        summaries = [s for row in earlier.get("rows", {}).values() for s in row.values() if isinstance(s, dict)]
        for v in (v for s in summaries for v in s.values() if isinstance(v, dict)):
            if {"per_seed", "mean", "ci95"} <= v.keys():
                self.intervals[tuple(v["per_seed"])] = (v["mean"], *v["ci95"])
        for part, pairs in earlier.get("comparisons", {}).items():
            for name, cols in pairs.items():
                x, _, y = name.partition(" > ")
                for m, c in cols.items():
                    rx, ry = (column(earlier["rows"].get(r, {}), part, m).get(m, {}) for r in (x, y))
                    if "per_seed" in rx and "per_seed" in ry:
                        self.improvements[self._pair(m, rx["per_seed"], ry["per_seed"])] = (c["p"], *c["ci95"])

    @staticmethod
    def _pair(m: str, x: list, y: list) -> tuple:
        sign = -1.0 if m in LOWER_IS_BETTER else 1.0
        return tuple(sign * v for v in x), tuple(sign * v for v in y)

    def interval(self, values: list[float]) -> tuple[float, float, float]:
        return self._get("intervals", tuple(values))

    def improvement(self, m: str, x: list[float], y: list[float]) -> tuple[float, float, float]:
        """P(a run of x beats one of y) on metric m, lower being better where it is."""
        return self._get("improvements", self._pair(m, x, y))

    def _get(self, kind: str, key: tuple) -> tuple[float, float, float]:
        known = getattr(self, kind)
        if key not in known:
            if self.pending is not None:  # a first pass: ask for it, answer nothing yet
                self.pending[kind].add(key)
                return (np.nan,) * 3
            known[key] = self._compute(kind, [key], map)[0]
        return known[key]

    @staticmethod
    def _compute(kind: str, keys: list[tuple], map_) -> list:
        if kind == "intervals":
            return list(map_(functools.partial(interval, **STATS), map(np.array, keys)))
        x, y = zip(*keys, strict=True)
        return list(map_(functools.partial(improvement, **STATS), map(np.array, x), map(np.array, y)))

    def collect(self) -> None:
        """From now on record the figures asked for instead of computing them, for ``compute``."""
        self.pending = {"intervals": set(), "improvements": set()}

    def compute(self, jobs: int) -> None:
        """The recorded figures, in ``jobs`` processes: each bootstrap is seeded, so the process it
        runs in does not change it."""
        pending, self.pending = self.pending or {}, None
        if sum(map(len, pending.values())) < 2 or jobs < 2:
            for kind, keys in pending.items():
                for key in keys:
                    self._get(kind, key)
            return
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            for kind, keys in ((k, sorted(v)) for k, v in pending.items() if v):
                getattr(self, kind).update(zip(keys, self._compute(kind, keys, pool.map), strict=True))


STATS = {"reps": 20000, "seed": 0}  # the bootstrap's settings, recorded in the results JSON


def comparisons(results: dict, part: str = "test", stats: Stats | None = None) -> dict:
    """Per compare pair [x, y] and table column: the probability that a run of x beats one of y."""
    stats = stats or Stats()
    out = {}
    for x, y in results["grid"]["compare"]:
        if x not in results["rows"] or y not in results["rows"]:
            continue
        cols = {}
        for m in results["grid"]["table"]:
            rx, ry = column(results["rows"][x], part, m), column(results["rows"][y], part, m)
            if "mean" in rx.get(m, {}) and "mean" in ry.get(m, {}):
                p, lo, hi = stats.improvement(m, rx[m]["per_seed"], ry[m]["per_seed"])
                cols[m] = {"p": p, "ci95": [lo, hi]}
        out[f"{x} > {y}"] = cols
    return out


def gaps(results: dict, shared: dict, part: str = "test", stats: Stats | None = None) -> dict:
    """Per row both results hold and table column: the per-seed differences of the same runs'
    figures judged in this grid's env less those judged in the env of the grid whose runs it shares
    (``shared``), over the seeds both hold, with their mean and 95 % CI (the sim-to-sim gap)."""
    stats = stats or Stats()
    out = {}
    for r, row in results["rows"].items():
        there = shared.get("rows", {}).get(r, {}).get(part, {})
        here = row.get(part, {})
        seeds = sorted(set(here.get("seeds", [])) & set(there.get("seeds", [])))
        cols = {}
        for m in results["grid"]["table"]:
            if m in TRAINING or "per_seed" not in here.get(m, {}) or "per_seed" not in there.get(m, {}):
                continue
            a, b = _by_seed(here, m), _by_seed(there, m)
            diff = [a[s] - b[s] for s in seeds]
            mean, lo, hi = stats.interval(diff)
            cols[m] = {"per_seed": diff, "mean": mean, "ci95": [lo, hi]}
        if seeds and cols:
            out[r] = {"seeds": seeds, **cols}
    return out


def summarize(runs: dict[int, dict], part: str, stats: Stats | None = None) -> dict:
    """Per metric the evaluation reports (per-agent returns aside): the per-seed means, their mean
    and 95 % CI; the IQM of the episode returns."""
    stats = stats or Stats()
    out = {}
    seeds = sorted(runs)
    names = [m for m in runs[seeds[0]][part] if not m.startswith("return_")]
    for m in names:
        per_seed = [float(np.mean(runs[s][part][m])) for s in seeds if m in runs[s][part]]
        if len(per_seed) < len(seeds):
            continue
        mean, lo, hi = stats.interval(per_seed)
        out[m] = {"per_seed": per_seed, "mean": mean, "ci95": [lo, hi]}
    out["return_iqm"] = iqm([runs[s][part]["return"] for s in seeds])
    out["seeds"] = seeds
    return out


def _by_seed(summary: dict, m: str) -> dict:
    return dict(zip(summary["seeds"], summary[m]["per_seed"], strict=True))


def merge_summaries(kept: dict, fresh: dict, stats: Stats) -> dict:
    """One episode set's summary of the seeds of both (`fresh`'s figures where both have a seed):
    the per-seed means and their interval; the IQM of the episodes is left out, since the summary
    does not hold the earlier seeds' episodes."""
    if set(kept.get("seeds", [])) <= set(fresh["seeds"]):  # nothing earlier to add (or of other episodes)
        return fresh
    seeds = sorted(set(kept["seeds"]) | set(fresh["seeds"]))
    out = {}
    for m in fresh:
        if isinstance(fresh[m], dict) and isinstance(kept.get(m), dict):
            values = {**_by_seed(kept, m), **_by_seed(fresh, m)}
            per_seed = [values[s] for s in seeds]
            mean, lo, hi = stats.interval(per_seed)
            out[m] = {"per_seed": per_seed, "mean": mean, "ci95": [lo, hi]}
    out["seeds"] = seeds
    return out


def merge_rows(kept: dict, fresh: dict, stats: Stats) -> dict:
    """A row of the runs here (`fresh`) joined with the figures an earlier results JSON holds for
    other seeds of the same runs (`kept`): a study's seeds need not be trained on one machine or in
    one session to be tabulated together. Where both have a seed, the run here counts. Each seed's
    machine is kept (``seed_machines``)."""
    old, new = kept["test"]["seeds"], fresh["test"]["seeds"]
    seeds = sorted(set(old) | set(new))
    row = {part: merge_summaries(kept[part], fresh[part], stats) for part in ("validation", "test")}

    def per_seed(name: str, a: dict, b: dict) -> list:
        values = {**dict(zip(old, a.get(name, [None] * len(old)), strict=True)), **dict(zip(new, b[name], strict=True))}
        return [values[s] for s in seeds]

    row["wall_time"], row["env_steps"] = (per_seed(n, kept, fresh) for n in ("wall_time", "env_steps"))
    row["training"] = {}
    for m, f in fresh["training"].items():
        values = per_seed("per_seed", kept.get("training", {}).get(m, {}), f)
        row["training"][m] = {"per_seed": [np.nan if v is None else v for v in values]}
        if np.isfinite(row["training"][m]["per_seed"]).all():
            mean, lo, hi = stats.interval(row["training"][m]["per_seed"])
            row["training"][m].update(mean=mean, ci95=[lo, hi])
    machines = {**kept.get("seed_machines", dict.fromkeys(map(str, old), kept["machine"]))}
    machines.update(dict.fromkeys(map(str, new), fresh["machine"]))
    row["key"], row["machine"], row["seed_machines"] = fresh["key"], fresh["machine"], machines
    for name in CURVES:
        a, b = kept.get(name), fresh.get(name)
        whole = a and b and len(a["y"]) == len(old) and len(b["y"]) == len(new)  # a curve for each seed
        if whole and a["of"] == b["of"] and len(a["x"]) == len(b["x"]):  # ... at the same points
            curves = {**dict(zip(old, a["y"], strict=True)), **dict(zip(new, b["y"], strict=True))}
            x = (np.array(a["x"]) * len(set(old) - set(new)) + np.array(b["x"]) * len(new)) / len(seeds)
            row[name] = {"of": b["of"], "x": x.tolist(), "y": [curves[s] for s in seeds]}
        elif a or b:  # the curves of the more seeds (the figure says how many)
            row[name] = max((c for c in (a, b) if c), key=lambda c: len(c["y"]))
    return row


def summarize_training(runs: dict[int, dict], stats: Stats | None = None) -> dict:
    """Per training figure: the per-seed values and, when every seed has one (a run that never
    succeeded has none), their mean and 95 % CI."""
    stats = stats or Stats()
    out = {}
    for m in TRAINING:
        per_seed = [runs[s].get("training", {}).get(m, float("nan")) for s in sorted(runs)]
        out[m] = {"per_seed": per_seed}
        if np.isfinite(per_seed).all():
            mean, lo, hi = stats.interval(per_seed)
            out[m].update(mean=mean, ci95=[lo, hi])
    return out


def column(row: dict, part: str, m: str) -> dict:
    """A row's summary that holds column m: the training figures' or the evaluation's on `part`."""
    return row.get("training", {}) if m in TRAINING else row.get(part, {})


def earlier_row(earlier: dict | None, grid: dict, key: str, seeds: set[int]) -> dict | None:
    """The figures an earlier results JSON holds for the runs of `key`, under whichever row name,
    when they cover seeds that the runs here (`seeds`) do not: a row's runs need not be on the machine
    that tabulates it (a fresh clone, another machine) for its figures to stay in the table. Only the
    figures of the grid's episodes count: none if the held-out set changed, and an empty validation
    part if the validation set did."""
    if not same_test(earlier, grid):
        return None
    for row in earlier.get("rows", {}).values():
        if row.get("key") == key and not set(row["test"]["seeds"]) <= seeds:
            return row if earlier["grid"]["validation"] == grid["validation"] else {**row, "validation": {}}
    return None


def other_baselines(earlier: dict | None, grid: dict, here: dict) -> dict:
    """The baseline rows of an earlier results JSON whose held-out figures are not those flown here,
    each as ``scripted (MACHINE)``: the baseline's episodes are the same to the last bit on some
    machines and not on others (LAPACK's kernels are picked per CPU), and the rows trained on a
    machine are compared with its baseline."""
    if not same_test(earlier, grid):
        return {}
    out = {}
    for name, row in earlier.get("rows", {}).items():
        if name.startswith("scripted") and row["test"] != here["test"]:
            label = f"scripted ({machine_name(row.get('machine', earlier['machine']))})"
            if label != f"scripted ({machine_name(here['machine'])})":
                row = {**row, "machine": row.get("machine", earlier["machine"])}
                out[label] = row if earlier["grid"]["validation"] == grid["validation"] else {**row, "validation": {}}
    return out


def tabulate(
    grid: dict, runs_dir: Path, done: dict, baseline: dict | None, earlier, shared, stats: Stats, log
) -> dict | None:
    """The results of a grid: every finished run of it (``done``: those of this invocation), joined
    with the figures the earlier results JSON (``earlier``) and that of the grid whose runs it shares
    (``shared``) keep of the others; None if there is nothing but the baseline."""
    results = {"grid": grid, "machine": machine(), "stats": STATS, "rows": {}}
    for r in grid["rows"]:
        # every finished run of the grid, whichever invocation trained it
        runs = {s: done.get((r, s)) or finished(runs_dir / r / f"seed_{s}", grid) for s in grid["seeds"]}
        runs = {s: v for s, v in runs.items() if v}
        if not runs and not (earlier or shared):
            continue
        key = row_key(grid, grid["rows"][r])
        found = [(src, earlier_row(src, grid, key, set(runs))) for src in (earlier, shared)]
        kept = max(  # the earlier results that hold the most of the grid's seeds of these runs, its own first
            (
                {"machine": src["machine"], **k}
                for src, k in found
                if k and set(k["test"]["seeds"]) <= set(grid["seeds"])
            ),
            key=lambda k: len(k["test"]["seeds"]),
            default=None,
        )
        if not runs:
            if kept is not None:
                log(f"{r}: the earlier results' figures ({len(kept['test']['seeds'])} seeds, no runs here)")
                results["rows"][r] = kept
            continue
        row = {part: summarize(runs, part, stats) for part in ("validation", "test")}
        row["wall_time"] = [runs[s]["wall_time"] for s in sorted(runs)]
        row["env_steps"] = [runs[s]["env_steps"] for s in sorted(runs)]
        row["training"] = summarize_training(runs, stats)
        row["key"], row["machine"] = key, results["machine"]
        for name, source in CURVES.items():
            if (c := grid[name]) is not None:
                window = c.get("window", 1)
                for x, y in learning_curves(
                    [r], runs_dir, c["y"], c["x"], grid["seeds"], source, window, grid
                ).values():
                    row[name] = {"of": curve_of(c), "x": x.tolist(), "y": y.tolist()}
        if kept is not None:
            row = merge_rows(kept, row, stats)
            log(f"{r}: seeds {row['test']['seeds']}, of which {sorted(runs)} from the runs here")
        results["rows"][r] = row
    from ..config import load_config

    for ext, base in grid["extends"].items():  # a base row's runs are the start of its extension's
        b, e = results["rows"].get(base), results["rows"].get(ext)
        for name in CURVES:
            if b and e and len(e.get(name, {}).get("y", [])) > len(b.get(name, {}).get("y", [])):
                # ... and so are their curves: the extension's may hold those of seeds whose base runs are gone
                cfg = load_config(ROOT / grid["config"], grid["rows"][base])
                points = eval_points(cfg) if name == "curve" else cfg.train.iterations // grid[name]["window"]
                b[name] = head_of_curve(e[name], points)
    if baseline is not None:
        results["rows"]["scripted"] = {part: summarize({0: baseline}, part, stats) for part in ("validation", "test")}
        results["rows"]["scripted"]["machine"] = results["machine"]
        for src in (shared, earlier):
            results["rows"].update(other_baselines(src, grid, results["rows"]["scripted"]))
    if all(r.startswith("scripted") for r in results["rows"]):  # nothing here nor kept
        return None
    results["comparisons"] = {part: comparisons(results, part, stats) for part in ("validation", "test")}
    if grid.get("gap") and shared:
        there = shared["grid"].get("evaluate", {}).get("name") or "training env"
        results["gap"] = {"of": [grid["evaluate"]["name"] or "training env", there]}
        results["gap"].update({part: gaps(results, shared, part, stats) for part in ("validation", "test")})
    return results
