"""The training loop: collect episodes -> PPO update -> log -> checkpoint, resumable bit for bit.

Seeds: episode k of iteration it (1-based) is reset with seed ``train.seed * 10**10 + (it - 1) * E + k``
(E = train.episodes_per_iteration) and its exploration noise is drawn from a generator seeded with it,
so a run does not depend on how many workers collected it. Evaluation seeds are
``train.eval_seed + k`` (a fixed set, disjoint from the training seeds).

Interruption: SIGINT/SIGTERM let the current iteration finish, then a checkpoint is written and
``train`` returns with ``interrupted=True``; a second signal aborts at once (the last checkpoint and the
metrics rows up to it stay valid). ``--resume`` continues from checkpoints/last.pt. A fresh start in
a directory that holds a checkpoint is refused; one whose earlier attempt died before its first
checkpoint starts clean: that attempt's metrics.csv, eval.csv and TensorBoard events are removed, and
events.log says so.
Only the trainer handles SIGINT/SIGTERM: rollout workers ignore SIGINT and die of SIGTERM, so a
SIGTERM sent to the whole process group drops the iteration in progress (the completed ones are
checkpointed, as on a failure).

One trainer per run directory: RUN_DIR/train.lock is held while a Trainer lives (majppo.run_lock), so a
second one on the same directory is refused (RunBusyError) before it writes anything.

A full disk (no space, a quota, a file-size limit) while the run writes stops it with a RunWriteError
naming the file and the last good checkpoint: checkpoints are written atomically, so last.pt is the
one before, and ``--resume`` continues from it once there is room.

Rollout failures: faults a backend handles itself (a Ray actor lost and replaced) are logged to stderr
and RUN_DIR/events.log and the run goes on. A ``WorkerError`` the backend gives up on (a crashed process
worker, a lost Ray cluster) stops the run: the iterations completed so far are checkpointed (the
interrupted iteration is dropped, as on a signal), the message is logged, and the error is re-raised
with ``.checkpoint`` set to the file to ``--resume`` from (None if nothing was saved) and ``.at_start``
True if the backend could not even be built.
"""

from __future__ import annotations

import dataclasses
import errno
import math
import random
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import torch

from .algos import MultiAgentPPO, lr_scale
from .backends import make_backend
from .checkpoint import (
    LAST,
    checkpoint_dir,
    latest_checkpoint,
    load_checkpoint,
    rng_states,
    save_checkpoint,
    set_rng_states,
)
from .config import Config, ConfigError, config_from_dict, save_config
from .metrics_log import MetricsCSV
from .policy import EnvSpec
from .rollout import EnvFactory, Episode, EpisodeSpec, WorkerError
from .run_lock import RunLock

SEED_STRIDE = 10**10
DISK_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)  # no space, over a quota, over a file-size limit


class RunWriteError(RuntimeError):
    """The run directory could not be written (a full disk): the message names the last good checkpoint."""


def episode_seed(base_seed: int, iteration: int, episodes_per_iteration: int, k: int) -> int:
    return base_seed * SEED_STRIDE + (iteration - 1) * episodes_per_iteration + k


def summarize_episodes(episodes: list[Episode], agents: list[str]) -> dict:
    """Mean over episodes: summed and per-agent return, length, every episode_metrics key."""
    rets = np.array([ep.rewards.sum(0) for ep in episodes], np.float64)  # (E, N)
    out = {"return": float(rets.sum(1).mean())}
    for i, a in enumerate(agents):
        out[f"return_{a}"] = float(rets[:, i].mean())
    out["ep_len"] = float(np.mean([ep.length for ep in episodes]))
    keys = sorted({k for ep in episodes for k in ep.metrics})
    for k in keys:
        vals = [ep.metrics[k] for ep in episodes if k in ep.metrics]
        out[k] = float(np.mean(vals))
    if "collision" in keys:  # fraction of episodes with any collision, whatever the metric counts
        out["collision_rate"] = float(np.mean([ep.metrics.get("collision", 0.0) > 0 for ep in episodes]))
    return out


def _with_scenario(cfg: Config, env) -> Config:
    """`cfg` with the scenario `env` was built from in place of its file's name (an env of jsbsim_env
    reports it as ``env.scenario``), so that the run's config.yaml keeps the env it was trained in
    whatever becomes of the file: evaluations, replays and resumes of the run build that env."""
    scenario = getattr(env, "scenario", None)
    if isinstance(cfg.env.scenario, dict) or not dataclasses.is_dataclass(scenario):
        return cfg
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, scenario=dataclasses.asdict(scenario)))


