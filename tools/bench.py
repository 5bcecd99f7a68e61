#!/usr/bin/env python
"""Benchmarks, measured in one run on one core, reported as costs and ratios.

    python tools/bench.py [--json FILE|-] [--quick] [--only SECTION ...] [--no-pin] [--figure PNG]

The machine is shared and noisy: every figure is the best of several interleaved repeats, and the
ratios compare costs measured in the same run.
"""

import os

# One core, one thread: set before numpy loads its BLAS.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from jsbsim_env import UAV, trim  # noqa: E402
from jsbsim_env.simulation.jsbsim_backend import UNUSED_MODELS  # noqa: E402
from jsbsim_env.simulation.trim import trim_state  # noqa: E402
from majppo import cli_io  # noqa: E402
from majppo.episode import play_episode  # noqa: E402
from majppo.machine import machine_name  # noqa: E402

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "train"


def machine(pinned_core: int | None = None) -> dict:
    """What the figures were measured on (and the core pin_one_core() returned); changes nothing."""
    from majppo.machine import machine as described

    return {**described(), "pinned_core": pinned_core}


def pin_one_core() -> int | None:
    """Pin this process to its last allowed core (single-core figures, less scheduler noise); returns
    the core, or None where affinity is not supported."""
    try:
        core = sorted(os.sched_getaffinity(0))[-1]
        os.sched_setaffinity(0, {core})
        return core
    except (AttributeError, OSError):
        return None


