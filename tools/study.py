#!/usr/bin/env python
"""A learning study from one YAML grid: train every row x seed, evaluate, tabulate with CIs.

    python tools/study.py configs/study/mission.yaml [--out runs/study] [--jobs J] [--workers W]
                          [--rows ROW ...] [--seeds S ...] [--no-train] [--progress] [--json -]

The grid (``configs/study/*.yaml``) names a training config, the seeds, the evaluation episodes and
the rows, each a list of ``--set`` overrides of that config:

    name: mission
    config: configs/train/mission.yaml
    seeds: [1, 2, 3, 4, 5]
    validation: {seed: 5000, episodes: 50}   # for choosing settings
    test: {seed: 1000, episodes: 100}        # held out: reported, never tuned on
    baseline: true                           # the scripted baseline on the same episodes
    rows:
      mission: []
      lstm: [model.arch=lstm]
    table: [return, E_d, success]            # optional: the columns (default the formation metrics;
                                             # also the training figures, TRAINING)
    compare: [[mission, lstm]]               # optional: probability of improvement of each pair
    curve: {y: return, x: env_steps}         # optional: an eval.csv column against env_steps or episodes
    train_curve: {y: return, x: env_steps, window: 20}  # optional: a metrics.csv column (the training
                                             # episodes'), its means over blocks of `window` iterations
    runs: mission                            # optional: the run directory OUT/RUNS/ (default NAME), to
                                             # share the runs of another grid's rows of the same name
                                             # (and the figures RUNS.json keeps of them)
    evaluate: {name: jsbsim, set: [env.backend=jsbsim]}  # optional: the runs (and the baseline)
                                             # judged in the env these env overrides make, their
                                             # evaluations kept as PART-NAME.json beside the others
    extends: {mission: mission_400}          # optional: a row's runs start from the finished runs of a
                                             # row that differs from it only in fewer train.iterations
                                             # (and a ppo.lr_decay that starts after them); their
                                             # curves begin as the base's (kept when its runs are gone)

It outlives a session: a run whose evaluation is written is skipped (an evaluation on other
episodes than the grid's, written before its set changed, is made again), a run with a checkpoint is
resumed from it (``majppo train --resume``), so the study can be killed and started again at any
point. An ``extends`` row's run starts as a copy of its base row's finished run of the same seed,
resumed from its last checkpoint: resume is exact, so it is the run trained from the start (tested),
for the cost of the extra iterations. Runs live in their own process groups: SIGINT or SIGTERM to
the study (or the study's death, on Linux) sends each running ``majppo train`` one SIGTERM, on
which it checkpoints and stops. Runs fill the machine: ``--jobs`` runs at once (default: CPU
count // ``--workers``), each with ``--workers`` rollout workers (default 1).

Outputs, in ``docs/results/`` (small, committed): ``NAME.json`` (per run and per row: every metric
on both episode sets, mean and 95 % stratified-bootstrap CI over seeds from rliable, the IQM of the
return, the probability of improvement of each ``compare`` pair per column, wall times and the
machine), ``NAME.md`` (the test tables), ``NAME_curves.png`` (evaluation
return against env steps, mean and range over seeds) and, if the grid names a ``train_curve``,
``NAME_train_curves.png`` (the training episodes' figure); the block between
``<!-- study:NAME -->`` and ``<!-- /study:NAME -->`` of the docs page that holds it (``docs/*.md``)
is replaced by the table (only when the results go there: ``--results`` elsewhere, for a probe,
leaves the pages alone). The README holds no study table and is never written. A bootstrap takes
seconds: the figures of per-seed values the last ``NAME.json`` holds are taken from it (``Stats``),
and the others are computed ``--jobs`` at once.
A run is its resolved config and scenario (``study.key``), however a value reached it: from the
scenario file or an override. The JSON keeps a digest of it per row (``row_key``) and the row's
learning curves, so a row whose runs are not on the machine that tabulates (a fresh clone) keeps
the figures the last ``NAME.json`` holds for the same configuration and held-out episodes, under
whichever row name (``earlier_row``), and a row with runs of some of its seeds here joins them
with the figures the JSON holds for its other seeds, each seed's machine named (``merge_rows``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import fcntl
import functools
import hashlib
import json
import multiprocessing
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from majppo.cli_io import UsageError, check_json_dest, fail, report_stream, write_json
from majppo.machine import machine, machine_name
from majppo.process import set_parent_death_signal
from majppo.stats import improvement, interval, iqm

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs/results"  # the committed results, which the docs pages' tables show
DOCS = ROOT / "docs"  # the pages whose study blocks the tables replace (docs/*.md; never the README)
TABLE = ("return", "E_d", "E_h", "E_v", "collision", "success")  # the formation columns, unless the grid names its own
CURVE_X = ("env_steps", "episodes")  # episodes: training episodes, the budget of episodes of one length
# per-run figures of the training episodes (metrics.csv), not evaluations: the paper's Figure 4 plots
# the training return, which its claim 1 calls higher and more stable for MAJPPO
TRAINING = ("episodes_to_success", "train_return", "train_return_drop")
TRAIN_WINDOW = 20  # iterations a training return is averaged over for train_return_drop
# a row's learning curves, by the grid key that defines each: the run's file each is read from
CURVES = {"curve": "eval.csv", "train_curve": "metrics.csv"}
LOWER_IS_BETTER = (
    "episodes_to_success",
    "train_return_drop",
    "E_d",
    "E_h",
    "E_v",
    "collision",
    "obstacle_contact",
    "crash",
    "final_distance",
    "min_distance",
)


class StudyError(ValueError):
    pass


def load_grid(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise StudyError(f"study grid not found: {path}")
    g = yaml.safe_load(path.read_text()) or {}
    known = {"name", "config", "seeds", "validation", "test", "baseline", "rows", "table", "compare", *CURVES}
    known |= {"runs", "extends", "evaluate"}
    unknown = sorted(set(g) - known)
    if unknown:
        raise StudyError(f"{path}: unknown key {unknown[0]!r}; known keys: {sorted(known)}")
    for key in ("name", "config", "seeds", "rows"):
        if key not in g:
            raise StudyError(f"{path}: missing key {key!r}")
    if not isinstance(g["rows"], dict) or not g["rows"]:
        raise StudyError(f"{path}: rows must be a mapping of row name to a list of overrides")
    for row, sets in g["rows"].items():
        if not isinstance(sets, list) or not all(isinstance(s, str) and "=" in s for s in sets):
            raise StudyError(f"{path}: rows.{row} must be a list of 'section.key=value' overrides")
    if not (isinstance(g["seeds"], list) and g["seeds"] and all(isinstance(s, int) and s >= 0 for s in g["seeds"])):
        raise StudyError(f"{path}: seeds must be a non-empty list of integers >= 0")
    g.setdefault("validation", {"seed": 5000, "episodes": 50})
    g.setdefault("test", {"seed": 1000, "episodes": 100})
    g.setdefault("baseline", True)
    g.setdefault("table", list(TABLE))
    g.setdefault("compare", [])
    g.setdefault("runs", g["name"])
    if not (isinstance(g["runs"], str) and g["runs"] and "/" not in g["runs"] and g["runs"] not in (".", "..")):
        raise StudyError(f"{path}: runs must be a directory name, got {g['runs']!r}")
    g["curve"] = {"y": "return", "x": "env_steps", **(g.get("curve") or {})}
    if set(g["curve"]) != {"x", "y"} or g["curve"]["x"] not in CURVE_X or not isinstance(g["curve"]["y"], str):
        raise StudyError(f"{path}: curve must be {{y: EVAL_COLUMN, x: {' | '.join(CURVE_X)}}}")
    if (t := g.get("train_curve")) is not None:
        if isinstance(t, dict):
            t = g["train_curve"] = {"y": "return", "x": "env_steps", "window": TRAIN_WINDOW, **t}
        if not (
            isinstance(t, dict)
            and set(t) == {"x", "y", "window"}
            and t["x"] in CURVE_X
            and isinstance(t["y"], str)
            and isinstance(t["window"], int)
            and t["window"] >= 1
        ):
            raise StudyError(
                f"{path}: train_curve must be {{y: METRICS_COLUMN, x: {' | '.join(CURVE_X)}, window: ITERATIONS >= 1}}"
            )
    g.setdefault("train_curve", None)
    if not (isinstance(g["table"], list) and g["table"] and all(isinstance(c, str) for c in g["table"])):
        raise StudyError(f"{path}: table must be a non-empty list of metric names")
    for pair in g["compare"]:
        if not (isinstance(pair, list) and len(pair) == 2 and all(r in g["rows"] or r == "scripted" for r in pair)):
            raise StudyError(f"{path}: compare must be a list of [row, row] pairs of the grid's rows, got {pair!r}")
    g["evaluate"] = {"name": "", "set": [], **(g.get("evaluate") or {})}
    ev = g["evaluate"]
    if not (
        set(ev) == {"name", "set"}
        and isinstance(ev["name"], str)
        and re.fullmatch(r"[A-Za-z0-9_]*", ev["name"])
        and isinstance(ev["set"], list)
        and all(isinstance(s, str) and s.startswith("env.") and "=" in s for s in ev["set"])
        and bool(ev["name"]) == bool(ev["set"])
    ):
        raise StudyError(f"{path}: evaluate must be {{name: WORD, set: [env.KEY=VALUE, ...]}}")
    g.setdefault("extends", {})
    if not isinstance(g["extends"], dict):
        raise StudyError(f"{path}: extends must be a mapping of row to the row it continues")
    for row, base in g["extends"].items():
        if row not in g["rows"] or base not in g["rows"] or row == base:
            raise StudyError(f"{path}: extends.{row}: expected two different rows of the grid, got {row!r}: {base!r}")
    for key in ("validation", "test"):
        ep = g[key]
        if not (isinstance(ep, dict) and set(ep) == {"seed", "episodes"} and ep["episodes"] >= 1):
            raise StudyError(f"{path}: {key} must be {{seed: S, episodes: E >= 1}}")
    from majppo.config import load_config  # every row must be a valid config before anything runs

    for row, sets in g["rows"].items():
        try:
            load_config(ROOT / g["config"] if not Path(g["config"]).is_absolute() else g["config"], sets)
        except (ValueError, OSError) as e:
            raise StudyError(f"rows.{row}: {e}") from None
    for row, base in g["extends"].items():
        why = _not_an_extension(g, row, base)
        if why:
            raise StudyError(f"{path}: extends.{row}: {why}")
    return g


def _not_an_extension(grid: dict, row: str, base: str) -> str | None:
    """Why the runs of `row` cannot continue those of `base` (None: they can)."""
    from majppo.algos import lr_scale
    from majppo.config import config_from_dict

    specs = [_resolved(json.loads(run_key(grid, grid["rows"][r]))) for r in (base, row)]  # copies: cached
    cfgs = [config_from_dict(sp["config"]) for sp in specs]
    for sp in specs:
        sp["config"]["train"].pop("iterations")
        sp["config"]["ppo"].pop("lr_decay")
    if specs[0] != specs[1]:
        return f"differs from {base} in more than train.iterations and ppo.lr_decay"
    done, more = (c.train.iterations for c in cfgs)
    if more <= done:
        return f"must train longer than {base} ({more} <= {done} iterations)"
    if any(lr_scale(cfgs[0], it) != lr_scale(cfgs[1], it) for it in range(1, done + 1)):
        return f"its learning rate differs from {base}'s within {base}'s {done} iterations (ppo.lr_decay)"
    return None


# ----------------------------------------------------------------------------- running

_children: set[subprocess.Popen] = set()
_children_lock = threading.Lock()
_stopping = threading.Event()


def _term_with_parent() -> None:
    """In the child, before exec: SIGTERM when the study dies (Linux), so a run is never orphaned."""
    set_parent_death_signal(signal.SIGTERM)


def _call(cmd: list[str], **kw) -> int:
    if _stopping.is_set():
        return 130
    p = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, preexec_fn=_term_with_parent, **kw)
    with _children_lock:
        _children.add(p)
    try:
        return p.wait()
    finally:
        with _children_lock:
            _children.discard(p)


def _stop(signum, frame) -> None:
    _stopping.set()
    with _children_lock:
        for p in _children:
            p.send_signal(signal.SIGTERM)


def _majppo() -> list[str]:
    return [sys.executable, "-m", "majppo.cli"]


def run_one(
    grid: dict, row: str, seed: int, run_dir: Path, workers: int, train: bool, log, progress: bool = False
) -> dict | None:
    """Train (or resume) one run, then evaluate it on both episode sets; skip what is done. A run
    another study is working on (its lock is held) is left to it. Without `train`, a run never
    started is left alone (no directory made)."""
    if (not train and not run_dir.exists()) or _stopping.is_set():  # stopped: start nothing more
        return None
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / "study.lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            log(f"{row} seed {seed}: another study is running it; skipped here")
            return None
        try:
            return _run_locked(grid, row, seed, run_dir, workers, train, log, progress)
        except Exception as e:  # one run's failure is said now, not when every other run has ended
            log(f"{row} seed {seed}: failed: {type(e).__name__}: {e}")
            return None


def run_key(grid: dict, sets: list[str]) -> str:
    """What a run of the grid is, as the text of its study.key: its resolved training config
    (workers aside: they do not change the results) and, for the envs of jsbsim_env, the resolved
    scenario, so that a run trained before the config or the scenario file changed is never taken
    for one of the new grid (``same_run``)."""
    return json.dumps(_run_spec(str(ROOT / grid["config"]), tuple(sets)), sort_keys=True, indent=1, default=str)


@functools.cache  # one env built per row and process, not per row and seed
def _run_spec(config_path: str, sets: tuple[str, ...]) -> dict:
    from majppo.config import load_config
    from majppo.rollout import EnvFactory

    config = load_config(config_path, list(sets))
    cfg = config.to_dict()
    cfg["train"].pop("workers", None)
    what = {"config": cfg}
    if cfg["env"]["factory"].startswith("jsbsim_env:"):  # the scenario file's contents count too
        env = EnvFactory.from_config(config.env)()
        what["scenario"] = dataclasses.asdict(env.scenario)
        env.close()
    return json.loads(json.dumps(what, default=str))


@functools.cache
def _defaults() -> dict:
    from jsbsim_env.task.scenario import Scenario
    from majppo.config import Config

    return json.loads(
        json.dumps({"config": Config().to_dict(), "scenario": dataclasses.asdict(Scenario())}, default=str)
    )


def _resolved(spec: dict) -> dict:
    """A run's spec without the env's overrides where its resolved scenario is in it: they are in
    the scenario, and whether a value came from the scenario file or an override is no difference."""
    if "scenario" not in spec:
        return spec
    config = {**spec["config"], "env": {k: v for k, v in spec["config"]["env"].items() if k != "overrides"}}
    return {**spec, "config": config}


def row_key(grid: dict, sets: list[str]) -> str:
    """A digest of the runs a row with overrides `sets` makes: their resolved spec without the values
    equal to the code's defaults, so that a key the code added since (at its default, what the code
    did before it) leaves it unchanged. The results JSON keeps it per row (``earlier_row``)."""
    spec = _non_default(_resolved(json.loads(run_key(grid, sets))), _defaults())
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


def _non_default(spec, default):
    """`spec` without the keys the code has whose value is their default: two specs are the same run
    if these agree, so a key added to the code since a spec was written, at its default (the option a
    new key introduces defaults to what the code did before it), changes nothing, and a key the code
    no longer has still counts."""
    if not isinstance(spec, dict):
        return spec
    default = default if isinstance(default, dict) else {}
    return {k: _non_default(v, default.get(k)) for k, v in spec.items() if k not in default or v != default[k]}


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


def same_test(earlier: dict | None, grid: dict) -> bool:
    """Whether an earlier results JSON judged its runs on the grid's held-out episodes, in its env."""
    unchanged = {"name": "", "set": []}  # what a JSON written before the grids' evaluate key judged in
    return bool(earlier) and (earlier["grid"]["test"], earlier["grid"].get("evaluate", unchanged)) == (
        grid["test"],
        grid.get("evaluate", unchanged),
    )


