"""Benchmarks as plain functions returning dicts (for tools/bench.py): no assertions, no printing.

- ``rollout_throughput``: env steps/s of the rollout loop with the policy in it, against the same
  episodes flown again without it (their actions replayed), in one process with one torch thread
  (as in a worker).
- ``seconds_per_iteration``: wall time of whole training iterations (collection + update), and the
  last iteration's episodes.
- ``collect_throughput``: env steps/s of one rollout backend (process, inline, ray) alone.
- ``bare_env_throughput``: env steps/s of the config's env alone, random actions, one process per
  core; ``replay_throughput``: the same for given episodes, their actions replayed. Either is the
  denominator of a training run's end-to-end efficiency; the replay is the same env work (random
  actions fly other trajectories, at another cost per step: the mission's scripted prior, for one,
  localises each obstacle it detects).
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import torch

from .config import Config
from .episode import RandomPolicy, play_episode
from .policy import ActorBundle, EnvSpec
from .rollout import EnvFactory, Episode, EpisodeSpec, RolloutBackend, run_episodes, worker_shares


class ReplayedActions:
    """A policy that flies a recorded episode's actions again, clipped to the action box as the
    rollouts clip them: from the episode's seed, the same trajectory to the last bit."""

    def __init__(self, env, actions: list[np.ndarray]):
        self.agents = list(env.possible_agents)
        self.box = [(env.action_space(a).low, env.action_space(a).high) for a in self.agents]
        self.actions, self.t = actions, 0

    def reset(self) -> None:
        self.t = 0

    def __call__(self, obs: dict) -> dict:
        t, self.t = self.t, self.t + 1
        return {a: np.clip(self.actions[i][t], *self.box[i]) for i, a in enumerate(self.agents)}


def rollout_throughput(cfg: Config, episodes: int = 20, n_envs: int | None = None, seed: int = 0) -> dict:
    n_envs = n_envs or cfg.train.inference_batch or 5
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        make = EnvFactory.from_config(cfg.env)
        venv, env = make.vector(n_envs), make()
        spec = EnvSpec.from_vector(venv)
        # policy in the loop (randomly initialised actors; the cost does not depend on the weights)
        torch.manual_seed(seed)
        bundle = ActorBundle(cfg, spec)
        t0, played = time.perf_counter(), []
        for w in range(0, episodes, n_envs):
            specs = [EpisodeSpec(w + e, seed + w + e) for e in range(min(n_envs, episodes - w))]
            played += run_episodes(venv, specs, bundle, spec, inference_batch=n_envs)
        pol_s = time.perf_counter() - t0
        # bare: the same episodes, their actions replayed, no policy network
        t0, steps = time.perf_counter(), 0
        for ep in played:
            steps += play_episode(env, ReplayedActions(env, ep.actions), ep.seed).length
        bare_s = time.perf_counter() - t0
        venv.close()
        env.close()
    finally:
        torch.set_num_threads(threads)
    pol_steps = sum(ep.length for ep in played)
    bare_sps, pol_sps = steps / bare_s, pol_steps / pol_s
    return {
        "bare_steps_per_s": bare_sps,
        "policy_steps_per_s": pol_sps,
        "ratio": pol_sps / bare_sps,
        "n_envs": n_envs,
        "episodes": episodes,
        "bare_env_steps": steps,
        "policy_env_steps": pol_steps,
    }


class _LastBatch(RolloutBackend):
    """A backend that keeps the episodes of its last collection."""

    def __init__(self, backend: RolloutBackend):
        self.backend, self.episodes = backend, []

    def collect(self, weights, specs, deterministic=False):
        self.episodes = self.backend.collect(weights, specs, deterministic)
        return self.episodes


def seconds_per_iteration(cfg: Config, iterations: int = 3, workers: int | None = None) -> dict:
    """Runs ``iterations`` training iterations in a temporary run directory; the first one (worker
    start-up, env construction) is reported apart from the steady-state mean. ``episodes``: the last
    iteration's training episodes (for ``replay_throughput``)."""
    from .trainer import Trainer

    rows = []
    with tempfile.TemporaryDirectory() as d:
        tr = Trainer(cfg, d, workers=workers, progress=False)
        t0 = time.perf_counter()
        from .backends import make_backend

        with make_backend(cfg, record_state=tr.learner.centralised, workers=workers) as backend:
            startup = time.perf_counter() - t0
            batch = _LastBatch(backend)
            for _ in range(iterations):
                t = time.perf_counter()
                row = tr.run_iteration(batch)
                row["total_s"] = time.perf_counter() - t
                rows.append(row)
        tr.close()
    steady = rows[1:] or rows
    return {
        "first_iteration_s": rows[0]["total_s"] + startup,
        "seconds_per_iteration": float(np.mean([r["total_s"] for r in steady])),
        "collect_s": float(np.mean([r["collect_s"] for r in steady])),
        "update_s": float(np.mean([r["update_s"] for r in steady])),
        "env_steps_per_iteration": float(np.mean([r["env_steps"] / (i + 1) for i, r in enumerate(rows)])),
        "steps_per_s": float(np.mean([r["steps_per_s"] for r in steady])),
        "iterations": iterations,
        "episodes": batch.episodes,
    }


