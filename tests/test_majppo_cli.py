"""The console script end to end, in subprocesses: train, SIGINT, resume, eval; config errors."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from majppo.evaluate import evaluate, format_table
from majppo.toy import ToyFormationEnv
from majppo_helpers import TOY, read_rows

CLI = [sys.executable, "-m", "majppo.cli"]


def _sets(*extra):
    return [a for kv in TOY + list(extra) for a in ("--set", kv)]


def _wait_for_rows(metrics: Path, lines: int) -> None:
    """Wait for the run to get going (generous on a loaded machine)."""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (metrics.exists() and len(metrics.read_text().splitlines()) >= lines):
        time.sleep(0.05)


def test_cli_train_interrupt_resume_eval(tmp_path):
    run = tmp_path / "run"
    cmd = (
        CLI
        + [
            "train",
            "--out",
            str(run),
            "--config",
            str(Path(__file__).parents[1] / "configs/train/toy.yaml"),
            "--seed",
            "3",
            "--no-progress",
        ]
        + _sets("train.iterations=200", "train.checkpoint_every=100", "train.rollout=process")
    )
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    metrics = run / "metrics.csv"
    _wait_for_rows(metrics, 3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "checkpoint written" in out
    ck = torch.load(run / "checkpoints/last.pt", weights_only=False)
    n = len(read_rows(metrics))
    assert ck["iteration"] == n >= 2  # the interrupted iteration was finished, logged and saved
    r = subprocess.run(
        CLI + ["train", "--out", str(run), "--resume", "--no-progress", "--set", f"train.iterations={n + 1}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    rows = read_rows(metrics)
    assert [int(x["iteration"]) for x in rows] == list(range(1, n + 2))
    assert (run / "config.yaml").exists() and any((run / "tb").iterdir())
    js = tmp_path / "eval.json"
    r = subprocess.run(
        CLI + ["eval", "--run", str(run), "--episodes", "3", "--seed", "11", "--json", str(js)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    for key in ("return", "E_d", "E_x", "collision", "success"):
        assert key in r.stdout
    summary = json.loads(js.read_text())
    assert summary["seeds"] == [11, 12, 13] and len(summary["episodes"]["return"]) == 3
    # evaluation is deterministic: the same seeds give the same numbers
    r2 = subprocess.run(
        CLI + ["eval", "--run", str(run), "--episodes", "3", "--seed", "11"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r2.stdout == r.stdout


def test_cli_config_error_stops_before_the_run(tmp_path):
    r = subprocess.run(
        CLI
        + [
            "train",
            "--out",
            str(tmp_path / "x"),
            "--config",
            str(Path(__file__).parents[1] / "configs/train/toy.yaml"),
            "--set",
            "ppo.lrr=1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "ppo.lrr: unknown key; known keys in ppo:" in r.stderr
    assert not (tmp_path / "x").exists()


def test_programmatic_evaluate_with_a_scripted_policy():
    def go_east(obs):  # full throttle towards the target line
        return {a: [0.5, 0.0, 1.0] for a in obs}

    def stand_still(obs):
        return {a: [0.0, 0.0, 0.0] for a in obs}

    seeds = range(5)
    east = evaluate(go_east, ToyFormationEnv, seeds)
    still = evaluate(stand_still, ToyFormationEnv, seeds)
    assert len(east["return"]) == 5 and set(east) >= {"return", "ep_len", "E_d", "E_x", "collision", "success"}
    assert min(east["return"]) > max(still["return"])
    table = format_table(east)
    assert "E_x" in table and "mean" in table


def test_sigterm_checkpoints_and_exits(tmp_path):
    run = tmp_path / "run"
    p = subprocess.Popen(
        CLI
        + [
            "train",
            "--out",
            str(run),
            "--no-progress",
            "--config",
            str(Path(__file__).parents[1] / "configs/train/toy.yaml"),
        ]
        + _sets("train.iterations=500", "train.checkpoint_every=1000"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    metrics = run / "metrics.csv"
    _wait_for_rows(metrics, 2)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    ck = torch.load(run / "checkpoints/last.pt", weights_only=False)
    assert ck["iteration"] == len(read_rows(metrics)) >= 1


def test_play_episode_returns_length_metrics_and_calls_back():
    from majppo.episode import RandomPolicy, play_episode

    env = ToyFormationEnv(episode_len=7)
    seen, rewards = [], []

    def on_step(t, e, obs, rew, infos):
        assert e is env and set(obs) == set(env.possible_agents)
        seen.append(t)
        rewards.append(rew)

    policy = RandomPolicy(env, seed=3)
    ep = play_episode(env, policy, 5, on_step=on_step)
    assert ep.seed == 5 and ep.length == 7 and seen == list(range(8)) and rewards[0] == {}
    assert list(ep.returns) == list(env.possible_agents)
    for a in env.possible_agents:
        assert ep.returns[a] == sum(float(r[a]) for r in rewards[1:])
    assert ep.total_return == sum(ep.returns.values())
    assert set(ep.metrics) >= {"E_d", "E_x", "collision", "success"} and ep.end == "truncated"
    again = play_episode(env, RandomPolicy(env, seed=3), 5)  # seeded: the same episode
    assert again.returns == ep.returns and again.metrics == ep.metrics


def test_rollout_throughput_plays_every_episode():
    from majppo.bench import rollout_throughput
    from majppo_helpers import toy_config

    r = rollout_throughput(toy_config(), episodes=5, n_envs=2)
    assert r["bare_env_steps"] == r["policy_env_steps"] == 5 * 20 and r["ratio"] > 0


def test_replayed_actions_fly_the_recorded_episode_again_bit_for_bit():
    from majppo.bench import ReplayedActions, replay_throughput
    from majppo.episode import play_episode
    from majppo.policy import ActorBundle, EnvSpec
    from majppo.rollout import EnvFactory, EpisodeSpec, InlineBackend
    from majppo_helpers import toy_config

    cfg = toy_config()
    with InlineBackend(cfg) as backend:
        env = EnvFactory.from_config(cfg.env)()
        weights = ActorBundle(cfg, EnvSpec.from_env(env)).get_weights()
        recorded = backend.collect(weights, [EpisodeSpec(k, 40 + k) for k in range(3)])
    for ep in recorded:
        rewards = []

        def keep(t, e, obs, r, infos, rewards=rewards):
            if t:
                rewards.append([r[a] for a in env.possible_agents])

        again = play_episode(env, ReplayedActions(env, ep.actions), ep.seed, on_step=keep)
        assert again.length == ep.length
        np.testing.assert_array_equal(np.asarray(rewards, np.float32), ep.rewards)  # every step's, to the bit
    r = replay_throughput(cfg, recorded, workers=2)  # 3 episodes: 2 and 1
    assert r["steps"] == sum(ep.length for ep in recorded) and r["workers"] == 2 and r["steps_per_s"] > 0


def test_bare_env_throughput_sums_its_workers_rates():
    from majppo.bench import bare_env_throughput
    from majppo_helpers import toy_config

    r = bare_env_throughput(toy_config(), workers=2, episodes=2)
    assert r["steps"] == 2 * 2 * 20 and r["steps_per_s"] > 0  # timed: 2 episodes a worker, after its warm-up
