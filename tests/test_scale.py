"""Teams and fields beyond the paper's: an observation of the nearest UAVs and obstacles keeps its
size, and the large configuration trains from its YAML file alone."""

from pathlib import Path

import numpy as np
import pytest

from jsbsim_env import FormationEnv
from jsbsim_env.baselines.policies import ScriptedPolicy
from majppo.config import load_config
from majppo.policy import ActorBundle, EnvSpec
from majppo.rollout import EnvFactory
from majppo_helpers import train_twice

ROOT = Path(__file__).parents[1]
MISSION = "configs/scenario/mission.yaml"
NEAREST = {"observation__nearest_uavs": 3, "observation__nearest_obstacles": 4}
RANGE = {"observation__obstacle_sensor": "range", "observation__obstacle_order": "range"}  # the paper's sensor


def test_nearest_uavs_and_obstacles_fix_the_observation_size():
    sizes = {
        (n, m): FormationEnv(MISSION, num_uavs=n, num_obstacles=m, **NEAREST).observation_layout.size
        for n, m in ((4, 6), (8, 16), (24, 96))
    }
    assert len(set(sizes.values())) == 1
    # every other UAV and obstacle seen (0) is the mission's observation, which grows
    assert FormationEnv(MISSION, num_uavs=8).observation_layout.size > FormationEnv(MISSION).observation_layout.size


def test_the_nearest_are_seen_nearest_first_in_others_relative_and_the_range_sensor():
    env = FormationEnv(MISSION, num_uavs=6, num_obstacles=8, **RANGE, **NEAREST)
    obs, _ = env.reset(seed=2)
    sl, pos = env.observation_layout.slices, env.task.pos[0]
    for i, a in enumerate(env.possible_agents):
        d = np.linalg.norm(pos - pos[i], axis=1)
        d[i] = np.inf
        nearest = np.argsort(d)[:3]
        np.testing.assert_allclose(obs[a][sl["others"]].reshape(3, 3), pos[nearest], rtol=1e-6)
        rel = obs[a][sl["relative"]].reshape(3, 3)
        np.testing.assert_allclose(np.linalg.norm(rel, axis=1), d[nearest], rtol=1e-5)
        ranges = np.clip(env.task.obs_dist[0, i], 0.0, env.scenario.d_detection)
        np.testing.assert_allclose(obs[a][sl["obstacle_range"]], np.sort(ranges)[:4], rtol=1e-6)


def test_bad_neighbourhoods_are_named_and_the_baseline_needs_every_uav():
    with pytest.raises(ValueError, match=r"observation.nearest_uavs: expected an integer in \[0, 2\]"):
        FormationEnv(MISSION, observation__nearest_uavs=3)
    with pytest.raises(ValueError, match="observation.nearest_obstacles"):
        FormationEnv(MISSION, observation__nearest_obstacles=-1)
    with pytest.raises(ValueError, match="ScriptedPolicy reads every UAV"):
        ScriptedPolicy(FormationEnv(MISSION, num_uavs=6, **RANGE, **NEAREST))
    # the baseline flies beside a learner that sees the nearest only (its own observation)
    env = FormationEnv(MISSION, num_uavs=6, **{**NEAREST, **ScriptedPolicy.ENV_OVERRIDES})
    assert ScriptedPolicy(env).N == 6


def test_without_agent_id_the_shared_networks_do_not_grow_with_the_team():
    counts = set()
    for n in (4, 8, 24):
        cfg = load_config(ROOT / "configs/train/large.yaml", [f"env.overrides.num_uavs={n}"])
        env = EnvFactory.from_config(cfg.env)()
        bundle = ActorBundle(cfg, EnvSpec.from_env(env))
        counts.add(sum(p.numel() for p in bundle.actors.parameters()))
        env.close()
    assert len(counts) == 1
    cfg = load_config(ROOT / "configs/train/large.yaml", ["algo.agent_id=true"])
    env = EnvFactory.from_config(cfg.env)()
    assert ActorBundle(cfg, EnvSpec.from_env(env)).id_dim == 8


def test_the_large_configuration_trains_from_its_file_alone(tmp_path):
    small = ["train.iterations=2", "train.episodes_per_iteration=2", "train.eval_episodes=1", "train.rollout=inline"]
    cfg = load_config(ROOT / "configs/train/large.yaml", small + ["ppo.minibatch_size=200"])
    runs = train_twice(cfg, tmp_path)
    assert runs[0] == runs[1] and len(runs[0]) == 2
    assert np.isfinite(float(runs[0][-1]["return"]))