def collect_throughput(
    cfg: Config, rollout: str | None = None, workers: int | None = None, iterations: int = 3, seed: int = 0
) -> dict:
    """Env steps/s of the rollout backend alone (``collect`` of ``train.episodes_per_iteration``
    training episodes, randomly initialised actors, no update), to compare backends and worker counts.
    ``rollout`` overrides ``train.rollout`` (process | inline | ray). Start-up (workers or actors
    built, Ray started if needed) and the first collection (env construction) are reported apart
    from the steady-state mean over the next ``iterations`` collections."""
    import dataclasses

    from .backends import make_backend
    from .trainer import episode_seed

    if rollout is not None:
        cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, rollout=rollout))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        make = EnvFactory.from_config(cfg.env)
        env = make()
        spec = EnvSpec.from_env(env)
        env.close()
        torch.manual_seed(seed)
        weights = ActorBundle(cfg, spec).get_weights()
        E = cfg.train.episodes_per_iteration
        t0 = time.perf_counter()
        with make_backend(cfg, workers=workers) as backend:
            startup = time.perf_counter() - t0
            times, steps = [], []
            for it in range(1, iterations + 2):
                specs = [EpisodeSpec(k, episode_seed(seed, it, E, k)) for k in range(E)]
                t = time.perf_counter()
                eps = backend.collect(weights, specs)
                times.append(time.perf_counter() - t)
                steps.append(sum(ep.length for ep in eps))
            n_workers = len(getattr(backend, "actors", None) or getattr(backend, "procs", None) or [None])
    finally:
        torch.set_num_threads(threads)
    return {
        "rollout": cfg.train.rollout,
        "workers": n_workers,
        "startup_s": startup,
        "first_collect_s": times[0],
        "collect_s": float(np.mean(times[1:])),
        "steps_per_collect": float(np.mean(steps[1:])),
        "steps_per_s": float(sum(steps[1:]) / sum(times[1:])),
        "iterations": iterations,
    }


def _timed_worker(env_cfg, seeds: list[int], actions: list | None, policy_seed: int) -> tuple[int, float]:
    """(env steps, seconds) of the episodes of ``seeds[1:]`` after a warm-up one of ``seeds[0]``, in
    this process: with random actions (seeded ``policy_seed``), or each episode's recorded
    ``actions[k]`` replayed."""
    torch.set_num_threads(1)
    env = EnvFactory.from_config(env_cfg)()
    random_actions = RandomPolicy(env, policy_seed)

    def policy(k: int):
        return random_actions if actions is None else ReplayedActions(env, actions[k])

    play_episode(env, policy(0), seeds[0])
    t0, steps = time.perf_counter(), 0
    for k in range(1, len(seeds)):
        steps += play_episode(env, policy(k), seeds[k]).length
    seconds = time.perf_counter() - t0
    env.close()
    return steps, seconds


def _sum_of_rates(cfg: Config, work: list[tuple]) -> dict:
    """`_timed_worker` in one spawned process per item of `work` (its seeds, actions, policy seed), at
    once: the sum of their rates, each timed after its own warm-up."""
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(len(work), mp_context=ctx) as ex:
        done = list(ex.map(_timed_worker, [cfg.env] * len(work), *zip(*work, strict=True)))
    return {"steps_per_s": float(sum(n / s for n, s in done)), "steps": sum(n for n, _ in done), "workers": len(work)}


def bare_env_throughput(cfg: Config, workers: int, episodes: int = 20, seed: int = 0) -> dict:
    """Env steps/s of `workers` processes playing the config's env at once with random actions, no
    policy and no learner."""
    starts = [seed + 1000 * w for w in range(workers)]
    work = [(list(range(s, s + episodes + 1)), None, s) for s in starts]
    return {**_sum_of_rates(cfg, work), "episodes": episodes}


def _timed_vector(env_cfg, num_envs: int, steps: int, seed: int) -> tuple[int, float]:
    """(env steps, seconds) of `steps` steps of a vector env of `num_envs` episodes (majppo.vector)
    with random actions, after a warm-up step, in this process."""
    torch.set_num_threads(1)
    venv = EnvFactory.from_config(env_cfg).vector(num_envs)
    spec = EnvSpec.from_vector(venv)
    rng = np.random.default_rng(seed)
    low, high = np.stack(spec.act_low), np.stack(spec.act_high)
    venv.reset(seed=seed)
    venv.step(rng.uniform(low, high, (num_envs,) + low.shape))
    acts = rng.uniform(low, high, (steps, num_envs) + low.shape)
    t0 = time.perf_counter()
    for a in acts:
        venv.step(a)
    seconds = time.perf_counter() - t0
    venv.close()
    return steps * num_envs, seconds


def bare_vector_throughput(cfg: Config, workers: int, steps: int = 50, seed: int = 0) -> dict:
    """Env steps/s of `workers` processes stepping the config's vector env (``train.num_envs``
    episodes, autoreset) at once with random actions, no policy and no learner."""
    ctx = multiprocessing.get_context("spawn")
    n = cfg.train.num_envs
    with ProcessPoolExecutor(workers, mp_context=ctx) as ex:
        done = list(ex.map(_timed_vector, [cfg.env] * workers, [n] * workers, [steps] * workers, range(workers)))
    return {"steps_per_s": float(sum(k / s for k, s in done)), "workers": workers, "num_envs": n}


def replay_throughput(cfg: Config, episodes: list[Episode], workers: int) -> dict:
    """Env steps/s of `workers` processes flying `episodes` again at once, their recorded actions
    replayed (each process its contiguous share, as the rollout workers had them, after a warm-up
    with its first): the env work of a training iteration without the policy or the learner."""
    shares = [[episodes[i] for i in s] for s in worker_shares(len(episodes), workers) if s]
    work = [([sh[0].seed] + [e.seed for e in sh], [sh[0].actions] + [e.actions for e in sh], 0) for sh in shares]
    return {**_sum_of_rates(cfg, work), "episodes": len(episodes)}