def same_run(key_path: Path, grid: dict, sets: list[str]) -> bool:
    """Whether the study.key at `key_path` describes a run of the grid's row with overrides `sets`."""
    text, now = key_path.read_text().strip(), json.loads(run_key(grid, sets))
    if len(text) == 64 and not text.strip("0123456789abcdef"):  # the digest earlier versions wrote
        return text == hashlib.sha256(json.dumps(now, sort_keys=True).encode()).hexdigest()
    try:
        stored = json.loads(text)
    except ValueError:
        return False  # not a key this study wrote
    return _non_default(_resolved(stored), _defaults()) == _non_default(_resolved(now), _defaults())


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


def check_run_dir(grid: dict, row: str, run_dir: Path) -> None:
    """A StudyError if `run_dir` holds a run of another configuration than the grid's row."""
    key = run_dir / "study.key"
    if key.exists():
        if not same_run(key, grid, grid["rows"][row]):
            raise StudyError(
                f"{run_dir}: holds a run of another configuration (the grid, its training config or its "
                "scenario changed since): move it away or use another --out"
            )
    elif (run_dir / "checkpoints").exists() or (run_dir / "test.json").exists():
        raise StudyError(
            f"{run_dir}: holds a run this study did not start (no study.key): move it away or use another --out"
        )


