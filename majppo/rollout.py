"""Rollouts: run whole episodes with the current actors, in the trainer or in worker processes.

Interface: ``RolloutBackend.collect(weights, specs, deterministic) -> list[Episode]`` (ordered like
``specs``). Implementations: ``InlineBackend`` (this process) and ``ProcessBackend`` (multiprocessing
workers) and ``majppo.ray_backend.RayBackend`` (Ray actors, optional extra ``majppo[ray]``).

Worker lifetime and signals: a worker never outlives its trainer, however the trainer died (SIGKILL
included): on Linux the kernel kills it when its parent dies (prctl PR_SET_PDEATHSIG), and on any
platform a thread of the worker exits when the trainer's process sentinel reads EOF; no worker holds
the trainer's end of any pipe, so an idle orphan reads EOF too. Only the trainer reacts to SIGINT and
SIGTERM (it finishes the iteration and checkpoints): workers ignore SIGINT, which Ctrl-C sends to the
whole process group, and die of SIGTERM, as by default.

Determinism: the trainer assigns every episode its seed (``EpisodeSpec``). The env is reset with it
and the Gaussian exploration noise comes from a generator seeded with it, so an episode's data does
not depend on which worker ran it, nor on how many workers there are.
"""

from __future__ import annotations

import ctypes
import importlib
import multiprocessing as mp
import multiprocessing.connection
import multiprocessing.util
import os
import signal
import sys
import threading
import time
import traceback
from abc import ABC, abstractmethod
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import torch

from .config import Config, EnvConfig, config_from_dict
from .policy import ActorBundle, EnvSpec

NOISE_SALT = 0x5EED  # decorrelates the action-noise stream from the env's own use of the seed
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # the trainer's: finish the iteration, checkpoint, exit


class WorkerError(RuntimeError):
    """A rollout worker raised, died or stopped answering."""


# ----------------------------------------------------------------------------- env construction


def resolve_factory(path: str):
    module, _, name = path.partition(":")
    try:
        obj = importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"env.factory {path!r}: cannot import module {module!r}: {e}") from e
    for part in name.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ImportError(f"env.factory {path!r}: module {module!r} has no attribute {name!r}") from None
    return obj


@dataclass
class EnvFactory:
    """Picklable zero-argument env constructor built from the ``env`` config section."""

    factory: str
    scenario: str | None = None
    backend: str = "jsbsim"
    overrides: dict = field(default_factory=dict)

    @classmethod
    def from_config(cls, env_cfg: EnvConfig, **changes) -> EnvFactory:
        d = dict(
            factory=env_cfg.factory,
            scenario=env_cfg.scenario,
            backend=env_cfg.backend,
            overrides=dict(env_cfg.overrides),
        )
        d.update({k: v for k, v in changes.items() if v is not None})
        return cls(**d)

    def __call__(self):
        return resolve_factory(self.factory)(config=self.scenario, backend=self.backend, **self.overrides)


# ----------------------------------------------------------------------------- episodes


@dataclass
class EpisodeSpec:
    index: int  # position in the iteration's batch
    seed: int


@dataclass
class Episode:
    index: int
    seed: int
    obs: list[np.ndarray]  # per agent (T, D_i)
    actions: list[np.ndarray]  # per agent (T, A_i): the unclipped Gaussian sample
    rewards: np.ndarray  # (T, N)
    final_obs: list[np.ndarray]  # per agent (D_i): observation after the last step
    states: np.ndarray | None  # (T + 1, S) global states incl. the final one, if recorded
    terminated: np.ndarray  # (N,) bool per agent: True ended by termination (no bootstrap), False truncated
    metrics: dict[str, float]
    reward_parts: np.ndarray | None = None  # (T, N, K) the ppo.value_streams components of the rewards

    @property
    def length(self) -> int:
        return self.rewards.shape[0]


