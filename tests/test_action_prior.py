"""action.prior: scripted: the agent's action corrects the scripted baseline's command (residual
policy learning); a zero action flies the baseline bit for bit."""

import numpy as np
import pytest

from jsbsim_env import FormationEnv, load_scenario
from jsbsim_env.baselines.policies import ScriptedPolicy, ZeroPolicy
from jsbsim_env.task.formation_env import ACTION_HIGH, ACTION_LOW

MISSION = "configs/scenario/mission.yaml"
PRIOR = {"action__prior": "scripted", "action__residual": 0.2}


def test_a_zero_action_flies_the_scripted_baseline_bit_for_bit():
    plain = FormationEnv(MISSION, observation__obstacle_sensor="range", observation__obstacle_order="range")
    baseline = ScriptedPolicy(plain)
    prior = FormationEnv(MISSION, **PRIOR)
    collided = []
    # the held-out episodes until one ends in a contact (which ones do depends on the platform's last
    # bits: LAPACK's kernels differ between CPUs), so that a contact's ending is compared too
    for seed in range(1000, 1040):
        obs, _ = plain.reset(seed=seed)
        baseline.reset()
        prior.reset(seed=seed)
        while plain.agents:
            a = baseline(obs)
            obs, rew, term, trunc, info = plain.step(a)
            _, rew_p, term_p, trunc_p, info_p = prior.step({k: np.zeros(3, np.float32) for k in a})
            assert rew_p == rew and term_p == term and trunc_p == trunc
            for k in a:
                np.testing.assert_array_equal(info_p[k]["command"], a[k])
        assert info_p[k]["episode_metrics"] == info[k]["episode_metrics"]
        collided.append(info[k]["episode_metrics"]["collision"] == 1.0)
        if collided[-1] and len(collided) > 1:
            break
    assert collided[-1], "no contact in 40 held-out episodes (the baseline loses a UAV in 4-5 % of them)"


def test_the_action_is_a_bounded_correction_added_to_the_prior_and_clipped_to_the_command_box():
    env = FormationEnv(MISSION, **PRIOR)
    space = env.action_space("uav_0")
    np.testing.assert_array_equal(space.low, np.full(3, -0.2, np.float32))
    np.testing.assert_array_equal(space.high, np.full(3, 0.2, np.float32))
    plain = FormationEnv(MISSION, observation__obstacle_sensor="range", observation__obstacle_order="range")
    baseline = ScriptedPolicy(plain)
    obs, _ = plain.reset(seed=7)
    env.reset(seed=7)
    prior = baseline(obs)  # the prior's first command
    actions = {"uav_0": np.array([5.0, -5.0, 0.1]), "uav_1": np.array([-0.1, 0.05, -3.0]), "uav_2": np.zeros(3)}
    _, _, _, _, info = env.step(actions)
    for k, a in actions.items():
        want = np.clip(prior[k] + np.clip(a, -0.2, 0.2), ACTION_LOW, ACTION_HIGH)
        np.testing.assert_allclose(info[k]["command"], want, rtol=0, atol=1e-6)


def test_the_throttle_correction_has_its_own_bound_when_set():
    env = FormationEnv(MISSION, **PRIOR, action__residual_throttle=0.05)
    np.testing.assert_allclose(env.action_space("uav_0").high, [0.2, 0.2, 0.05])
    np.testing.assert_allclose(FormationEnv(MISSION, **PRIOR).action_space("uav_0").high, [0.2, 0.2, 0.2])
    plain = FormationEnv(MISSION, **ScriptedPolicy.ENV_OVERRIDES)
    prior = ScriptedPolicy(plain)(plain.reset(seed=7)[0])
    env.reset(seed=7)
    _, _, _, _, info = env.step({a: np.array([0.0, 0.0, 1.0]) for a in env.agents})
    for k in env.possible_agents:  # the throttle's correction clipped at 0.05, the attitude untouched
        want = np.clip(prior[k] + np.array([0.0, 0.0, 0.05]), ACTION_LOW, ACTION_HIGH)
        np.testing.assert_allclose(info[k]["command"], want, rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match=r"action.residual_throttle: 1.5 is outside the allowed range"):
        load_scenario(MISSION, action__residual_throttle=1.5)