class Trainer:
    def __init__(
        self,
        cfg: Config,
        run_dir: str | Path,
        resume: bool = False,
        workers: int | None = None,
        progress: bool = True,
        trust_checkpoint: bool = False,
    ):
        """Raises before writing anything if the run cannot start: ConfigError, FileExistsError (a fresh
        start in a run), FileNotFoundError (nothing to resume), CheckpointError (a checkpoint refused or
        unreadable; ``trust_checkpoint`` reads it with plain pickle), RunBusyError (another trainer)."""
        self.run_dir = Path(run_dir)
        self.progress = progress
        self.workers = workers
        self._lock = None
        self.tb = None
        ckpt = None
        if resume:
            path = latest_checkpoint(self.run_dir)
            if path is None:
                raise FileNotFoundError(f"--resume: no checkpoint in {checkpoint_dir(self.run_dir)}")
            self._lock = RunLock(self.run_dir)  # before reading: the checkpoint is the one nobody is writing
            try:
                ckpt = load_checkpoint(path, trust=trust_checkpoint)
            except BaseException:
                self._lock.release()
                raise
        elif latest_checkpoint(self.run_dir) is not None:
            raise FileExistsError(f"{self.run_dir} already holds a run; use --resume or another --out")
        try:
            self._setup(cfg, resume, ckpt)
        except BaseException:
            self._release()
            raise

    def _setup(self, cfg: Config, resume: bool, ckpt: dict | None) -> None:
        self.cfg = cfg
        if cfg.train.rollout == "ray":  # before anything is written: Ray installed, cluster address reachable
            from .ray_backend import preflight

            preflight(cfg)
        if cfg.train.torch_threads:
            torch.set_num_threads(cfg.train.torch_threads)
        torch.use_deterministic_algorithms(True, warn_only=True)
        seed = cfg.train.seed
        torch.manual_seed(seed)
        np.random.seed(seed % 2**32)
        random.seed(seed)
        try:  # also checks the factory before any worker starts
            env = EnvFactory.from_config(cfg.env)()
        except (ValueError, TypeError) as e:  # a bad env section (unknown backend, scenario key): a config error
            raise ConfigError(f"env: {cfg.env.factory} cannot be built: {e}") from e
        self.spec = EnvSpec.from_env(env)
        env.close()
        if not resume:
            self.cfg = cfg = _with_scenario(cfg, env)
        self.run_dir.mkdir(parents=True, exist_ok=True)  # after the checks: a bad config leaves no directory
        if self._lock is None:
            self._lock = RunLock(self.run_dir)
            if latest_checkpoint(self.run_dir) is not None:  # a trainer that ended between the check and the lock
                raise FileExistsError(f"{self.run_dir} already holds a run; use --resume or another --out")
        self.learner = MultiAgentPPO(cfg, self.spec)
        self.iteration, self.env_steps, self.wall_time = 0, 0, 0.0
        self._saved_iteration = None  # iteration of checkpoints/last.pt, if any
        self._bar = None
        if ckpt is not None:
            self.learner.load_state_dict(ckpt["learner"])
            set_rng_states(ckpt["rng"])
            self.iteration, self.env_steps, self.wall_time = ckpt["iteration"], ckpt["env_steps"], ckpt["wall_time"]
            self._saved_iteration = self.iteration
        save_config(cfg, self.run_dir / "config.yaml")
        if not resume:
            self._start_clean()
        keep = self.iteration if resume else None
        self.metrics = MetricsCSV(self.run_dir / "metrics.csv", keep_until=keep)
        self.eval_metrics = MetricsCSV(self.run_dir / "eval.csv", keep_until=keep)
        from torch.utils.tensorboard import SummaryWriter  # imported late: slow import

        self.tb = SummaryWriter(str(self.run_dir / "tb"), purge_step=self.iteration + 1 if resume else None)
        self._stop_requested = False

    def _start_clean(self) -> None:
        """Remove the logs of an earlier attempt in this directory that died before its first
        checkpoint (nothing can resume it), so that its rows do not mix with this run's; say so."""
        stale = [p for p in (self.run_dir / "metrics.csv", self.run_dir / "eval.csv") if p.exists()]
        stale += sorted((self.run_dir / "tb").glob("events.out.tfevents.*"))
        if stale:
            for p in stale:
                p.unlink()
            names = sorted({p.name if p.suffix == ".csv" else "tb/ events" for p in stale})
            self.log_event(f"starting clean: removed {', '.join(names)} of an earlier attempt that left no checkpoint")

    # ------------------------------------------------------------------ pieces
    def episode_specs(self, iteration: int) -> list[EpisodeSpec]:
        E = self.cfg.train.episodes_per_iteration
        return [EpisodeSpec(k, episode_seed(self.cfg.train.seed, iteration, E, k)) for k in range(E)]

    def eval_specs(self) -> list[EpisodeSpec]:
        return [EpisodeSpec(k, self.cfg.train.eval_seed + k) for k in range(self.cfg.train.eval_episodes)]

    def checkpoint(self) -> Path:
        payload = {
            "iteration": self.iteration,
            "env_steps": self.env_steps,
            "wall_time": self.wall_time,
            "config": self.cfg.to_dict(),
            "env_spec": self.spec,
            "learner": self.learner.state_dict(),
            "rng": rng_states(),
        }
        d = checkpoint_dir(self.run_dir)
        # last.pt first: a disk that fills on the second file leaves the run resumable from this iteration
        save_checkpoint(d / LAST, payload)
        self._saved_iteration = self.iteration
        save_checkpoint(d / f"iter_{self.iteration:06d}.pt", payload)
        keep = self.cfg.train.keep_checkpoints
        if keep is not None:
            for old in sorted(d.glob("iter_*.pt"))[:-keep]:
                old.unlink()
        return d / LAST

    def run_iteration(self, backend) -> dict:
        it = self.iteration + 1
        t0 = time.perf_counter()
        episodes = backend.collect(self.learner.bundle.get_weights(), self.episode_specs(it))
        t1 = time.perf_counter()
        scale = lr_scale(self.cfg, it)
        self.learner.set_lr_scale(scale)
        stats = self.learner.update(episodes)
        t2 = time.perf_counter()
        steps = sum(ep.length for ep in episodes)
        self.iteration, self.env_steps = it, self.env_steps + steps
        self.wall_time += t2 - t0
        row = {"iteration": it, "env_steps": self.env_steps, "wall_time": self.wall_time}
        row.update(summarize_episodes(episodes, self.spec.agents))
        row.update(stats, lr=self.cfg.ppo.lr * scale)
        row.update(collect_s=t1 - t0, update_s=t2 - t1, steps_per_s=steps / max(t2 - t0, 1e-9))
        return row

    def evaluate_now(self, backend) -> dict:
        eps = backend.collect(self.learner.bundle.get_weights(), self.eval_specs(), deterministic=True)
        row = {"iteration": self.iteration, "env_steps": self.env_steps}
        row.update(summarize_episodes(eps, self.spec.agents))
        return row

    def _log_tb(self, prefix: str, row: dict) -> None:
        for k, v in row.items():
            if k != "iteration" and isinstance(v, (int, float)) and math.isfinite(v):
                self.tb.add_scalar(f"{prefix}/{k}", v, self.iteration)
        self.tb.flush()

    def log_event(self, msg: str) -> None:
        """A line on stderr (above the progress bar) and in RUN_DIR/events.log."""
        line = f"{time.strftime('%Y-%m-%d %H:%M:%S')} iteration {self.iteration + 1}: {msg}"
        with open(self.run_dir / "events.log", "a") as f:
            f.write(line + "\n")
        if self._bar is not None:
            self._bar.write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr, flush=True)

    def _stop_on_failure(self, err: WorkerError, log: bool = True) -> None:
        """Checkpoint the completed iterations (unless already saved), log, annotate ``err``."""
        path = None
        if self.iteration > 0 and self._saved_iteration != self.iteration:
            path = self.checkpoint()
        elif self._saved_iteration is not None:
            path = checkpoint_dir(self.run_dir) / LAST
        err.checkpoint = path
        where = (
            f"run saved at iteration {self.iteration} ({path}); continue with --resume"
            if path
            else "nothing to save yet (no iteration completed)"
        )
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        if log:
            self.log_event(f"rollouts failed, stopping: {first} -- {where}")

    # ------------------------------------------------------------------ loop
    def _on_signal(self, signum, frame):
        if self._stop_requested:
            raise KeyboardInterrupt
        self._stop_requested = True
        if self.progress:
            print(
                f"\nsignal {signum}: finishing iteration {self.iteration + 1}, then checkpoint and exit "
                "(again to abort)",
                flush=True,
            )

    def train(self, stop_after: int | None = None) -> dict:
        """Run until train.iterations (or ``stop_after`` more iterations, for tests).
        Returns {"iteration", "interrupted", "last_row"}."""
        cfg = self.cfg.train
        target = cfg.iterations if stop_after is None else min(cfg.iterations, self.iteration + stop_after)
        main = threading.current_thread() is threading.main_thread()
        old = {}
        if main:
            for s in (signal.SIGINT, signal.SIGTERM):
                old[s] = signal.signal(s, self._on_signal)
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=cfg.iterations, initial=self.iteration, desc="train", unit="it", dynamic_ncols=True)
        self._bar = bar
        row: dict = {}
        started = False
        hook = threading.excepthook
        threading.excepthook = _quiet_disk_full(hook)
        try:
            with make_backend(self.cfg, record_state=self.learner.centralised, workers=self.workers) as backend:
                started = True
                if hasattr(backend, "on_event"):
                    backend.on_event = self.log_event
                if cfg.eval_episodes and self.iteration == 0:  # the initial policy: where learning starts
                    ev = self.evaluate_now(backend)
                    self.eval_metrics.append(ev)
                    self._log_tb("eval", ev)
                while self.iteration < target and not self._stop_requested:
                    row = self.run_iteration(backend)
                    self.metrics.append(row)
                    self._log_tb("train", row)
                    periodic = self.iteration % cfg.checkpoint_every == 0
                    if cfg.eval_episodes and (periodic or self.iteration == cfg.iterations):
                        ev = self.evaluate_now(backend)
                        self.eval_metrics.append(ev)
                        self._log_tb("eval", ev)
                    if periodic or self.iteration == target or self._stop_requested:
                        self.checkpoint()
                    if bar is not None:
                        bar.update(1)
                        bar.set_postfix_str(self._postfix(row), refresh=True)
        except WorkerError as e:
            e.at_start = not started  # the backend could not be built (cluster unreachable, too few CPUs)
            if not (started and self._stop_requested):
                self._stop_on_failure(e, log=started)
                raise
            # The stop signal reached the workers too (SIGTERM to the whole process group, as a scheduler
            # or systemd sends it; workers die of SIGTERM): an interruption, not a failure.
            self._stop_on_failure(e, log=False)
            self.log_event(f"the signal stopped the rollout workers too: iteration {self.iteration + 1} dropped")
        except OSError as e:
            if e.errno not in DISK_FULL:
                raise
            raise self._write_error(e) from None
        finally:
            threading.excepthook = hook
            if bar is not None:
                bar.close()
            self._bar = None
            for s, h in old.items():
                signal.signal(s, h)
            try:
                self.tb.flush()
            except OSError as e:  # reported above, if the disk filled during the run
                if e.errno not in DISK_FULL:
                    raise
        return {"iteration": self.iteration, "interrupted": self._stop_requested, "last_row": row}

    def _write_error(self, e: OSError) -> RunWriteError:
        """A full disk's error: the file, why, and the checkpoint the run can --resume from."""
        last = latest_checkpoint(self.run_dir)
        if last is not None and self._saved_iteration is not None:
            where = f"the last good checkpoint is {last} (iteration {self._saved_iteration}): free space, then --resume"
        else:
            where = "no checkpoint was written: free space and start again"
        what = e.filename or self.run_dir
        return RunWriteError(f"cannot write {what}: {e.strerror or e}; {where}")

    def _postfix(self, row: dict) -> str:
        """What the progress bar shows beside the iterations and the elapsed and remaining time."""
        parts = [f"steps={row['env_steps'] / 1e6:.2f}M", f"sps={row['steps_per_s']:.0f}", f"ret={row['return']:.4g}"]
        parts += [f"{k}={row[k]:.3g}" for k in ("collision_rate", "success") if k in row]
        return " ".join(parts)

    def close(self) -> None:
        """Close the TensorBoard writer (a full disk is already reported) and release the run's lock."""
        try:
            if self.tb is not None:
                self.tb.close()
        except OSError as e:
            if e.errno not in DISK_FULL:
                raise
        finally:
            self._release()

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None


def _quiet_disk_full(hook):
    """threading.excepthook that passes over a full disk in a writer thread (TensorBoard's): the
    trainer's next flush raises the same error in the main thread, which reports it in one line."""

    def quiet(args):
        if isinstance(args.exc_value, OSError) and args.exc_value.errno in DISK_FULL:
            return
        hook(args)

    return quiet


def load_run_config(run_dir: str | Path) -> Config:
    import yaml

    with open(Path(run_dir) / "config.yaml") as f:
        return config_from_dict(yaml.safe_load(f))
