"""FormationEnv and UAVNavigationEnv: APIs, determinism, rewards by hand, bad input, crashes."""

import dataclasses
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import jsbsim_env  # noqa: F401 - registers the Gymnasium id
from jsbsim_env import FormationEnv, ScenarioError, UAVNavigationEnv, load_scenario
from jsbsim_env.task import metrics, rewards
from jsbsim_env.task.scenario import Scenario

ROOT = Path(__file__).resolve().parent.parent
TRIM40 = np.array([0.0, 0.0, 0.53])  # level-ish flight at about 40 m/s


def fixed_actions(env, seed=0, steps=50):
    rng = np.random.default_rng(seed)
    return [
        {
            a: rng.uniform(env.action_space(a).low, env.action_space(a).high).astype(np.float32)
            for a in env.possible_agents
        }
        for _ in range(steps)
    ]


def run_episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [np.concatenate([obs[a] for a in env.possible_agents])]
    for act in actions:
        if not env.agents:
            break
        obs, rew, term, trunc, info = env.step(act)
        out.append(np.concatenate([obs[a] for a in env.possible_agents] + [[rew[a] for a in rew]]))
    return out


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"num_uavs": 5, "num_obstacles": 10},
        {"num_uavs": 2, "num_obstacles": 0},
        {"num_uavs": 1, "num_obstacles": 3, "backend": "ode"},
        {"config": "mission"},  # termination: own
        {"config": "mission", "action__prior": "scripted", "num_uavs": 1},  # actions correct the baseline
    ],
)
def test_parallel_api(kwargs):
    parallel_api_test(FormationEnv(**kwargs), num_cycles=60)


@pytest.mark.parametrize("control", ["attitude", "surface"])
def test_gymnasium_checker(control):
    env = gym.make("jsbsim_env/UAVNavigation-v0", control=control, render_mode="rerun")
    check_env(env.unwrapped)  # render check included: the rerun mode records to memory
    assert env.unwrapped.observation_space.shape == ((6,) if control == "attitude" else (12,))


@pytest.mark.parametrize("backend", ["jsbsim", "ode", "ode_numba"])
def test_same_seed_same_50_step_episode_fresh_and_reused(backend):
    env = FormationEnv(backend=backend)
    acts = fixed_actions(env, seed=3)
    first = run_episode(env, 7, acts)
    run_episode(env, 8, fixed_actions(env, seed=4))  # another episode in between
    again = run_episode(env, 7, acts)
    fresh = run_episode(FormationEnv(backend=backend), 7, acts)
    assert len(first) == 51
    for a, b, c in zip(first, again, fresh, strict=True):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    different = run_episode(env, 9, acts)
    assert not np.array_equal(first[0], different[0])


def test_observations_follow_the_paper_and_stay_in_the_space():
    env = FormationEnv()
    obs, _ = env.reset(seed=0)
    x = env.uav_states
    o = obs["uav_1"]
    assert o.shape == (6 + 3 * 2 + 6,) and o.dtype == np.float32
    np.testing.assert_allclose(o[:6], x[1, :6], rtol=1e-6)
    np.testing.assert_allclose(o[6:12], np.r_[x[0, :3], x[2, :3]], rtol=1e-6)
    d = np.linalg.norm(env.obstacles - x[1, :3], axis=1) - env.scenario.obstacle_radius
    np.testing.assert_allclose(o[12:], np.clip(d, 0, env.scenario.d_detection), rtol=1e-5)
    extra = FormationEnv(observation={"attitude": True, "heading": True, "time": True})
    o2, _ = extra.reset(seed=0)
    assert o2["uav_0"].shape == (18 + 5,) and extra.observation_space("uav_0").contains(o2["uav_0"])
    assert env.state().shape == env.state_space.shape and env.state_space.contains(env.state())


def test_bad_actions_name_the_agent_and_out_of_range_is_clipped():
    env = FormationEnv(backend="ode")
    env.reset(seed=0)
    good = {a: TRIM40.copy() for a in env.possible_agents}
    with pytest.raises(ValueError, match="uav_2"):
        env.step({k: v for k, v in good.items() if k != "uav_2"})
    with pytest.raises(ValueError, match="uav_1.*shape"):
        env.step({**good, "uav_1": np.zeros(2)})
    with pytest.raises(ValueError, match="uav_0.*finite"):
        env.step({**good, "uav_0": np.array([0.0, np.nan, 0.5])})
    a, b = FormationEnv(backend="ode"), FormationEnv(backend="ode")
    a.reset(seed=1)
    b.reset(seed=1)
    oa = a.step({k: np.array([3.0, -3.0, 7.0]) for k in good})[0]
    ob = b.step({k: np.array([0.5, -0.5, 1.0]) for k in good})[0]
    for k in good:
        np.testing.assert_array_equal(oa[k], ob[k])


