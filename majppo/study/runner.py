"""Running a study's runs: each ``majppo train`` / ``majppo eval`` in its own process group (stopped
with one SIGTERM when the study is), a lock per run directory, resume, the runs an ``extends``
row continues, and the scripted baseline on the grid's episodes."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

from ..process import set_parent_death_signal
from .grid import ROOT, run_key, same_run
from .runs import eval_file, evaluated, finished

_children: set[subprocess.Popen] = set()
_children_lock = threading.Lock()
stopping = threading.Event()


def _term_with_parent() -> None:
    """In the child, before exec: SIGTERM when the study dies (Linux), so a run is never orphaned."""
    set_parent_death_signal(signal.SIGTERM)


def _call(cmd: list[str], **kw) -> int:
    if stopping.is_set():
        return 130
    p = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, preexec_fn=_term_with_parent, **kw)
    with _children_lock:
        _children.add(p)
    try:
        return p.wait()
    finally:
        with _children_lock:
            _children.discard(p)


def stop(signum, frame) -> None:
    stopping.set()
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
    if (not train and not run_dir.exists()) or stopping.is_set():  # stopped: start nothing more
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


def _run_locked(grid, row, seed, run_dir, workers, train, log, progress=False):
    from ..config import load_config
    from ..run import Run

    sets = grid["rows"][row]
    cfg = load_config(ROOT / grid["config"], sets)
    (run_dir / "study.key").write_text(run_key(grid, sets) + "\n")  # checked before the study began
    if Run(run_dir).latest_checkpoint() is None and train:
        _continue_base(grid, row, seed, run_dir, log)
    at = Run(run_dir).iteration()  # None: no checkpoint yet
    done = at is not None and at >= cfg.train.iterations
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
        if at is not None:
            cmd.append("--resume")
        log(f"{row} seed {seed}: {'resuming' if at is not None else 'training'} in {run_dir}")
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


def _continue_base(grid: dict, row: str, seed: int, run_dir: Path, log) -> None:
    """Start run_dir, to be resumed, from the furthest point within the row's budget of a run of
    this seed that passed through it, if there is one (else run_dir trains from the start): its base
    row's finished run (``extends``), or a checkpoint of a row that extends it, directly or not (a
    longer run is this row's run up to the row's budget: resume is exact). The checkpoints come
    last, renamed into place: a copy cut short leaves no checkpoint, and is made again."""
    from ..checkpoint import LAST, checkpoint_dir, load_checkpoint
    from ..config import load_config
    from ..run import Run

    def budget(r: str) -> int:
        return load_config(ROOT / grid["config"], grid["rows"][r]).train.iterations

    def run_of(r: str) -> Path:
        return run_dir.parents[1] / r / run_dir.name

    starts = []  # (iteration, row, checkpoint file)
    base = grid["extends"].get(row)
    if base is not None and (at := Run(run_of(base)).iteration()) is not None and at >= budget(base):
        starts.append((budget(base), base, checkpoint_dir(run_of(base)) / LAST))
    longer = [r for r in grid["extends"] if _extends(grid, r, row)]
    for r in longer:
        for f in sorted(checkpoint_dir(run_of(r)).glob("*.pt")):
            it = load_checkpoint(f)["iteration"]
            if it <= budget(row):
                starts.append((it, r, f))
    if not starts:
        return
    at, src_row, ckpt = max(starts, key=lambda s: s[0])
    src = run_of(src_row)
    shutil.copytree(src / "tb", run_dir / "tb", dirs_exist_ok=True)
    for name in ("metrics.csv", "eval.csv", "config.yaml"):  # resumed, the trainer keeps their rows up to `at`
        if (src / name).exists():  # eval.csv: only a config with train.eval_episodes writes it
            shutil.copy2(src / name, run_dir / name)
    tmp = run_dir / "checkpoints.copy"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for f in checkpoint_dir(src).glob("*.pt"):  # the checkpoints up to `at`, `ckpt` the last
        if f.name != LAST and load_checkpoint(f)["iteration"] < at:
            shutil.copy2(f, tmp / f.name)
    shutil.copy2(ckpt, tmp / LAST)
    shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    os.replace(tmp, run_dir / "checkpoints")
    if src_row == base:
        log(f"{row} seed {seed}: continues {base}'s run from its iteration {at}")
    else:
        log(f"{row} seed {seed}: starts from the checkpoint of {src_row}'s run at iteration {at}")


def _extends(grid: dict, row: str, base: str) -> bool:
    """Whether `row` extends `base`, directly or through other rows."""
    seen = set()
    while row in grid["extends"] and row not in seen:
        seen.add(row)
        row = grid["extends"][row]
        if row == base:
            return True
    return False


def scripted_baseline(grid: dict, out: Path) -> dict:
    """The scripted baseline on the study's episodes, in the study's reward (cached in out/)."""
    from ..config import load_config
    from ..evaluate import evaluate
    from ..factories import resolve
    from ..replay import FORMATION_ENV, SCRIPTED_POLICY

    FormationEnv, ScriptedPolicy = resolve(FORMATION_ENV), resolve(SCRIPTED_POLICY)  # by name, as replay's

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