def _run_locked(grid, row, seed, run_dir, workers, train, log, progress=False):
    from majppo.checkpoint import latest_checkpoint, load_checkpoint
    from majppo.config import load_config

    sets = grid["rows"][row]
    cfg = load_config(ROOT / grid["config"], sets)
    (run_dir / "study.key").write_text(run_key(grid, sets) + "\n")  # checked before the study began
    if row in grid["extends"] and latest_checkpoint(run_dir) is None and train:
        _continue_base(grid, row, seed, run_dir, log)
    ckpt = latest_checkpoint(run_dir)
    done = ckpt is not None and load_checkpoint(ckpt)["iteration"] >= cfg.train.iterations
    if not done:
        if not train:
            return None
        cmd = _majppo() + [
            "train",
            "--config",
            str(ROOT / grid["config"]),
            "--out",
            str(run_dir),
            "--seed",
            str(seed),
            "--workers",
            str(workers),
        ]
        cmd += [] if progress else ["--no-progress"]
        cmd += [a for s in sets for a in ("--set", s)]
        # the row's budget, however it reached it: a resumed run reads its own config.yaml, which an
        # extends row's run copied from its base (whose train.iterations are fewer)
        cmd += ["--set", f"train.iterations={cfg.train.iterations}"]
        if ckpt is not None:
            cmd.append("--resume")
        log(f"{row} seed {seed}: {'resuming' if ckpt is not None else 'training'} in {run_dir}")
        with open(run_dir / "study.log", "a") as out:
            rc = _call(cmd, stdout=out, stderr=None if progress else subprocess.STDOUT)  # the bar: on stderr
        if rc != 0:
            where = "its error above" if progress else run_dir / "study.log"  # --progress: stderr on the terminal
            log(f"{row} seed {seed}: training exited {rc} (see {where}); run the study again to resume")
            return None
    for part in ("validation", "test"):
        path = run_dir / eval_file(grid, part)
        if not evaluated(path, grid[part]):
            ep = grid[part]
            tmp = path.with_suffix(".json.tmp")
            cmd = _majppo() + [
                "eval",
                "--run",
                str(run_dir),
                "--episodes",
                str(ep["episodes"]),
                "--seed",
                str(ep["seed"]),
                "--json",
                str(tmp),
            ]
            cmd += [a for s in grid["evaluate"]["set"] for a in ("--set", s)]
            rc = _call(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            if rc != 0 or not tmp.exists():
                log(f"{row} seed {seed}: evaluation on {part} failed (exit {rc})")
                return None
            os.replace(tmp, path)  # a half-written evaluation never counts as done
    return finished(run_dir, grid)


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


def _continue_base(grid: dict, row: str, seed: int, run_dir: Path, log) -> None:
    """Copy the base row's run of this seed into run_dir to be resumed, if that run has finished
    training (else run_dir trains from the start). The checkpoints come last, renamed into place: a
    copy cut short leaves no checkpoint, and is made again."""
    from majppo.checkpoint import latest_checkpoint, load_checkpoint
    from majppo.config import load_config

    base = grid["extends"][row]
    src = run_dir.parents[1] / base / run_dir.name
    ckpt = latest_checkpoint(src)
    done_at = load_config(ROOT / grid["config"], grid["rows"][base]).train.iterations
    if ckpt is None or load_checkpoint(ckpt)["iteration"] < done_at:
        return
    shutil.copytree(src / "tb", run_dir / "tb", dirs_exist_ok=True)
    for name in ("metrics.csv", "eval.csv", "config.yaml"):
        if (src / name).exists():  # eval.csv: only a config with train.eval_episodes writes it
            shutil.copy2(src / name, run_dir / name)
    tmp = run_dir / "checkpoints.copy"
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src / "checkpoints", tmp)
    shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    os.replace(tmp, run_dir / "checkpoints")
    log(f"{row} seed {seed}: continues {base}'s run from its iteration {done_at}")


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
    from majppo.trainer import load_run_config

    per_iteration = load_run_config(run_dir).train.episodes_per_iteration
    for r in rows:
        if float(r.get("success") or 0.0) > 0.0:
            return float(int(r["iteration"]) * per_iteration)
    return float("nan")