def test_scenario_errors_name_the_key_and_range():
    with pytest.raises(ScenarioError, match="num_uavs.*range"):
        FormationEnv(num_uavs=0)
    with pytest.raises(ScenarioError, match="d_formm: unknown key"):
        load_scenario({"d_formm": 3})
    with pytest.raises(ScenarioError, match="reward.variant"):
        load_scenario({"reward": {"variant": "greedy"}})
    with pytest.raises(ScenarioError, match="reward.K"):
        load_scenario(reward__K=-1)
    with pytest.raises(ScenarioError, match=r"common_box.u"):
        load_scenario({"common_box": {**Scenario().common_box, "u": [40, 10]}})
    with pytest.raises(ScenarioError, match="agent_step"):
        load_scenario(agent_step=0.013)


def test_paper_yaml_is_the_default_scenario():
    def resolved(sc):
        return dataclasses.replace(sc, reward=sc.reward.resolved())

    assert resolved(load_scenario(ROOT / "configs" / "scenario" / "paper.yaml")) == resolved(load_scenario(None))
    assert load_scenario(ROOT / "configs" / "scenario" / "tracking.yaml").reward.resolved().navigation == "schedule"


# -- rewards and metrics against hand-computed values ------------------------------------------
POS = np.array([[990.0, 10.0, 205.0], [1000.0, -40.0, 195.0], [950.0, 30.0, 200.0]])


def test_eq10_13_navigation_and_single_attitude_reward():
    target = np.array([1000.0, 0.0, 200.0])
    np.testing.assert_allclose(rewards.r_navig(POS, target), [20.0, 40.0, 80.0])
    V = np.array([38.0, 40.0, 45.0])
    # -r_navig - 5 |h - 200| - 2 |V - 40|
    np.testing.assert_allclose(
        rewards.single_attitude(POS, V, target, 40.0, 5.0, 2.0), [-20 - 25 - 4, -40 - 25 - 0, -80 - 0 - 10]
    )


def test_eq11_single_surface_reward():
    x = np.array([[990.0, 10.0, 205.0, 30.0, 0.0, 40.0, 0.1, -0.2, 0.3, 0.01, -0.02, 0.03]])
    V = 50.0  # |(30, 0, 40)|
    expected = -(10 + 10) - 5 - 2.0 * abs(V - 40) - (0.1 + 0.2 + 0.3 + 0.01 + 0.02 + 0.03)
    np.testing.assert_allclose(rewards.single_surface(x, np.array([1000.0, 0.0, 200.0]), 40.0, 2.0), [expected])


def test_eq14_formation_reward_over_ordered_pairs():
    pos = np.array([[0.0, 0.0, 0.0], [30.0, 40.0, 0.0], [90.0, 120.0, 0.0]])  # d01 = 50, d02 = 150, d12 = 100
    d = rewards.pair_distances(pos)
    assert rewards.formation(d, 50.0) == pytest.approx(-2 * (0 + 100 + 50))


def test_eq15_obstacle_reward():
    dist = np.array([[250.0, 100.0, 0.0, -3.0, 200.0]])
    np.testing.assert_allclose(rewards.obstacle(dist, 50.0, 200.0, -1000.0), [[0.0, -0.5, -1000.0, -1000.0, -0.25]])
    c = np.array([[500.0, 0.0, 200.0]])
    np.testing.assert_allclose(rewards.obstacle_distances(np.array([[500.0, 30.0, 240.0]]), c, 20.0), [[30.0]])


def test_eq16_paper_reward_weights_its_terms():
    """rewards.paper: eq. (16)'s weighted terms, its single term eq. (13) (rewards.single_attitude)."""
    rc = load_scenario(None).reward.resolved()
    pos = np.array([[100.0, 20.0, 190.0], [130.0, 60.0, 200.0]])
    V, target = np.array([38.0, 41.0]), np.array([1000.0, 0.0, 200.0])
    obs = np.array([[30.0, 250.0], [0.0, 120.0]])
    parts = rewards.paper(pos, V, rewards.pair_distances(pos), obs, target, target, 40.0, 50.0, 200.0, rc)
    single = -(900 + 20) - 5.0 * 10 - 2.0 * 2, -(870 + 60) - 5.0 * 0 - 2.0 * 1  # eq. (13), eta_h 5, eta_v 2
    np.testing.assert_allclose(parts["single"], 0.5 * np.array(single) / 100)
    np.testing.assert_allclose(parts["formation"], 0.4 * -2 * (math.sqrt(30**2 + 40**2 + 10**2) - 50.0) / 100)
    np.testing.assert_allclose(parts["obstacle"], 0.1 * np.array([-50 / 30, -1000 - 50 / 120]) / 100)