def best_per_call(fns: dict, calls: int, repeats: int) -> dict:
    """Seconds per call of each function: the best of `repeats` interleaved rounds of `calls` calls."""
    best = {k: float("inf") for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            t = time.perf_counter()
            for _ in range(calls):
                fn()
            best[k] = min(best[k], (time.perf_counter() - t) / calls)
    return best


def bench_uav(quick: bool) -> dict:
    tr = trim(40.0, backend="ode")
    x0 = trim_state(40.0, tr["alpha"])
    cmd = np.array([tr["theta"], 0.0, tr["throttle"]])
    surf = np.array([tr["elevator"], 0.0, 0.0, tr["throttle"]])

    open_loop, closed_loop, all_models = UAV("jsbsim"), UAV("jsbsim"), UAV("jsbsim")
    for model in UNUSED_MODELS:  # the frame as it was before the backend switched them off
        all_models.fdms[0][f"simulation/models/{model}/enabled"] = 1
    for uav in (open_loop, closed_loop, all_models):
        uav.reset(x0)
    open_loop.step_surfaces(surf, seconds=0.5)
    closed_loop.step_attitude(cmd, seconds=0.5)  # engages the autopilot channels
    all_models.step_attitude(cmd, seconds=0.5)
    f_open, f_closed, f_all = open_loop.fdms[0].run, closed_loop.fdms[0].run, all_models.fdms[0].run

    def frames(run):
        return lambda: [run() for _ in range(60)]

    # JSBSim and the compiled reference model interleaved: per agent step, the latter at a batch of 1 and 3
    step = _flyer(UAV("jsbsim"), x0, cmd)
    gusty = _flyer(UAV("jsbsim"), x0, cmd, gusts=True)
    compiled = {n: _flyer(UAV("ode_numba", batch=n), np.tile(x0, (n, 1)), np.tile(cmd, (n, 1))) for n in (1, 3)}
    compiled_gusty = _flyer(UAV("ode_numba"), x0, cmd, gusts=True)
    calls, repeats = (20, 5) if quick else (100, 15)
    t = best_per_call(
        {
            "frames_open": frames(f_open),
            "frames_ap": frames(f_closed),
            "frames_all_models": frames(f_all),
            "step": step,
            "step_gusts": gusty,
            "numba_1": compiled[1],
            "numba_3": compiled[3],
            "numba_gusts": compiled_gusty,
        },
        calls,
        repeats,
    )
    out = {
        "jsbsim_frame_us_without_autopilot": t["frames_open"] / 60 * 1e6,
        "jsbsim_frame_us_with_autopilot": t["frames_ap"] / 60 * 1e6,
        "jsbsim_frame_us_with_autopilot_every_model_on": t["frames_all_models"] / 60 * 1e6,
        "jsbsim_frame_unused_models_off_over_on": t["frames_ap"] / t["frames_all_models"],
        "jsbsim_step_attitude_us": t["step"] * 1e6,
        "step_attitude_over_60_frames": t["step"] / t["frames_ap"],
        "jsbsim_agent_steps_per_s": 1.0 / t["step"],
        "jsbsim_step_in_gusts_over_calm": t["step_gusts"] / t["step"],
        "ode_numba_step_in_gusts_over_calm": t["numba_gusts"] / t["numba_1"],
    }
    for n in (1, 3):
        out[f"ode_numba_agent_steps_per_s_batch_{n}"] = n / t[f"numba_{n}"]
        out[f"ode_numba_over_jsbsim_agent_steps_batch_{n}"] = t["step"] * n / t[f"numba_{n}"]
    for n in (1, 64, 1024):
        out[f"ode_agent_steps_per_s_batch_{n}"] = _ode_agent_steps_per_s(n, x0, cmd, quick)
    return out


def _flyer(uav, x0, cmd, gusts: bool = False):
    """One attitude step of `uav` a call, back to x0 now and then (never leaves the envelope); with
    gusts, in moderate Dryden gusts (the same sequence from every restart)."""
    seq = None
    if gusts:
        from jsbsim_env.simulation.wind import DrydenGusts

        seq = DrydenGusts("moderate", "low", 40.0, uav.dt).sample(
            np.random.default_rng(0), uav.n, round(202 * uav.sim_hz)
        )

    def start():
        if seq is not None:
            uav.set_wind(np.zeros((uav.n, 3)) if uav.batched else np.zeros(3), seq if uav.batched else seq[0])
        uav.reset(x0)

    start()
    uav.step_attitude(cmd, seconds=0.5)  # outside the timing: engages JSBSim's autopilot, compiles numba's kernel

    def step():
        uav.step_attitude(cmd, seconds=0.5)
        if uav.sim_time > 200:
            start()

    return step


def _ode_agent_steps_per_s(n: int, x0, cmd, quick: bool) -> float:
    ode = UAV("ode", batch=n)
    x = np.tile(x0, (n, 1))
    c = np.tile(cmd, (n, 1))
    ode.reset(x)
    reps = max(1, (2 if quick else 5) * 64 // n)
    dt = best_per_call({"s": lambda: ode.step_attitude(c, seconds=0.5)}, reps, 3)["s"]
    return n / dt


def bench_env(quick: bool) -> dict:
    out = {}
    for backend in ("jsbsim", "ode"):
        out.update(_env_figures(backend, quick))
    return out


def _env_figures(backend: str, quick: bool) -> dict:
    from jsbsim_env import FormationEnv

    out = {}
    calls, repeats = (10, 3) if quick else (50, 10)
    env = FormationEnv(backend=backend)
    acts = {a: np.array([0.05, 0.0, 0.53], dtype=np.float32) for a in env.possible_agents}
    fns = {"step": _stepper(env, acts)}
    if backend == "jsbsim":
        raw = FormationEnv(backend="jsbsim")
        raw.reset(seed=0)
        raw.step(acts)  # engages the autopilots
        runs = [f.run for f in raw.uav.fdms]
        fns["frames"] = lambda: [run() for run in runs for _ in range(60)]
        # the mission's learner env, whose actions correct the scripted baseline's, against the plain one
        zero = {a: np.zeros(3, dtype=np.float32) for a in env.possible_agents}
        fns["mission"] = _stepper(FormationEnv("mission"), acts)
        fns["prior"] = _stepper(FormationEnv("mission", action__prior="scripted"), zero)
        fns["numba"] = _stepper(FormationEnv(backend="ode_numba"), acts)
    t = best_per_call(fns, calls, repeats)
    out[f"{backend}_env_steps_per_s"] = 1.0 / t["step"]
    if backend == "jsbsim":
        out["jsbsim_env_step_over_raw_frames"] = t["step"] / t["frames"]
        out["mission_step_with_scripted_prior_over_without"] = t["prior"] / t["mission"]
        e = best_per_call(_prior_episodes(range(2 if quick else 4)), 1, 3 if quick else 7)
        out["mission_episodes_with_scripted_prior_over_replayed"] = e["prior"] / e["replayed"]
        out["ode_numba_env_steps_per_s"] = 1.0 / t["numba"]
        out["ode_numba_env_steps_over_jsbsim"] = t["step"] / t["numba"]
    out[f"{backend}_reset_ms"] = best_per_call({"r": lambda: env.reset(seed=1)}, 5, repeats)["r"] * 1e3
    return out


def _prior_episodes(seeds) -> dict:
    """Whole mission episodes with the scripted prior (no correction), and the same episodes' commands
    replayed in the env without it: the same flight, so the ratio is the prior's cost over a rollout,
    including the steps where it localises obstacles (the step figure above takes the best steps)."""
    from jsbsim_env import FormationEnv
    from majppo.bench import ReplayedActions
    from majppo.episode import play_episode

    prior, plain = FormationEnv("mission", action__prior="scripted"), FormationEnv("mission")
    zero = {a: np.zeros(3, dtype=np.float32) for a in prior.possible_agents}

    def no_correction(obs):
        return zero

    flown = []  # (seed, the prior's commands: one (steps, 3) array per UAV)
    for s in seeds:
        cmds = []  # the command for the coming step, after the reset and every step (the last not flown)
        play_episode(prior, no_correction, s, on_step=lambda t, env, *_, c=cmds: c.append(env.prior_command))
        flown.append((s, list(np.stack(cmds[:-1], axis=1).astype(np.float32))))
    return {
        "prior": lambda: [play_episode(prior, no_correction, s) for s, _ in flown],
        "replayed": lambda: [play_episode(plain, ReplayedActions(plain, a), s) for s, a in flown],
    }


def _stepper(env, acts):
    """One env step a call, a new episode (the next seed) when one ends."""
    seed = [0]
    env.reset(seed=0)

    def step():
        if not env.agents:
            seed[0] += 1
            env.reset(seed=seed[0])
        env.step(acts)

    return step


def bench_train(quick: bool) -> dict:
    from majppo import bench as mb
    from majppo.config import load_config

    # The rollout ratio is measured in one process on the pinned core; a training iteration uses
    # every core (workers = CPU count), so the pin is lifted for it.
    quick_cfg = load_config(CONFIGS / "quick.yaml")
    paper_cfg = load_config(CONFIGS / "paper.yaml")
    r = mb.rollout_throughput(quick_cfg, episodes=10 if quick else 20)
    pinned = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    if pinned is not None:
        os.sched_setaffinity(0, range(os.cpu_count()))
    workers = os.cpu_count()
    try:
        it = mb.seconds_per_iteration(paper_cfg, iterations=2 if quick else 4, workers=workers)
        # end to end: a training run's env steps/s against the bare env's on the same cores
        efficiency = {}
        for name in ("quick", "mission"):
            cfg = load_config(CONFIGS / f"{name}.yaml")
            run = mb.seconds_per_iteration(cfg, iterations=2 if quick else 4, workers=workers)
            bare = mb.bare_env_throughput(cfg, workers, episodes=5 if quick else 20)
            replay = mb.replay_throughput(cfg, run["episodes"], workers)  # the last iteration's episodes
            efficiency[f"{name}_training_steps_per_s"] = run["steps_per_s"]
            efficiency[f"{name}_bare_env_steps_per_s"] = bare["steps_per_s"]
            efficiency[f"{name}_training_over_bare_env"] = run["steps_per_s"] / bare["steps_per_s"]
            efficiency[f"{name}_replayed_env_steps_per_s"] = replay["steps_per_s"]
            efficiency[f"{name}_training_over_replayed_env"] = run["steps_per_s"] / replay["steps_per_s"]
            efficiency[f"{name}_update_share"] = run["update_s"] / (run["collect_s"] + run["update_s"])
    finally:
        if pinned is not None:
            os.sched_setaffinity(0, pinned)
    return {
        **efficiency,
        "rollout_policy_over_bare_env": r["ratio"],
        "rollout_policy_steps_per_s": r["policy_steps_per_s"],
        "rollout_bare_steps_per_s": r["bare_steps_per_s"],
        "paper_iteration_s": it["seconds_per_iteration"],
        "paper_iteration_collect_s": it["collect_s"],
        "paper_iteration_update_s": it["update_s"],
        "workers": float(os.cpu_count()),
    }


def _cruise_episodes(env, seeds) -> None:
    cmd = np.array([0.05, 0.0, 0.6])
    actions = {a: cmd for a in env.possible_agents}
    for seed in seeds:
        play_episode(env, lambda obs: actions, seed)


def recording_overhead(
    episodes: int = 10, repeats: int = 3, backend: str = "jsbsim", details: bool = False, **overrides
):
    """Ratio of the wall time of `episodes` episodes recorded to an .rrd file (in a temporary
    directory) to the time of the same episodes unrecorded: the best of `repeats` interleaved rounds
    on the same seeds. A recorded round includes everything recording costs: the buffering, sending
    each episode, and ``close()`` (the blueprint, the flush to disk and the file's footer); the envs
    are built and warmed up outside the timed region. ``details=True`` returns a dict with the wall
    and CPU (all threads of the process, rerun's included) times of both and the close time."""
    import tempfile
    from pathlib import Path

    from jsbsim_env import FormationEnv
    from jsbsim_env.recording import RerunRecorder

    best = {
        "plain_s": float("inf"),
        "recorded_s": float("inf"),
        "plain_cpu_s": float("inf"),
        "recorded_cpu_s": float("inf"),
        "close_s": float("inf"),
    }
    with tempfile.TemporaryDirectory() as tmp:
        plain = FormationEnv(backend=backend, **overrides)
        rec = FormationEnv(backend=backend, render_mode="rerun", recording=Path(tmp) / "warm.rrd", **overrides)
        _cruise_episodes(plain, [0])  # warm up both: first JSBSim steps, rerun's first log calls and blueprint
        _cruise_episodes(rec, [0])
        rec.recorder.close()
        for k in range(repeats):
            rec.recorder = RerunRecorder(Path(tmp) / f"r{k}.rrd")  # a new file, the same warm env
            for env in (plain, rec):
                c, t = time.process_time(), time.perf_counter()
                _cruise_episodes(env, range(episodes))
                if env is rec:
                    t_close = time.perf_counter()
                    rec.recorder.close()
                    best["close_s"] = min(best["close_s"], time.perf_counter() - t_close)
                key = "recorded" if env is rec else "plain"
                best[key + "_s"] = min(best[key + "_s"], time.perf_counter() - t)
                best[key + "_cpu_s"] = min(best[key + "_cpu_s"], time.process_time() - c)
        rec.recorder = None
        rec.close()
        plain.close()
    ratio = best["recorded_s"] / best["plain_s"]
    if details:
        return {
            "ratio": ratio,
            "cpu_ratio": best["recorded_cpu_s"] / best["plain_cpu_s"],
            **best,
            "episodes": episodes,
            "repeats": repeats,
            "backend": backend,
        }
    return ratio


def bench_recording(quick: bool) -> dict:
    """Recording an episode for the rerun viewer: wall and CPU (all threads: rerun's too) of 10 JSBSim
    episodes recorded to an .rrd file over the same episodes unrecorded, close() included (its time
    apart); the requirement is ratio <= 1.10."""
    d = recording_overhead(episodes=3 if quick else 10, repeats=2 if quick else 3, details=True)
    return {k: float(d[k]) for k in ("ratio", "cpu_ratio", "plain_s", "recorded_s", "close_s")}


SCALE_N, SCALE_M = (3, 6, 12, 24), (6, 24, 96)


NEAREST = {"observation__nearest_uavs": 2, "observation__nearest_obstacles": 4}  # a fixed neighbourhood


def _scale_env(backend: str, n: int, m: int, **overrides):
    from jsbsim_env import FormationEnv

    # the learner's scenario; contact does not end the episode, so every episode runs its 50 steps
    return FormationEnv(
        "mission", backend=backend, num_uavs=n, num_obstacles=m, obstacle_contact_ends=False, **overrides
    )


def _scale_costs(n: int, m: int, quick: bool) -> dict:
    """Seconds per call of the env step (JSBSim, compiled ODE) and of its observation and reward."""
    jsb, fast = _scale_env("jsbsim", n, m), _scale_env("ode_numba", n, m)
    acts = {a: np.array([0.05, 0.0, 0.53], dtype=np.float32) for a in jsb.possible_agents}
    fns = {"jsbsim": _stepper(jsb, acts), "ode_numba": _stepper(fast, acts)}
    fns["observation"] = lambda: jsb._observations(jsb._view())
    fns["reward"] = lambda: (jsb._measure(), jsb._reward_parts())
    t = best_per_call(fns, *((5, 3) if quick else (20, 5)))
    jsb.close()
    fast.close()
    return t


def _update_cost(n: int, m: int, nearest: bool = False) -> float:
    """Seconds per sample of one PPO update (the mission learner, 10 epochs, no KL stop) on a batch
    of about 4,800 random samples: the better of two. nearest: the observation of the NEAREST UAVs
    and obstacles, and no agent id (configs/train/large.yaml's learner)."""
    import torch

    from majppo.algos import MultiAgentPPO
    from majppo.config import load_config
    from majppo.policy import EnvSpec
    from majppo.rollout import Episode

    env = _scale_env("ode_numba", n, m, **(NEAREST if nearest else {}))
    cfg = load_config(CONFIGS / "mission.yaml", ["ppo.target_kl=null"] + (["algo.agent_id=false"] if nearest else []))
    spec = EnvSpec.from_env(env)
    torch.manual_seed(0)
    learner = MultiAgentPPO(cfg, spec)
    rng = np.random.default_rng(0)
    T, k = 50, max(1, round(4800 / (50 * n)))
    episodes = [
        Episode(
            index=e,
            seed=e,
            obs=[rng.normal(size=(T, d)).astype(np.float32) for d in spec.obs_dims],
            actions=[rng.normal(scale=0.1, size=(T, 3)).astype(np.float32) for _ in range(n)],
            rewards=rng.normal(size=(T, n)).astype(np.float32),
            final_obs=[rng.normal(size=d).astype(np.float32) for d in spec.obs_dims],
            states=None,
            terminated=np.zeros(n, bool),
            metrics={},
        )
        for e in range(k)
    ]
    best = float("inf")
    for _ in range(2):  # the first also pays torch's warm-up
        t = time.perf_counter()
        learner.update(episodes)
        best = min(best, time.perf_counter() - t)
    return best / (k * T * n)


def _peak_memory_mb(n: int, m: int) -> float:
    """Peak resident memory of a 2-iteration training run in a fresh process (inline rollouts; Linux)."""
    import subprocess

    code = (
        "import tempfile\n"
        "from majppo.config import load_config\n"
        "from majppo.trainer import Trainer\n"
        f"cfg = load_config({str(CONFIGS / 'mission.yaml')!r}, ['env.backend=ode_numba', "
        f"'env.overrides.num_uavs={n}', 'env.overrides.num_obstacles={m}', 'train.iterations=2', "
        "'train.episodes_per_iteration=8', 'train.eval_episodes=1', 'train.rollout=inline'])\n"
        "with tempfile.TemporaryDirectory() as d:\n"
        "    t = Trainer(cfg, d, progress=False); t.train(); t.close()\n"
        "print(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1])\n"
    )  # VmHWM: this process image's high-water mark (ru_maxrss would keep the parent's across exec)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1]) / 1024.0  # kB


def _slope(x, y) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def bench_scale(quick: bool) -> dict:
    """Cost growth with the team (N UAVs, M = 6) and the field (M obstacles, N = 3): per-call costs
    of the env step on both backends, of the observation and the reward, of a PPO update per sample
    (of the full observation, and of a fixed neighbourhood: NEAREST), and peak training memory; with
    the fitted log-log exponent of each."""
    ns, ms = (SCALE_N[:2], SCALE_M[:2]) if quick else (SCALE_N, SCALE_M)
    points = sorted({(n, ms[0]) for n in ns} | {(ns[0], m) for m in ms})
    out, table = {}, {}
    for n, m in points:
        c = _scale_costs(n, m, quick)
        c["update_per_sample"] = _update_cost(n, m)
        c["update_per_sample_nearest"] = _update_cost(n, m, nearest=True)
        if not quick:
            c["peak_mb"] = _peak_memory_mb(n, m)
        table[(n, m)] = c
        for k, v in c.items():
            unit = "mb" if k == "peak_mb" else "us"
            out[f"N{n}_M{m}_{k}{'' if unit == 'mb' else '_us'}"] = v if unit == "mb" else v * 1e6
    for k in table[points[0]]:
        out[f"exponent_N_{k}"] = _slope(ns, [table[(n, ms[0])][k] for n in ns])
        out[f"exponent_M_{k}"] = _slope(ms, [table[(ns[0], m)][k] for m in ms])
    n_max = ns[-1]
    pair = table[(n_max, ms[0])]
    out[f"N{n_max}_observation_and_reward_over_jsbsim_step"] = (pair["observation"] + pair["reward"]) / pair["jsbsim"]
    return out


def scale_figure(figures: dict, path: str) -> None:
    """The scale section as log-log plots: cost against N (M = 6) and against M (N = 3)."""
    import re

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    costs: dict = {}
    for key, v in figures.items():
        hit = re.fullmatch(r"N(\d+)_M(\d+)_(\w+?)(_us)?", key)
        if hit and hit.group(3) != "peak_mb":
            costs.setdefault(hit.group(3), {})[(int(hit.group(1)), int(hit.group(2)))] = v
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), dpi=100)
    for ax, (axis, fixed) in zip(
        axes, (("N", min(m for _, m in costs["jsbsim"])), ("M", min(costs["jsbsim"])[0])), strict=True
    ):
        for name, pts in costs.items():
            xs = sorted(p for p in pts if (p[1] if axis == "N" else p[0]) == fixed)
            x = [p[0] if axis == "N" else p[1] for p in xs]
            slope = figures.get(f"exponent_{axis}_{name}", float("nan"))
            ax.loglog(x, [pts[p] for p in xs], "o-", label=f"{name} (exponent {slope:.2f})")
        ax.set_xlabel(f"{'UAVs N' if axis == 'N' else 'obstacles M'} ({'M' if axis == 'N' else 'N'} = {fixed})")
        ax.set_ylabel("cost per call (us; update: per sample)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


VECTOR_E = (1, 4, 16, 64, 256, 1024)


def bench_vector(quick: bool) -> dict:
    """The vector env (FormationVecEnv) on the mission scenario without the prior, N = 3, M = 6:
    its step against the bare kernel step of the same E x N aircraft with the same commands and
    against FormationEnv's on the same backend and core; on JSBSim, against its raw FDM frames;
    and the cost per env step as E grows."""
    from jsbsim_env import FormationEnv, FormationVecEnv

    E = 64 if quick else 256
    cmd = np.array([0.05, 0.0, 0.53])
    vec = FormationVecEnv("mission", num_envs=E, backend="ode_numba")
    vec.reset(seed=0)
    acts = np.broadcast_to(cmd, vec.action_space.shape)
    tr = trim(40.0, backend="ode")
    x0 = trim_state(40.0, tr["alpha"])
    kernel = _flyer(UAV("ode_numba", batch=E * 3), np.tile(x0, (E * 3, 1)), np.tile(cmd, (E * 3, 1)))
    one = FormationEnv("mission", backend="ode_numba")
    single = _stepper(one, {a: cmd.astype(np.float32) for a in one.possible_agents})
    js = FormationVecEnv("mission", num_envs=8 if quick else 32, backend="jsbsim")
    js.reset(seed=0)
    js_acts = np.broadcast_to(cmd, js.action_space.shape)
    js.step(js_acts)  # engages the autopilots
    runs = [f.run for f in js.task.uav.fdms]
    calls, repeats = (5, 3) if quick else (20, 7)
    t = best_per_call(
        {
            "vec": lambda: vec.step(acts),
            "kernel": kernel,
            "single": single,
            "jsbsim_vec": lambda: js.step(js_acts),
            "jsbsim_frames": lambda: [run() for run in runs for _ in range(60)],
        },
        calls,
        repeats,
    )
    out = {
        "E": E,
        "vec_env_steps_per_s": E / t["vec"],
        "kernel_over_vec_step": t["kernel"] / t["vec"],
        "task_share_of_vec_step": 1.0 - t["kernel"] / t["vec"],
        "vec_over_formation_env_steps_per_s": t["single"] * E / t["vec"],
        "formation_env_steps_per_s": 1.0 / t["single"],
        "jsbsim_E": js.num_envs,
        "jsbsim_vec_step_over_raw_frames": t["jsbsim_vec"] / t["jsbsim_frames"],
    }
    for e in VECTOR_E[:4] if quick else VECTOR_E:
        env = FormationVecEnv("mission", num_envs=e, backend="ode_numba")
        env.reset(seed=0)
        a = np.broadcast_to(cmd, env.action_space.shape)
        env.step(a)
        n = max(2, (2 if quick else 8) * 256 // e)
        out[f"E{e}_us_per_env_step"] = best_per_call({"s": lambda env=env, a=a: env.step(a)}, n, 3)["s"] / e * 1e6
    return out


def bench_vector_train(quick: bool) -> dict:
    """configs/train/scratch.yaml (vector envs on the compiled model): a training run's env steps/s
    against the bare vector env's on the same cores, for 1 ... all cores (workers = cores)."""
    from majppo import bench as mb
    from majppo.config import load_config

    pinned = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    out = {}
    try:
        cores = os.cpu_count() or 1
        for w in sorted({1, cores}) if quick else range(1, cores + 1):
            if pinned is not None:
                os.sched_setaffinity(0, range(w))  # the run and its workers on w cores
            cfg = load_config(CONFIGS / "scratch.yaml", [f"train.episodes_per_iteration={w * 256}"])
            run = mb.seconds_per_iteration(cfg, iterations=2 if quick else 4, workers=w)
            bare = mb.bare_vector_throughput(cfg, w, steps=20 if quick else 50)
            out[f"cores{w}_training_env_steps_per_s"] = run["steps_per_s"]
            out[f"cores{w}_bare_vector_env_steps_per_s"] = bare["steps_per_s"]
            out[f"cores{w}_training_over_bare_vector_env"] = run["steps_per_s"] / bare["steps_per_s"]
            out[f"cores{w}_update_share"] = run["update_s"] / (run["collect_s"] + run["update_s"])
    finally:
        if pinned is not None:
            os.sched_setaffinity(0, pinned)
    return out


SECTIONS = {
    "uav": bench_uav,
    "env": bench_env,
    "vector": bench_vector,
    "vector_train": bench_vector_train,
    "train": bench_train,
    "recording": bench_recording,
    "scale": bench_scale,
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--json", metavar="FILE|-", help="also write the figures as JSON (- for stdout; the report then goes to stderr)"
    )
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    ap.add_argument("--only", choices=sorted(SECTIONS), nargs="+", help="run only these sections")
    ap.add_argument("--no-pin", action="store_true", help="do not pin the process to one core")
    ap.add_argument("--figure", metavar="PNG", help="with the scale section: its log-log plot")
    args = ap.parse_args(argv)
    try:
        cli_io.check_json_dest(args.json)  # before minutes of measuring
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    report = {"machine": machine(None if args.no_pin else pin_one_core())}
    for name, fn in SECTIONS.items():
        if args.only and name not in args.only:
            continue
        report[name] = fn(args.quick)
    m = report["machine"]
    out = cli_io.report_stream(args.json)
    print(f"machine: {machine_name(m)}, pinned to core {m['pinned_core']}, Python {m['python']}", file=out)
    for name, figures in report.items():
        if name == "machine":
            continue
        print(f"[{name}]", file=out)
        for k, v in figures.items():
            print(f"  {k:45s} {v:12.3f}", file=out)
    if args.figure and "scale" in report:
        scale_figure(report["scale"], args.figure)
    if args.json:
        cli_io.write_json(report, args.json)


if __name__ == "__main__":
    sys.exit(main())
