"""The paper's single-UAV task (section 6.2) trained by the multi-agent trainer as a one-agent task:
both control modes, deterministic; its episode metrics; the study grid that compares them."""

import json
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from jsbsim_env import UAVNavigationEnv, single_uav
from majppo.config import load_config
from majppo_helpers import train_twice

ROOT = Path(__file__).parents[1]
SCENARIO = ROOT / "configs/scenario/single.yaml"
SMALL = [
    "train.iterations=2",
    "train.episodes_per_iteration=4",
    "train.eval_episodes=2",
    "train.checkpoint_every=1",
    "train.rollout=inline",
    "ppo.minibatch_size=40",
]
MODES = {"attitude": [], "surface": ["env.overrides.control=surface", "env.overrides.episode_steps=100"]}


def test_one_agent_adapter_passes_the_parallel_api_test():
    parallel_api_test(single_uav("attitude", config=SCENARIO, episode_steps=20), num_cycles=40)
    parallel_api_test(single_uav("surface", config=SCENARIO), num_cycles=120)


def test_episode_metrics_name_the_closest_approach_and_the_outcome():
    env = UAVNavigationEnv("attitude", config=SCENARIO, episode_steps=20)
    env.reset(seed=3)
    s, track = env.scenario, [env._x[0:3].copy()]
    cmd = np.array([0.05, 0.0, 0.6])
    for _ in range(20):
        _, _, terminated, truncated, info = env.step(cmd)
        track.append(env._x[0:3].copy())
        if terminated or truncated:
            break

    def to_segment(a, b, c):  # distance from c to the segment a-b
        t = np.clip((c - a) @ (b - a) / max((b - a) @ (b - a), 1e-12), 0.0, 1.0)
        return float(np.linalg.norm(a + t * (b - a) - c))

    closest = min(to_segment(a, b, s.target_position) for a, b in zip(track, track[1:], strict=False))
    m = info["episode_metrics"]
    assert truncated and m["crash"] == 0.0
    assert m["min_distance"] == pytest.approx(closest)
    assert m["min_distance"] < min(np.linalg.norm(p - s.target_position) for p in track)  # between the steps
    assert m["final_distance"] == pytest.approx(np.linalg.norm(track[-1] - s.target_position))
    assert m["success"] == float(closest <= s.success_distance)
    assert m["E_h"] > 0 and m["E_v"] > 0
    # a dive into the ground: a crash, never a success
    env.reset(seed=3)
    for _ in range(20):
        _, _, terminated, _, info = env.step(np.array([-0.5, 0.0, 1.0]))
        if terminated:
            break
    assert terminated and info["episode_metrics"]["crash"] == 1.0 and info["episode_metrics"]["success"] == 0.0


@pytest.mark.parametrize("mode", list(MODES))
def test_both_control_modes_train_deterministically(mode, tmp_path):
    cfg = load_config(ROOT / "configs/train/single.yaml", SMALL + MODES[mode] + ["train.seed=4"])
    runs = train_twice(cfg, tmp_path)
    assert runs[0] == runs[1] and len(runs[0]) == 2
    steps = {"attitude": 20, "surface": 100}[mode]
    assert float(runs[0][0]["ep_len"]) <= steps and {"success", "final_distance", "crash"} <= set(runs[0][0])


def test_the_single_study_compares_the_methods_on_training_episodes(tmp_path):
    from majppo import study

    grid = study.load_grid(ROOT / "configs/study/single.yaml")
    grid.update(seeds=[1], validation={"seed": 5000, "episodes": 2}, test={"seed": 1000, "episodes": 2})
    grid["rows"] = {r: sets + SMALL for r, sets in grid["rows"].items()}
    path = tmp_path / "single.yaml"
    path.write_text(json.dumps(grid))  # JSON is YAML
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(path), "--out", str(out), "--results", str(res)]) == 0
    r = json.loads((res / "single.json").read_text())
    assert set(r["rows"]) == {"attitude", "surface"}
    for row in r["rows"].values():
        assert len(row["training"]["episodes_to_success"]["per_seed"]) == 1
        assert {"success", "final_distance", "min_distance", "crash"} <= set(row["test"])
    assert set(r["comparisons"]["test"]["attitude > surface"]) <= set(grid["table"])
    table = (res / "single.md").read_text()
    assert table.startswith("| row | seeds | success | final_distance") and "attitude > surface" in table
    x, y = study.learning_curves(["surface"], out / "single", "success", "episodes")["surface"]
    assert list(x) == [0, 4, 8] and y.shape == (1, 3)  # the initial policy and 2 iterations of 4 episodes