def test_the_prior_margin_sets_the_baselines_clearance_and_a_zero_action_flies_that_baseline():
    margin = 2 * ScriptedPolicy.GAINS["margin"]
    env = FormationEnv(MISSION, **PRIOR, action__prior_margin=margin)
    plain = FormationEnv(MISSION, **ScriptedPolicy.ENV_OVERRIDES)
    wide, own = ScriptedPolicy(plain, margin=margin), ScriptedPolicy(plain)
    differs = False
    for seed in range(1000, 1010):  # until the wider dodge flies another command than the own one
        obs, _ = plain.reset(seed=seed)
        wide.reset()
        own.reset()
        env.reset(seed=seed)
        while plain.agents:
            a, b = wide(obs), own(obs)
            differs |= any(not np.array_equal(a[k], b[k]) for k in a)
            obs, rew, *_ = plain.step(a)
            _, rew_p, _, _, info = env.step({k: np.zeros(3, np.float32) for k in a})
            assert rew_p == rew
            for k in a:
                np.testing.assert_array_equal(info[k]["command"], a[k])
        if differs:
            break
    assert differs, "the doubled margin flew the baseline's own commands in 10 episodes"
    with pytest.raises(ValueError, match=r"action.prior_margin: there is no baseline to set with action.prior: none"):
        load_scenario(MISSION, action__prior_margin=20.0)
    with pytest.raises(ValueError, match=r"action.prior_margin: -1.0 is outside the allowed range"):
        load_scenario(MISSION, action__prior="scripted", action__prior_margin=-1.0)


def test_policies_that_give_commands_refuse_an_env_whose_actions_are_corrections():
    env = FormationEnv(MISSION, **PRIOR)
    for cls in (ScriptedPolicy, ZeroPolicy):
        with pytest.raises(ValueError, match="set action.prior to none"):
            cls(env)


def test_action_keys_are_validated_by_name():
    with pytest.raises(ValueError, match="action.prior: 'pid' is not one of"):
        load_scenario(MISSION, action__prior="pid")
    with pytest.raises(ValueError, match=r"action.residual: 2.0 is outside the allowed range"):
        load_scenario(MISSION, action__residual=2.0)
    with pytest.raises(ValueError, match="action.gain: unknown key"):
        load_scenario(MISSION, action__gain=1.0)


def test_a_fresh_residual_policy_starts_at_the_baseline():
    """The actor's mean is mid + half tanh(x) of the action box: zero-centred for the residual box, so
    an untrained actor (small output gain) corrects the baseline by little."""
    from majppo.config import load_config
    from majppo.policy import ActorBundle, EnvSpec

    cfg = load_config("configs/train/mission.yaml", ["env.overrides.action__prior=scripted"])
    env = FormationEnv(MISSION, action__prior="scripted")
    bundle = ActorBundle(cfg, EnvSpec.from_env(env))
    obs, _ = env.reset(seed=1000)
    means, _ = bundle.step([obs[a][None] for a in env.possible_agents], bundle.initial_state(1))
    assert 0 < np.abs(np.concatenate(means)).max() < 0.05 * env.scenario.action.residual


def test_the_observed_prior_command_is_the_one_a_zero_action_flies_and_changes_nothing_else():
    seen = FormationEnv(MISSION, **PRIOR, observation__prior_command=True)
    blind = FormationEnv(MISSION, **PRIOR)
    sl = seen.observation_layout.slices["prior_command"]
    assert sl.stop == seen.observation_layout.size == blind.observation_layout.size + 3
    np.testing.assert_array_equal(seen.observation_space("uav_0").low[sl], ACTION_LOW)
    np.testing.assert_array_equal(seen.observation_space("uav_0").high[sl], ACTION_HIGH)
    obs, _ = seen.reset(seed=1004)
    obs_b, _ = blind.reset(seed=1004)
    steps = 0
    while seen.agents:
        zero = {k: np.zeros(3, np.float32) for k in seen.agents}
        for k in seen.agents:
            np.testing.assert_array_equal(obs[k][: sl.start], obs_b[k])
        planned = {k: obs[k][sl].copy() for k in seen.agents}
        obs, rew, term, trunc, info = seen.step(zero)
        obs_b, rew_b, _, _, _ = blind.step(zero)
        assert rew == rew_b
        for k in planned:  # the command flown is the one observed (float32 in the observation)
            np.testing.assert_allclose(info[k]["command"], planned[k], rtol=0, atol=1e-6)
        steps += 1
    assert steps > 20 and seen.observation_space("uav_0").contains(next(iter(obs.values())))