def scripted_baseline(grid: dict, out: Path) -> dict:
    """The scripted baseline on the study's episodes, in the study's reward (cached in out/)."""
    from jsbsim_env import FormationEnv
    from jsbsim_env.baselines.policies import ScriptedPolicy
    from majppo.config import load_config
    from majppo.evaluate import evaluate

    sets = grid["evaluate"]["set"]  # the env its runs are judged in
    cfg = load_config(ROOT / grid["config"], sets)
    here = out / ("scripted-" + grid["evaluate"]["name"] if sets else "scripted")
    result = {}
    key_path = here / "study.key"
    if not key_path.exists() or not same_run(key_path, grid, sets):  # evaluated on another scenario
        for part in ("validation", "test"):
            (here / f"{part}.json").unlink(missing_ok=True)
    for part in ("validation", "test"):
        path = here / f"{part}.json"
        if not evaluated(path, grid[part]):  # not yet, or on other episodes than the grid's

            def make():  # same scenario and reward, with the sensor and actions the baseline flies
                return FormationEnv(
                    cfg.env.scenario,
                    backend=cfg.env.backend,
                    **{**cfg.env.overrides, **ScriptedPolicy.ENV_OVERRIDES},
                )

            env = make()
            policy = ScriptedPolicy(env)
            env.close()
            ep = grid[part]
            seeds = list(range(ep["seed"], ep["seed"] + ep["episodes"]))
            rows = evaluate(policy, make, seeds)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps({"episodes": rows, "seeds": seeds}))
            key_path.write_text(run_key(grid, sets) + "\n")
        result[part] = json.loads(path.read_text())["episodes"]
    return result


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
                    rx, ry = (_column(earlier["rows"].get(r, {}), part, m).get(m, {}) for r in (x, y))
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
            rx, ry = _column(results["rows"][x], part, m), _column(results["rows"][y], part, m)
            if "mean" in rx.get(m, {}) and "mean" in ry.get(m, {}):
                p, lo, hi = stats.improvement(m, rx[m]["per_seed"], ry[m]["per_seed"])
                cols[m] = {"p": p, "ci95": [lo, hi]}
        out[f"{x} > {y}"] = cols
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