def test_eq17_19_metrics():
    pos = np.array([[0.0, 0.0, 190.0], [30.0, 40.0, 200.0], [0.0, 80.0, 230.0]])
    d = rewards.pair_distances(pos)
    pairs = [math.dist(pos[i], pos[j]) for i, j in ((0, 1), (0, 2), (1, 2))]
    assert metrics.e_d(d, 50.0) == pytest.approx(sum(abs(p - 50.0) for p in pairs) / 3)
    assert metrics.e_h(pos[:, 2], 200.0) == pytest.approx((10 + 0 + 30) / 3)
    assert metrics.e_v(np.array([38.0, 41.0, 40.0]), 40.0) == pytest.approx(1.0)


def test_env_reward_is_eq16_of_its_own_state_and_metrics_sum_over_the_episode():
    env = FormationEnv(backend="ode")
    env.reset(seed=5)
    s = env.scenario
    e_d = [metrics.e_d(rewards.pair_distances(env.uav_states[:, :3]), s.d_form)]
    for _ in range(s.episode_steps):
        obs, rew, term, trunc, info = env.step({a: TRIM40 for a in env.possible_agents})
        x = env.uav_states
        pos, V = x[:, :3], np.linalg.norm(x[:, 3:6], axis=1)
        Rs = rewards.single_attitude(pos, V, s.target_position, s.V_target, 5.0, 2.0)
        Rf = rewards.formation(rewards.pair_distances(pos), s.d_form)
        Ro = rewards.obstacle(rewards.obstacle_distances(pos, env.obstacles, 20.0), 50.0, 200.0, -1000.0).sum(axis=1)
        expected = (0.5 * Rs + 0.4 * Rf + 0.1 * Ro) / 100.0  # eq. (16)
        np.testing.assert_allclose([rew[a] for a in env.possible_agents], expected, rtol=1e-12)
        e_d.append(metrics.e_d(rewards.pair_distances(pos), s.d_form))
        comps = info["uav_0"]["reward_components"]
        assert sum(comps.values()) == pytest.approx(rew["uav_0"])
    assert trunc["uav_0"] and not term["uav_0"] and env.agents == []
    assert info["uav_0"]["episode_metrics"]["E_d"] == pytest.approx(sum(e_d))  # t = 0 .. T


def test_tracking_variant_pays_nothing_for_arriving_early():
    ref = rewards.schedule_point(np.array([[0.0, 0.0, 200.0]]), np.array([1000.0, 0.0, 200.0]), 40.0, 10.0)
    np.testing.assert_allclose(ref, [[400.0, 0.0, 200.0]])
    env = FormationEnv(backend="ode", reward={"variant": "tracking"})
    assert env.reward_cfg.navigation == "schedule" and env.reward_cfg.contact_penalty == -100000.0


# -- terminations -------------------------------------------------------------------------------
def dive_into_the_ground(env, seed):
    """Return of an episode whose UAVs dive (and crash), and of one that flies level."""
    returns = {}
    for name, cmd in (("dive", np.array([-0.5, 0.0, 1.0])), ("level", np.array([0.05, 0.0, 0.53]))):
        env.reset(seed=seed)
        total, info = 0.0, None
        while env.agents:
            _, rew, term, trunc, info = env.step({a: cmd for a in env.agents})
            total += sum(rew.values())
        returns[name] = (total, info["uav_0"]["termination"], term["uav_0"])
    return returns


@pytest.mark.parametrize("backend", ["jsbsim", "ode"])
def test_crashing_early_never_pays(backend):
    env = FormationEnv(backend=backend, common_box={**Scenario().common_box, "h": [40.0, 45.0]})
    for seed in range(3):
        r = dive_into_the_ground(env, seed)
        assert r["dive"][2] and "ground contact" in r["dive"][1]
        assert r["level"][1] is None
        assert r["dive"][0] < r["level"][0], r


def test_uav_collision_ends_the_episode_with_its_reason():
    env = FormationEnv(backend="ode", min_separation=400.0)  # the start boxes are closer than that
    env.reset(seed=0)
    _, rew, term, _, info = env.step({a: TRIM40 for a in env.possible_agents})
    assert all(term.values()) and "collided" in info["uav_0"]["termination"]
    assert info["uav_0"]["episode_metrics"]["collision"] == 1.0 and env.agents == []
    assert info["uav_0"]["reward_components"]["terminal"] < 0


