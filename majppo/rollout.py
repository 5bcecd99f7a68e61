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

import multiprocessing as mp
import multiprocessing.connection
import multiprocessing.util
import os
import signal
import threading
import time
import traceback
from abc import ABC, abstractmethod
from contextlib import contextmanager
from dataclasses import InitVar, dataclass, field

import numpy as np
import torch

from . import factories
from .config import Config, EnvConfig, config_from_dict
from .policy import ActorBundle, EnvSpec
from .process import set_parent_death_signal
from .vector import ParallelVecEnv

NOISE_SALT = 0x5EED  # decorrelates the action-noise stream from the env's own use of the seed
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # the trainer's: finish the iteration, checkpoint, exit


class WorkerError(RuntimeError):
    """A rollout worker raised, died or stopped answering."""


# ----------------------------------------------------------------------------- env construction


def resolve_factory(path: str):
    """The object ``module:attribute`` names; whether a config's factory may be imported is
    majppo.factories.check's (EnvFactory asks it)."""
    return factories.resolve(path)


@dataclass
class EnvFactory:
    """Picklable zero-argument env constructor built from the ``env`` config section. Building one
    checks that its factory may be imported (majppo.factories: FactoryNotAllowed, an ImportError);
    ``check=False`` only where the trainer has checked it already (its rollout workers)."""

    factory: str
    scenario: str | None = None
    backend: str = "jsbsim"
    overrides: dict = field(default_factory=dict)
    check: InitVar[bool] = True

    def __post_init__(self, check: bool) -> None:
        if check:
            factories.check(self.factory)

    @classmethod
    def from_config(cls, env_cfg: EnvConfig, check: bool = True, **changes) -> EnvFactory:
        d = dict(
            factory=env_cfg.factory,
            scenario=env_cfg.scenario,
            backend=env_cfg.backend,
            overrides=dict(env_cfg.overrides),
        )
        d.update({k: v for k, v in changes.items() if v is not None})
        return cls(**d, check=check)

    def __call__(self):
        return resolve_factory(self.factory)(config=self.scenario, backend=self.backend, **self.overrides)

    def vector(self, num_envs: int):
        """A vector env of `num_envs` episodes (majppo.vector): the factory's own ``vector_env``, else
        that many of its envs stepped one after the other."""
        make = resolve_factory(self.factory)
        if hasattr(make, "vector_env"):
            return make.vector_env(num_envs=num_envs, config=self.scenario, backend=self.backend, **self.overrides)
        return ParallelVecEnv([self() for _ in range(num_envs)])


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
    venv,
    specs: list[EpisodeSpec],
    bundle: ActorBundle,
    spec: EnvSpec,
    deterministic: bool = False,
    record_state: bool = False,
    inference_batch: int | None = None,
    streams: tuple[str, ...] = (),
) -> list[Episode]:
    """Run one episode per spec in the first len(specs) sub-episodes of the vector env ``venv``
    (majppo.vector), batching policy inference over them; the policy runs once per step for all
    their agents, and a sub-episode that has finished rides along until the last one ends.

    Every inference call is a batch of ``inference_batch`` rows in which episode ``spec.index`` has
    row ``index % inference_batch`` of block ``index // inference_batch``; rows of episodes run
    elsewhere are zeros. A matmul's last bits depend on the batch's shape and the row's place in it,
    not on the other rows, so an episode's data do not depend on which episodes share its worker:
    any split of the episodes over workers gives the same bits. ``None``: one batch of exactly these
    episodes (no padding, not independent of the split). ``streams``: the reward components to
    record from ``infos["reward_components"]`` (``ppo.value_streams``).
    """
    k, n, E = len(specs), spec.n_agents, venv.num_envs
    assert E >= k, f"{k} episodes for a vector env of {E}"
    stds = bundle.stds()
    rngs = [np.random.default_rng([s.seed, NOISE_SALT]) for s in specs]
    width = inference_batch or k
    blocks: dict[int, tuple[list[int], list[int]]] = {}  # block -> its episodes, and their rows in it
    for e, s in enumerate(specs):
        es, rows = blocks.setdefault(s.index // width if inference_batch else 0, ([], []))
        es.append(e)
        rows.append(s.index % width if inference_batch else e)
    spare = max(s.seed for s in specs) + 1  # the seeds of sub-episodes beyond k, which nobody reads
    obs, _ = venv.reset(seed=[s.seed for s in specs] + list(range(spare, spare + E - k)))
    low = np.stack(spec.act_low)[None]
    high = np.stack(spec.act_high)[None]
    hist = {"obs": [], "act": [], "rew": [], "parts": [], "states": []}
    if record_state:
        hist["states"].append(venv.state()[:k])
    length = np.zeros(k, dtype=int)  # 0: still running
    results: list[Episode | None] = [None] * k
    hidden = {b: bundle.initial_state(width) for b in blocks}
    means = np.zeros((k, n, low.shape[-1]), np.float32)
    actions = np.zeros((E, n, low.shape[-1]), np.float32)
    t = 0
    while not length.all():
        o = np.asarray(obs[:k], np.float32)
        for b, (es, rows) in blocks.items():  # finished episodes ride along: fixed batch shape
            x = [np.zeros((width, o.shape[-1]), np.float32) for _ in range(n)]
            for i in range(n):
                x[i][rows] = o[es, i]
            m, hidden[b] = bundle.step(x, hidden[b])
            for i in range(n):
                means[es, i] = m[i][rows]
        if deterministic:
            raw = means.astype(np.float64).astype(np.float32)
        else:
            noise = np.stack([rngs[e].standard_normal((n, low.shape[-1])) for e in range(k)])
            raw = (means + np.stack(stds)[None] * noise).astype(np.float32)
        actions[:k] = np.clip(raw, low, high)
        obs, r, term, trunc, info = venv.step(actions)
        t += 1
        hist["obs"].append(o)
        hist["act"].append(raw)
        hist["rew"].append(np.asarray(r[:k], np.float32))
        if streams:
            hist["parts"].append(np.stack([_components(info, s)[:k] for s in streams], axis=-1))
        ended = np.nonzero((length == 0) & (term[:k] | trunc[:k]).any(axis=1))[0]
        if record_state:
            st = venv.state()[:k]
            if len(ended):
                st = st.copy()
                st[ended] = info["final_state"][ended]
            hist["states"].append(st)
        for e in ended:
            T = length[e] = t
            metrics = {m: float(v[e]) for m, v in info.get("episode_metrics", {}).items() if np.isfinite(v[e])}
            results[e] = Episode(
                index=specs[e].index,
                seed=specs[e].seed,
                obs=[np.stack([h[e, i] for h in hist["obs"][:T]]) for i in range(n)],
                actions=[np.stack([h[e, i] for h in hist["act"][:T]]) for i in range(n)],
                rewards=np.stack([h[e] for h in hist["rew"][:T]]),
                final_obs=[np.asarray(info["final_obs"][e, i], np.float32) for i in range(n)],
                states=np.stack([h[e] for h in hist["states"][: T + 1]]) if record_state else None,
                terminated=np.asarray(term[e], bool).copy(),
                metrics=metrics,
                reward_parts=np.stack([h[e] for h in hist["parts"][:T]]) if streams else None,
            )
    return results  # type: ignore[return-value]


def _components(info: dict, stream: str) -> np.ndarray:
    parts = info.get("reward_components", {})
    if stream not in parts:
        raise KeyError(
            f"ppo.value_streams: the env's reward_components have no {stream!r} (it has: {', '.join(parts) or 'none'})"
        )
    return np.asarray(parts[stream], np.float32)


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
    """Vector envs built lazily from the config and reused across iterations (in each process): one
    per wave size, ``train.num_envs`` episodes in whole inference blocks or fewer for a shorter
    request (an evaluation), so that no sub-episode flies for nobody."""

    def __init__(self, cfg: Config):
        self.inference_batch = cfg.train.inference_batch
        self.cfg = cfg
        self.make = EnvFactory.from_config(cfg.env, check=False)  # the trainer checked it (in its own process)
        self.venvs: dict[int, object] = {}
        self.bundle: ActorBundle | None = None
        self.spec: EnvSpec | None = None

    def run(self, weights, specs, deterministic, record_state) -> list[Episode]:
        B, E = self.inference_batch, self.cfg.train.num_envs
        wave_len = E if B is None else max(1, E // B) * B  # waves of whole inference blocks (one at least)
        self.venv(min(wave_len, len(specs)))  # built first: the spec and the bundle
        self.bundle.set_weights(weights)
        out: list[Episode] = []
        for s in range(0, len(specs), wave_len):
            wave = specs[s : s + wave_len]
            out += run_episodes(
                self.venv(len(wave)),
                wave,
                self.bundle,
                self.spec,
                deterministic,
                record_state,
                self.inference_batch,
                tuple(self.cfg.ppo.value_streams),
            )
        return out

    def venv(self, size: int):
        """The vector env of `size` episodes (built on first use, with the pool's spec and bundle)."""
        if size not in self.venvs:
            self.venvs[size] = self.make.vector(size)
        if self.bundle is None:
            self.spec = EnvSpec.from_vector(self.venvs[size])
            self.bundle = ActorBundle(self.cfg, self.spec)
        return self.venvs[size]

    def close(self):
        for venv in self.venvs.values():
            try:
                venv.close()
            except Exception:
                pass
        self.venvs = {}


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
    return set_parent_death_signal(signal.SIGKILL)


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