def _column(row: dict, part: str, m: str) -> dict:
    """A row's summary that holds column m: the training figures' or the evaluation's on `part`."""
    return row.get("training", {}) if m in TRAINING else row.get(part, {})


# ----------------------------------------------------------------------------- outputs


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


def markdown(results: dict, part: str = "test") -> str:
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
        cells = [_fmt(m, _column(r, part, m)) for m in table]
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
    return "\n".join(lines)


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
    from majppo.trainer import load_run_config

    out = {}
    for row in rows:
        series = []
        dirs = (
            sorted((runs_dir / row).glob("seed_*")) if seeds is None else [runs_dir / row / f"seed_{s}" for s in seeds]
        )
        for seed_dir in dirs:
            f = seed_dir / source
            if f.exists() and finished(seed_dir, grid) is not None:
                per_iteration = load_run_config(seed_dir).train.episodes_per_iteration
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


def curves(results: dict, path: Path, name: str = "curve") -> None:
    """The learning-curve figure from the rows' curves `name` (a key of CURVES: the columns of the
    file it names, when tabulated)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = results["grid"][name]
    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    drawn = {r: v[name] for r, v in results["rows"].items() if v.get(name, {}).get("of") == curve_of(c)}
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
    if drawn:
        ax.legend(fontsize="small", ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _results_json(path: Path) -> dict | None:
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


# ----------------------------------------------------------------------------- main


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
    from majppo.config import load_config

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
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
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
    args = ap.parse_args(argv)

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
        signal.signal(sig, _stop)
    jobs = args.jobs or max(1, (os.cpu_count() or 1) // args.workers)
    tasks = [(r, s) for s in seeds for r in rows]  # seeds outer: every row gets its first seeds first
    with ThreadPoolExecutor(jobs) as pool:
        futures = {
            (r, s): pool.submit(
                run_one, grid, r, s, runs_dir / r / f"seed_{s}", args.workers, not args.no_train, log, args.progress
            )
            for r, s in tasks
        }
        baseline = scripted_baseline(grid, runs_dir) if grid["baseline"] and not _stopping.is_set() else None
        done = {k: f.result() for k, f in futures.items()}
    if _stopping.is_set():
        log("stopped by a signal: runs checkpointed; run the study again to continue")
        return 130
    out = Path(args.results)
    earlier = _results_json(out / f"{grid['name']}.json")
    # a grid that shares another's runs shares the figures it keeps of them too
    shared = _results_json(out / f"{grid['runs']}.json") if grid["runs"] != grid["name"] else None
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
    if out.resolve() == RESULTS.resolve():  # the docs pages show the committed results, not a probe's
        update_docs(grid["name"], table)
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


if __name__ == "__main__":
    sys.exit(main())