def test_the_prior_command_can_only_be_observed_where_there_is_one():
    with pytest.raises(ValueError, match="observation.prior_command: there is no baseline command to observe"):
        load_scenario(MISSION, observation__prior_command=True)
    with pytest.raises(ValueError, match="observation.prior_command: expected true or false"):
        load_scenario(MISSION, **PRIOR, observation__prior_command="yes")


@pytest.mark.parametrize("fades", ["all", "opposing"])
def test_residual_clearance_fades_the_correction_near_an_obstacle_surface(fades):
    one = dict(num_obstacles=1, obstacle_box={"pn": [300, 300], "pe": [0, 0], "h": [200, 200]})
    env = FormationEnv(MISSION, **PRIOR, **one, action__residual_clearance=60.0, action__residual_clearance_fades=fades)
    a = np.array([0.2, -0.2, 0.2])
    _, infos = env.reset(seed=3)
    faded, kept = [], []  # the fades of the channels near the obstacle (< 0.5) that were and were not faded
    while env.agents:
        prior = {k: c for k, c in zip(env.possible_agents, env.prior_command, strict=True)}
        near = {k: infos[k]["distances"]["nearest_obstacle"] for k in env.agents}
        _, _, _, _, infos = env.step({k: a for k in env.agents})
        for k, d in near.items():  # the surface distance at the step's start sets the fade
            f = min(max(d / 60.0, 0.0), 1.0)
            takes_back = a * prior[k] < 0  # opposing: only the channels that take the command back fade
            f = np.where(takes_back, f, 1.0) if fades == "opposing" else np.full(3, f)
            np.testing.assert_allclose(
                infos[k]["command"], np.clip(prior[k] + f * a, ACTION_LOW, ACTION_HIGH), rtol=0, atol=1e-6
            )
            near_obstacle = min(max(d / 60.0, 0.0), 1.0) < 0.5
            faded += [near_obstacle and bool(x < 1.0) for x in f]
            kept += [near_obstacle and bool(x == 1.0) for x in f]
    assert any(faded)  # the episode came near the obstacle, and a correction faded there
    assert any(kept) == (fades == "opposing")  # ... and one that adds to the command did not, if opposing
    with pytest.raises(ValueError, match="action.residual_clearance: there is no correction to fade"):
        load_scenario(MISSION, action__residual_clearance=60.0)
    with pytest.raises(ValueError, match="action.residual_clearance: -1.0 is outside the allowed range"):
        load_scenario(MISSION, **PRIOR, action__residual_clearance=-1.0)
    with pytest.raises(ValueError, match="action.residual_clearance_fades: opposing fades nothing without"):
        load_scenario(MISSION, **PRIOR, action__residual_clearance_fades="opposing")
    with pytest.raises(ValueError, match="action.residual_clearance_fades: 'most' is not one of"):
        load_scenario(MISSION, **PRIOR, action__residual_clearance=60.0, action__residual_clearance_fades="most")


def test_the_task_flies_the_prior_registered_under_the_scenarios_name(monkeypatch):
    """The task core knows its prior by name (jsbsim_env.task.priors): whatever the composition root
    registered as "scripted" is built per episode, reset at each start and flown under a zero action."""
    from jsbsim_env.task import priors

    built, resets = [], []

    class Constant:
        def __init__(self, env, layout=None, **gains):
            self.agents = env.possible_agents
            built.append(layout)

        def reset(self):
            resets.append(self)

        def __call__(self, obs):
            assert set(obs) == set(self.agents)
            return {a: np.array([0.05, -0.1, 0.6]) for a in self.agents}

    monkeypatch.setitem(priors._FACTORIES, "scripted", Constant)
    env = FormationEnv(MISSION, **PRIOR)
    env.reset(seed=3)
    _, _, _, _, info = env.step({a: np.zeros(3, np.float32) for a in env.possible_agents})
    assert len(built) == 1 and built[0] is not None and len(resets) == 1
    for a in env.possible_agents:
        np.testing.assert_allclose(info[a]["command"], [0.05, -0.1, 0.6], rtol=0, atol=1e-6)
    monkeypatch.delitem(priors._FACTORIES, "scripted")
    with pytest.raises(LookupError, match="action.prior: no prior registered as 'scripted'; registered: none"):
        FormationEnv(MISSION, **PRIOR)
