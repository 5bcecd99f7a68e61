"""The envs with the stock RL client libraries (issue 44): each failure a new user met, with the
real library. The clients are the optional extra `clients` (pyproject.toml); without it, skipped."""

from __future__ import annotations

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import jsbsim_env
from jsbsim_env import FormationEnv, UAVNavigationEnv, UnknownArgument, formation_v0
from jsbsim_env.resources import shipped_scenarios

FAST = "ode_numba"  # the compiled reference model: the slow pure-Python "ode" is tested by its own tests


# -- render modes -------------------------------------------------------------------------------
def test_sb3_builds_ppo_and_vec_envs_from_the_id():
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    model = sb3.PPO("MlpPolicy", "jsbsim_env/UAVNavigation-v0", n_steps=16, batch_size=16, n_epochs=1)
    model.learn(16)
    venv = make_vec_env("jsbsim_env/UAVNavigation-v0", n_envs=2)  # passes render_mode="rgb_array"
    venv.reset()
    frames = venv.get_images()
    assert len(frames) == 2 and frames[0].ndim == 3 and frames[0].dtype == np.uint8


@pytest.mark.parametrize("make", [lambda m: UAVNavigationEnv(render_mode=m), lambda m: FormationEnv(render_mode=m)])
def test_rgb_array_is_a_frame_and_no_mode_warns_and_returns_none(make):
    env = make("rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert make(None).render() is None
    assert any("render mode" in str(w.message) for w in caught)
    with pytest.raises(ValueError, match="render_mode 'ascii' is not supported"):
        make("ascii")


def test_pettingzoo_render_test_passes():
    from pettingzoo.test import render_test

    render_test(lambda render_mode=None: formation_v0.env(render_mode=render_mode, backend=FAST))


def test_record_video_writes_a_video(tmp_path):
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("jsbsim_env/UAVNavigationAttitude-v0", render_mode="rgb_array"), str(tmp_path))
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    assert list(tmp_path.glob("*.mp4"))


# -- pickling -----------------------------------------------------------------------------------
def _formation_steps(env, k, action):
    out = []
    for _ in range(k):
        obs, rew, *_ = env.step({a: action for a in env.agents})
        out.append((np.stack(list(obs.values())), np.array(list(rew.values()))))
    return out


@pytest.mark.parametrize("backend", ["jsbsim", FAST])
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copied_formation_env_continues_the_episode_identically(backend, how):
    env = FormationEnv(backend=backend, reward__variant="mission", wind__gusts="light")
    env.reset(seed=4)
    _formation_steps(env, 3, np.array([0.1, 0.05, 0.6], np.float32))
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    a = np.array([-0.05, 0.1, 0.4], np.float32)
    for (o1, r1), (o2, r2) in zip(_formation_steps(env, 4, a), _formation_steps(twin, 4, a), strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
    # and the generators go on alike: the next episodes are the same
    np.testing.assert_array_equal(env.reset()[0]["uav_0"], twin.reset()[0]["uav_0"])


@pytest.mark.parametrize("backend", ["jsbsim", FAST])
def test_a_pickled_navigation_env_continues_the_episode_identically(backend):
    env = UAVNavigationEnv("surface", backend=backend, unit_actions=True)
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.array([0.1, -0.2, 0.0, 0.5], np.float32))
    twin = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        a = env.action_space.sample()
        r1, r2 = env.step(a), twin.step(a)
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1:4] == r2[1:4]


def test_an_env_recording_to_rerun_refuses_to_pickle_by_name():
    env = FormationEnv(backend=FAST, render_mode="rerun")
    with pytest.raises(TypeError, match="render_mode='rerun' cannot be pickled"):
        pickle.dumps(env)


def test_supersuit_concatenates_copies_of_the_formation_env():
    ss = pytest.importorskip("supersuit")
    venv = ss.pettingzoo_env_to_vec_env_v1(formation_v0.parallel_env(backend="jsbsim"))
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="stable_baselines3")
    obs = venv.reset()
    assert obs.shape[0] == 2 * 3
    obs, rew, done, infos = venv.step(np.zeros((6, 3), np.float32))
    assert rew.shape == (6,) and np.isfinite(rew).all() and len(infos) == 6


# -- infos for the array clients --------------------------------------------------------------------
def test_array_infos_keep_their_keys_and_shapes_from_reset_to_the_last_step():
    env = formation_v0.parallel_env(backend=FAST, max_cycles=4)
    _, infos = env.reset(seed=0)
    layout = {k: np.shape(v) for k, v in infos["uav_0"].items()}
    assert {"reward_terminal", "distance_obstacles", "episode_success", "episode_valid"} <= set(layout)
    steps = 0
    while env.agents:
        _, rew, _, _, infos = env.step({a: np.zeros(3, np.float32) for a in env.agents})
        steps += 1
        for info in infos.values():
            assert {k: np.shape(v) for k, v in info.items()} == layout
            assert all(np.asarray(v).dtype.kind in "fb" for v in info.values())
        terms = sum(v for k, v in infos["uav_0"].items() if k.startswith("reward_"))
        assert rew["uav_0"] == pytest.approx(0.1 * terms)  # the client default reward_scale
    assert steps == 4 and infos["uav_0"]["episode_valid"] and not np.isnan(infos["uav_0"]["episode_E_h"])