def run_episodes(
    envs: list,
    specs: list[EpisodeSpec],
    bundle: ActorBundle,
    spec: EnvSpec,
    deterministic: bool = False,
    record_state: bool = False,
    inference_batch: int | None = None,
    streams: tuple[str, ...] = (),
) -> list[Episode]:
    """Run one episode per env in lockstep, batching policy inference over the envs.

    Every inference call is a batch of ``inference_batch`` rows in which episode ``spec.index`` has
    row ``index % inference_batch`` of block ``index // inference_batch``; rows of episodes run
    elsewhere are zeros. A matmul's last bits depend on the batch's shape and the row's place in it,
    not on the other rows, so an episode's data do not depend on which episodes share its worker:
    any split of the episodes over workers gives the same bits. ``None``: one batch of exactly these
    envs (no padding, not independent of the split). ``streams``: the reward components to record
    from ``infos[agent]["reward_components"]`` (``ppo.value_streams``).
    """
    k, n, agents = len(specs), spec.n_agents, spec.agents
    assert len(envs) >= k
    stds = bundle.stds()
    rngs = [np.random.default_rng([s.seed, NOISE_SALT]) for s in specs]
    width = inference_batch or k
    blocks: dict[int, tuple[list[int], list[int]]] = {}  # block -> its envs, and their rows in it
    for e, s in enumerate(specs):
        es, rows = blocks.setdefault(s.index // width if inference_batch else 0, ([], []))
        es.append(e)
        rows.append(s.index % width if inference_batch else e)
    cur = []
    for env, s in zip(envs, specs, strict=False):  # the first k envs (there may be more)
        o, _ = env.reset(seed=s.seed)
        cur.append(o)
    buf = [
        dict(
            obs=[[] for _ in agents],
            act=[[] for _ in agents],
            rew=[],
            parts=[],
            states=[env.state()] if record_state else None,
        )
        for env in envs[:k]
    ]
    done = [False] * k
    results: list[Episode | None] = [None] * k
    hidden = {b: bundle.initial_state(width) for b in blocks}
    means = [np.zeros((k, len(spec.act_low[i])), np.float32) for i in range(n)]
    while not all(done):
        obs = [np.stack([np.asarray(cur[e][a], np.float32) for e in range(k)]) for a in agents]
        for b, (es, rows) in blocks.items():  # finished envs ride along: fixed batch shape
            x = [np.zeros((width, o.shape[1]), np.float32) for o in obs]
            for i in range(n):
                x[i][rows] = obs[i][es]
            m, hidden[b] = bundle.step(x, hidden[b])
            for i in range(n):
                means[i][es] = m[i][rows]
        for e in range(k):
            if done[e]:
                continue
            actions, raw = {}, []
            for i, a in enumerate(agents):
                if deterministic:
                    x = means[i][e].astype(np.float64)
                else:
                    x = means[i][e] + stds[i] * rngs[e].standard_normal(means[i].shape[1])
                x = x.astype(np.float32)
                raw.append(x)
                actions[a] = np.clip(x, spec.act_low[i], spec.act_high[i])
            o2, r, term, trunc, info = envs[e].step(actions)
            b = buf[e]
            for i in range(n):
                b["obs"][i].append(obs[i][e])
                b["act"][i].append(raw[i])
            b["rew"].append([float(r[a]) for a in agents])
            if streams:
                b["parts"].append([_components(info, a, streams) for a in agents])
            if record_state:
                b["states"].append(envs[e].state())
            ended = [bool(term.get(a, False)) or bool(trunc.get(a, False)) for a in agents]
            if any(ended):
                if not all(ended):
                    raise RuntimeError(
                        "env contract: an episode must end for all agents at once "
                        f"(ended: {dict(zip(agents, ended, strict=True))})"
                    )
                metrics = {}
                for a in agents:
                    if "episode_metrics" in info.get(a, {}):
                        metrics = {m: float(v) for m, v in info[a]["episode_metrics"].items()}
                        break
                results[e] = Episode(
                    index=specs[e].index,
                    seed=specs[e].seed,
                    obs=[np.asarray(x, np.float32) for x in b["obs"]],
                    actions=[np.asarray(x, np.float32) for x in b["act"]],
                    rewards=np.asarray(b["rew"], np.float32),
                    final_obs=[np.asarray(o2[a], np.float32) for a in agents],
                    states=np.asarray(b["states"], np.float32) if record_state else None,
                    terminated=np.array([bool(term.get(a, False)) for a in agents]),
                    metrics=metrics,
                    reward_parts=np.asarray(b["parts"], np.float32) if streams else None,
                )
                done[e] = True
            else:
                cur[e] = o2
    return results  # type: ignore[return-value]


def _components(info: dict, agent: str, streams: tuple[str, ...]) -> list[float]:
    parts = info.get(agent, {}).get("reward_components", {})
    missing = [s for s in streams if s not in parts]
    if missing:
        raise KeyError(
            f"ppo.value_streams: the env's infos[{agent!r}]['reward_components'] has no {missing[0]!r} "
            f"(it has: {', '.join(parts) or 'none'})"
        )
    return [float(parts[s]) for s in streams]


# ----------------------------------------------------------------------------- backends


class RolloutBackend(ABC):
    """Collects episodes with given actor weights. Subclasses: inline, processes, Ray (ray_backend)."""

    @abstractmethod
    def collect(self, weights: dict, specs: list[EpisodeSpec], deterministic: bool = False) -> list[Episode]:
        """The episodes of `specs`, in their order."""

    def close(self) -> None:  # noqa: B027 - optional: a backend that holds nothing keeps this no-op
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _EnvPool:
    """Envs built lazily from the config and reused across iterations (built once per process)."""

    def __init__(self, cfg: Config, max_envs: int = 32):
        self.inference_batch = cfg.train.inference_batch
        self.cfg = cfg
        self.make = EnvFactory.from_config(cfg.env)
        self.envs: list = []
        self.max_envs = max_envs
        self.bundle: ActorBundle | None = None
        self.spec: EnvSpec | None = None

    def run(self, weights, specs, deterministic, record_state) -> list[Episode]:
        if not self.envs:
            self.envs.append(self.make())
            self.spec = EnvSpec.from_env(self.envs[0])
            self.bundle = ActorBundle(self.cfg, self.spec)
        self.bundle.set_weights(weights)
        out: list[Episode] = []
        B = self.inference_batch or len(specs)
        wave_len = max(1, self.max_envs // B) * B  # waves of whole inference blocks
        for s in range(0, len(specs), wave_len):
            wave = specs[s : s + wave_len]
            while len(self.envs) < len(wave):
                self.envs.append(self.make())
            out += run_episodes(
                self.envs,
                wave,
                self.bundle,
                self.spec,
                deterministic,
                record_state,
                self.inference_batch,
                tuple(self.cfg.ppo.value_streams),
            )
        return out

    def close(self):
        for env in self.envs:
            try:
                env.close()
            except Exception:
                pass
        self.envs = []


class InlineBackend(RolloutBackend):
    def __init__(self, cfg: Config, record_state: bool = False):
        self.pool = _EnvPool(cfg)
        self.record_state = record_state

    def collect(self, weights, specs, deterministic=False):
        return self.pool.run(weights, specs, deterministic, self.record_state)

    def close(self):
        self.pool.close()


def _set_pdeathsig() -> bool:
    """Have the kernel SIGKILL this process when its parent (thread) dies (Linux). False where unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return (
            libc.prctl(
                PR_SET_PDEATHSIG,
                ctypes.c_ulong(signal.SIGKILL),
                ctypes.c_ulong(0),
                ctypes.c_ulong(0),
                ctypes.c_ulong(0),
            )
            == 0
        )
    except (OSError, AttributeError):
        return False


def _watch_trainer() -> None:
    """Exit once the trainer is gone: its process sentinel (a pipe whose other end the trainer holds)
    then reads EOF, whoever our parent is (with forkserver, the fork server, which outlives the trainer
    as long as a worker lives: neither PR_SET_PDEATHSIG nor the parent pid would tell)."""
    trainer = mp.parent_process()
    if trainer is not None:
        mp.connection.wait([trainer.sentinel])  # also returns at once if the trainer died before we got here
        os._exit(1)  # the episodes in progress have nobody to go to


def _die_with_trainer() -> None:
    _set_pdeathsig()  # fork, spawn: immediate, and whatever the worker is doing (even stuck in C code)
    threading.Thread(target=_watch_trainer, name="majppo-trainer-watch", daemon=True).start()


@contextmanager
def _stop_signals_blocked():
    """Hold SIGINT/SIGTERM back while a worker starts: until it has set its own handlers it would run the
    trainer's (forked) or raise KeyboardInterrupt while importing (spawned). They stay pending, not lost."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _close(conn) -> None:
    conn.close()


def _worker_main(conn, cfg_dict: dict, record_state: bool) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the trainer's business: it stops the workers
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the trainer's checkpointing handler: a kill ends a worker
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)  # blocked by ProcessBackend for the start
    _die_with_trainer()
    torch.set_num_threads(1)
    pool = None
    try:
        pool = _EnvPool(config_from_dict(cfg_dict))
        while True:
            msg = conn.recv()
            if msg[0] == "close":
                break
            _, weights, specs, deterministic = msg
            try:
                conn.send(("ok", pool.run(weights, specs, deterministic, record_state)))
            except Exception:
                conn.send(("error", traceback.format_exc()))
    except (EOFError, KeyboardInterrupt, BrokenPipeError):
        pass
    finally:
        if pool is not None:
            pool.close()
        conn.close()


class ProcessBackend(RolloutBackend):
    """One process per worker; each builds its own envs from the config, receives weights once per
    collect, runs its contiguous share of the episodes and sends them back. Build and use it in one
    thread: on Linux a worker dies with the thread that started it (PR_SET_PDEATHSIG)."""

    def __init__(
        self,
        cfg: Config,
        n_workers: int,
        record_state: bool = False,
        timeout: float | None = None,
        mp_context: str | None = None,
    ):
        ctx = mp.get_context(mp_context)
        self.timeout = timeout if timeout is not None else cfg.train.worker_timeout
        self.procs, self.conns = [], []
        if ctx.get_start_method() == "forkserver":
            from multiprocessing import forkserver

            forkserver.ensure_running()  # not under _stop_signals_blocked: it would keep them blocked
        for w in range(n_workers):
            parent, child = ctx.Pipe()
            # A forked worker closes its copies of the trainer's ends (its own and the earlier workers'):
            # kept open, they would hide the trainer's death from every worker's pipe.
            mp.util.register_after_fork(parent, _close)
            p = ctx.Process(
                target=_worker_main, args=(child, cfg.to_dict(), record_state), name=f"majppo-rollout-{w}", daemon=True
            )
            with _stop_signals_blocked():
                p.start()
            child.close()
            self.procs.append(p)
            self.conns.append(parent)

    def _fail(self, msg: str):
        self.close(force=True)
        raise WorkerError(msg)

    def collect(self, weights, specs, deterministic=False):
        if not self.procs:
            raise WorkerError("rollout backend is closed")
        shares = worker_shares(len(specs), len(self.procs))
        pending = {}
        for w, idx in enumerate(shares):
            if len(idx):
                try:
                    self.conns[w].send(("collect", weights, [specs[i] for i in idx], deterministic))
                except (BrokenPipeError, OSError):
                    self._fail(self._death_msg(w))
                pending[w] = idx
        results: dict[int, list[Episode]] = {}
        deadline = time.monotonic() + self.timeout
        while pending:
            for w in list(pending):
                conn, proc = self.conns[w], self.procs[w]
                if conn.poll(0.02):
                    try:
                        status, payload = conn.recv()
                    except (EOFError, OSError):
                        self._fail(self._death_msg(w))
                    if status == "error":
                        self._fail(f"rollout worker {w} raised an exception:\n{payload}")
                    results[w] = payload
                    del pending[w]
                elif not proc.is_alive():
                    self._fail(self._death_msg(w))
            if pending and time.monotonic() > deadline:
                self._fail(
                    f"rollout workers {sorted(pending)} did not answer within {self.timeout:.0f} s "
                    "(train.worker_timeout)"
                )
        return [ep for w in sorted(results) for ep in results[w]]

    def _death_msg(self, w: int) -> str:
        p = self.procs[w]
        p.join(0.5)
        return (
            f"rollout worker {w} (pid {p.pid}) died unexpectedly with exit code {p.exitcode} "
            "while collecting episodes (crash in the environment or out of memory?)"
        )

    def close(self, force: bool = False):
        for conn, p in zip(self.conns, self.procs, strict=True):
            if not force and p.is_alive():
                try:
                    conn.send(("close",))
                except (BrokenPipeError, OSError):
                    pass
        for conn, p in zip(self.conns, self.procs, strict=True):
            p.join(0.1 if force else 5.0)
            if p.is_alive():
                p.terminate()
                p.join(2.0)
            if p.is_alive():  # e.g. an env that installed its own SIGTERM handler
                p.kill()
                p.join(2.0)
            conn.close()
        self.procs, self.conns = [], []


def worker_shares(n: int, W: int) -> list[list[int]]:
    """The episode positions of each of W workers: contiguous (few inference blocks each), in order,
    as even as can be (32 episodes: 16 / 16 on two workers, 2 each on sixteen)."""
    return [a.tolist() for a in np.array_split(np.arange(n), W)]


def make_backend(cfg: Config, record_state: bool = False, workers: int | None = None) -> RolloutBackend:
    if cfg.train.rollout == "inline":
        return InlineBackend(cfg, record_state)
    if cfg.train.rollout == "ray":  # optional extra: majppo[ray]; the module imports ray lazily
        from .ray_backend import RayBackend

        return RayBackend(cfg, workers=workers, record_state=record_state)
    n = workers if workers is not None else cfg.train.workers
    n = n or os.cpu_count() or 1
    return ProcessBackend(cfg, n, record_state, mp_context=cfg.train.mp_context)