@pytest.mark.parametrize("backend", ["jsbsim", "ode"])
def test_diverging_uav_ends_the_episode_with_the_reason(backend, monkeypatch):
    """The backends raise SimulationDiverged (tested in test_backends); the env ends the episode."""
    from jsbsim_env import SimulationDiverged

    env = FormationEnv(backend=backend)
    env.reset(seed=0)
    env.step({a: TRIM40 for a in env.possible_agents})
    before = env.uav_states

    def diverge(cmds, seconds):
        x = before.copy()
        x[1] = np.nan
        raise SimulationDiverged(
            "simulation diverged at t=1.00 s: UAV 1: state is not finite", np.array([1]), x, ["state is not finite"]
        )

    monkeypatch.setattr(env.uav, "step_attitude", diverge)
    obs, rew, term, trunc, info = env.step({a: TRIM40 for a in env.possible_agents})
    assert all(term.values()) and "UAV 1: state is not finite" in info["uav_0"]["termination"]
    assert env.agents == [] and all(np.isfinite(r) for r in rew.values())
    assert all(env.observation_space(a).contains(o) for a, o in obs.items())
    np.testing.assert_array_equal(env.uav_states, before)  # the last valid state


def test_obstacle_contact_pays_the_penalty_and_counts_as_collision():
    env = FormationEnv(
        backend="ode",
        num_uavs=1,
        num_obstacles=1,
        obstacle_box={"pn": [60, 60], "pe": [0, 0], "h": [200, 200]},
        uav_boxes=[{"pn": [0, 0], "pe": [0, 0]}],
        common_box={
            **Scenario().common_box,
            "h": [200, 200],
            "u": [40, 40],
            "v": [0, 0],
            "w": [0, 0],
            **{k: [0, 0] for k in ("phi", "theta", "psi", "p", "q", "r")},
        },
    )
    env.reset(seed=0)
    contact = False
    while env.agents:
        _, rew, term, trunc, info = env.step({"uav_0": TRIM40})
        if info["uav_0"]["obstacle_contact"]:
            contact = True
            assert info["uav_0"]["reward_components"]["obstacle"] <= 0.1 * -1000 / 100
    assert contact and not term["uav_0"] and info["uav_0"]["episode_metrics"]["collision"] == 1.0


def test_single_uav_env_surface_order_and_crash():
    env = UAVNavigationEnv(control="surface", backend="ode")
    env.reset(seed=0)
    env.step(np.array([0.3, -0.1, 0.0, 0.5], dtype=np.float32))
    np.testing.assert_allclose(env.uav.surfaces, [-0.1, 0.3, 0.0, 0.5])  # [da, de, dr, dt] -> [de, da, dr, dt]
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, 0, np.inf, 0.5]))


def test_a_dropped_env_is_collected_with_its_fdms():
    import gc
    import weakref

    env = FormationEnv()
    env.observation_space("uav_0"), env.action_space("uav_0")  # the calls that once cached the env
    assert env.observation_space("uav_0") is env.observation_space("uav_1")  # one object, as PettingZoo asks
    ref = weakref.ref(env)
    del env
    gc.collect()
    assert ref() is None


def test_a_crash_pays_the_remaining_steps_at_the_episodes_worst_step(monkeypatch):
    """Paid at the crash step's reward, a crash where the reward is at its best (at the target)
    would lock that reward in: the remaining steps are paid at the worst step reward so far."""
    from jsbsim_env import SimulationDiverged

    def diverge(uav):  # the next step of UAV 0 diverges
        def diverging(step):
            def stepped(*args, **kwargs):
                x = step(*args, **kwargs)
                raise SimulationDiverged("UAV 0: state is not finite", np.array([0]), x, ["state is not finite"])

            return stepped

        monkeypatch.setattr(uav, "step_surfaces", diverging(uav.step_surfaces))
        monkeypatch.setattr(uav, "step_attitude", diverging(uav.step_attitude))

    env = UAVNavigationEnv("attitude", config=ROOT / "configs/scenario/single.yaml", episode_steps=20)
    env.reset(seed=2)
    rewards = [env.step(np.array([0.05, 0.0, 0.6]))[1] for _ in range(6)]
    diverge(env.uav)
    _, r, terminated, _, info = env.step(np.array([0.05, 0.0, 0.6]))
    crash_step = r - info["terminal_reward"]
    assert terminated and info["episode_metrics"]["crash"] == 1.0
    assert max(rewards) > min(rewards)  # the test can tell the rules apart
    assert info["terminal_reward"] == pytest.approx((20 - 7) * min(rewards + [crash_step]))

    env = FormationEnv(backend="ode")  # the paper's reward: the same rule, per UAV, plus the contact penalty
    env.reset(seed=0)
    steps = [env.step({a: TRIM40 for a in env.possible_agents})[1] for _ in range(4)]
    diverge(env.uav)
    _, r, term, _, info = env.step({a: TRIM40 for a in env.possible_agents})
    rc = env.reward_cfg
    for a in env.possible_agents:
        parts = info[a]["reward_components"]
        crash_step = sum(v for k, v in parts.items() if k != "terminal")
        worst = min([s[a] for s in steps] + [crash_step])
        assert term[a] and parts["terminal"] == pytest.approx(
            (50 - 5) * (worst + rc.alpha_o * rc.contact_penalty / rc.K)
        )