def test_the_default_infos_are_still_the_rich_ones():
    env = FormationEnv(backend=FAST, episode_steps=1)
    _, infos = env.reset(seed=0)
    assert set(infos["uav_0"]) == {"distances"}
    _, _, _, _, infos = env.step({a: np.zeros(3, np.float32) for a in env.agents})
    assert {"reward_components", "episode_metrics", "termination"} <= set(infos["uav_0"])


@pytest.mark.parametrize("scenario", shipped_scenarios())
def test_torchrl_pettingzoo_wrapper_passes_check_env_specs(scenario):
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    env = PettingZooWrapper(formation_v0.parallel_env(config=scenario, backend=FAST), use_mask=False)
    check_env_specs(env)
    td = env.rollout(5)
    assert td["next", "uav", "reward"].shape[0] == 5


def test_torchrl_gym_env_builds_from_the_id():
    pytest.importorskip("torchrl")
    from torchrl.envs.libs.gym import GymEnv
    from torchrl.envs.utils import check_env_specs

    check_env_specs(GymEnv("jsbsim_env/UAVNavigation-v0"))  # probes frameskip=..., expects a TypeError


@pytest.mark.parametrize("make", [FormationEnv, UAVNavigationEnv, jsbsim_env.FormationVecEnv])
def test_an_unknown_keyword_argument_is_a_type_error_by_name(make):
    with pytest.raises(TypeError, match="frameskip: unknown key in scenario"):
        make(frameskip=4)
    with pytest.raises(UnknownArgument, match=r"wind.speedd: unknown key in wind"):
        make(wind__speedd=4)


# -- PettingZoo's layout, Gymnasium's ids ---------------------------------------------------------
def test_pettingzoo_module_tests_pass():
    from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test

    max_cycles_test(formation_v0)
    parallel_api_test(formation_v0.parallel_env(backend=FAST), num_cycles=30)
    parallel_seed_test(lambda: formation_v0.parallel_env(backend=FAST))
    api_test(formation_v0.env(backend=FAST), num_cycles=30)


@pytest.mark.parametrize(("id_", "steps", "dim"), [("Attitude", 50, 3), ("Surface", 100, 4)])
def test_an_id_per_control_mode_with_its_episode_length_and_unit_actions(id_, steps, dim):
    env = gym.make(f"jsbsim_env/UAVNavigation{id_}-v0")
    assert env.spec.max_episode_steps == steps
    box = env.action_space
    assert box.shape == (dim,) and (box.low == -1).all() and (box.high == 1).all()
    from gymnasium.utils.env_checker import check_env

    check_env(env.unwrapped, skip_render_check=False)


def test_unit_actions_map_onto_the_command_box():
    env = FormationEnv(backend=FAST, unit_actions=True)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({a: -np.ones(3, np.float32) for a in env.agents})
    np.testing.assert_allclose(infos["uav_0"]["command"], env.task.action_space.low)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({a: np.zeros(3, np.float32) for a in env.agents})
    box = env.task.action_space
    np.testing.assert_allclose(infos["uav_0"]["command"], (box.low + box.high) / 2, atol=1e-7)


def test_make_vec_builds_the_formation_vector_env():
    venv = gym.make_vec("jsbsim_env/Formation-v0", num_envs=3, backend=FAST)
    assert isinstance(venv.unwrapped, jsbsim_env.FormationVecEnv) and venv.num_envs == 3
    obs, _ = venv.reset(seed=0)
    assert obs.shape[:2] == (3, 3)
    sync = gym.make_vec("jsbsim_env/UAVNavigationAttitude-v0", num_envs=2, vectorization_mode="sync")
    assert sync.reset(seed=0)[0].shape == (2, 6)


def test_unit_observations_are_the_raw_ones_over_their_scales():
    raw, unit = UAVNavigationEnv(backend=FAST), UAVNavigationEnv(backend=FAST, unit_observations=True)
    o_raw, _ = raw.reset(seed=1)
    o_unit, _ = unit.reset(seed=1)
    L = np.linalg.norm(raw.scenario.target_position)
    V = raw.scenario.V_target
    np.testing.assert_allclose(o_unit, o_raw / np.array([L, L, L, V, V, V], np.float32), rtol=1e-6)
    assert unit.observation_space.contains(o_unit) and np.abs(o_unit).max() < 5


@pytest.mark.parametrize("id_", ["Attitude", "Surface"])
def test_sb3s_checker_has_no_warning_on_the_per_mode_ids(id_):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(f"jsbsim_env/UAVNavigation{id_}-v0").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    ours = [str(w.message) for w in caught if "stable_baselines3" in w.filename]
    assert not ours, ours
