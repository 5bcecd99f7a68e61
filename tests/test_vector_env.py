"""FormationVecEnv: sub-episode k of a vector env reset with seed s flies what FormationEnv reset
with seed s + k flies, step for step and bit for bit, on both backends, in every shipped scenario
and option, across autoresets (both shells stand on one task core)."""

import numpy as np
import pytest

from jsbsim_env import FormationEnv, FormationVecEnv

SHORT = {"episode_steps": 12}  # two autoresets in 30 steps
CASES = {
    "paper": (None, {}),
    "mission": ("mission", {}),
    "tracking": ("tracking", {}),
    "single": ("single", {}),
    "mission_team": ("mission", {"termination": "team"}),
    "prior": ("mission", {"action__prior": "scripted", "action__residual": 0.25, "observation__prior_command": True}),
    "wind": (None, {"wind__steady": [4.0, -3.0, 0.5], "wind__gusts": "moderate"}),
    "randomize": ("mission", {"randomize__mass": 0.2, "randomize__C_L_alpha": 0.1, "randomize__k_motor": 0.1}),
    "nearest": ("mission", {"observation__nearest_uavs": 1, "observation__nearest_obstacles": 2}),
    "sensors": (
        "mission",
        {"observation__obstacle_sensor": "bearing_range", "reward__mission__course_speed": "target"},
    ),
    "client_options": ("mission", {"unit_actions": True, "reward_scale": 0.1}),  # the stock clients'
}
E, STEPS, SEED = 3, 30, 40


def _actions(space, n, steps, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(space.low, space.high, (steps, E, n, 3)) * 1.2  # some beyond the bounds


def _fly_vector(config, backend, overrides):
    env = FormationVecEnv(config, num_envs=E, backend=backend, **SHORT, **overrides)
    acts = _actions(env.single_action_space, env.task.N, STEPS, 7)
    obs, _ = env.reset(seed=SEED)
    out = [[{"obs": obs[k]}] for k in range(E)]
    for t in range(STEPS):
        obs, rew, term, trunc, info = env.step(acts[t])
        for k in range(E):
            rec = {"reward": rew[k], "term": term[k], "trunc": trunc[k]}
            rec.update({f"part_{n}": v[k] for n, v in info["reward_components"].items()})
            if term[k].any() or trunc[k].any():
                assert info["_final_obs"][k]
                rec["last_obs"] = info["final_obs"][k]
                rec["metrics"] = {m: float(v[k]) for m, v in info["episode_metrics"].items()}
                rec["termination"] = info["termination"][k]
            out[k].append(rec)
            out[k].append({"obs": obs[k]})
    return out, acts


def _fly_single(config, backend, overrides, k, acts):
    env = FormationEnv(config, backend=backend, **SHORT, **overrides)
    obs, _ = env.reset(seed=SEED + k)
    out = [{"obs": np.stack([obs[a] for a in env.possible_agents])}]
    for t in range(STEPS):
        obs, rew, term, trunc, info = env.step(dict(zip(env.possible_agents, acts[t, k], strict=True)))
        ag = env.possible_agents
        rec = {
            "reward": np.array([rew[a] for a in ag]),
            "term": np.array([term[a] for a in ag]),
            "trunc": np.array([trunc[a] for a in ag]),
        }
        rec.update(
            {
                f"part_{n}": np.array([info[a]["reward_components"][n] for a in ag])
                for n in info[ag[0]]["reward_components"]
            }
        )
        o = np.stack([obs[a] for a in ag])
        if not env.agents:
            rec["last_obs"] = o
            rec["metrics"] = info[ag[0]]["episode_metrics"]
            rec["termination"] = info[ag[0]]["termination"]
            obs, _ = env.reset()  # the generator draws on, as the vector env's autoreset
            o = np.stack([obs[a] for a in ag])
        out.append(rec)
        out.append({"obs": o})
    return out


def _assert_same(vec, one, where):
    assert len(vec) == len(one)
    for i, (a, b) in enumerate(zip(vec, one, strict=True)):
        assert a.keys() == b.keys(), f"{where} record {i}: {sorted(a)} != {sorted(b)}"
        for key in a:
            if key in ("metrics", "termination"):
                assert a[key] == b[key], f"{where} record {i} {key}"
            else:
                np.testing.assert_array_equal(
                    np.asarray(a[key], float), np.asarray(b[key], float), err_msg=f"{where} record {i} {key}"
                )


@pytest.mark.parametrize("backend", ["ode_numba", "jsbsim"])
@pytest.mark.parametrize("case", list(CASES))
def test_sub_episode_k_is_formation_env_seeded_s_plus_k(case, backend):
    config, overrides = CASES[case]
    vec, acts = _fly_vector(config, backend, overrides)
    ends = sum("metrics" in r for r in vec[0])
    assert ends >= 2  # the comparison crosses autoresets
    for k in range(E):
        _assert_same(vec[k], _fly_single(config, backend, overrides, k, acts), f"{case}/{backend} sub-episode {k}")


def test_a_diverged_episode_ends_alone_and_restarts():
    """An aircraft leaving the envelope ends its own episode (terminated, with the reason) and
    that episode restarts in the same step; the other episodes fly on as if nothing happened."""
    env = FormationVecEnv("mission", num_envs=E, backend="ode_numba")
    ref = FormationVecEnv("mission", num_envs=E, backend="ode_numba")
    acts = _actions(env.single_action_space, env.task.N, 6, 3)
    env.reset(seed=SEED)
    ref.reset(seed=SEED)
    for t in range(6):
        if t == 3:
            env.task.uav._x[1 * env.task.N + 2, 3] = np.nan  # UAV 2 of episode 1 breaks down
        obs, rew, term, trunc, info = env.step(acts[t])
        obs_r, rew_r, *_ = ref.step(acts[t])
        if t == 3:
            assert info["_final_obs"].tolist() == [False, True, False]
            assert term[1].all() and not term[[0, 2]].any()
            assert info["termination"][1].startswith("simulation diverged at t=2.00 s: UAV 2: state is not finite")
            assert info["episode_metrics"]["crash"][1] == 1.0
            assert env.task.t[1] == 0  # restarted
        for k in (0, 2):
            np.testing.assert_array_equal(obs[k], obs_r[k])
            np.testing.assert_array_equal(rew[k], rew_r[k])


def test_seeds_masks_and_bad_actions():
    env = FormationVecEnv(None, num_envs=2, backend="ode_numba")
    a, _ = env.reset(seed=[5, 9])
    b, _ = FormationVecEnv(None, num_envs=2, backend="ode_numba").reset(seed=5)
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[1], b[1])  # seed 9, not 6
    moved = env.step(np.zeros(env.action_space.shape))[0]
    again, _ = env.reset(seed=[5, 9], options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(again[0], a[0])  # restarted with its seed
    np.testing.assert_array_equal(again[1], moved[1])  # left as it was
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 3, 3\)"):
        env.step(np.zeros((2, 3)))
    bad = np.zeros(env.action_space.shape)
    bad[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions must be finite, got nan at \[1, 2, 0\]"):
        env.step(bad)
    with pytest.raises(ValueError, match="seed must be an int or a list of 2 ints"):
        env.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        FormationVecEnv(None, num_envs=0, backend="ode_numba")


def test_a_seeded_masked_reset_reseeds_only_the_masked_sub_episodes():
    first, later = [True, False, False], [False, True, False]
    seeded, plain = (FormationVecEnv("mission", num_envs=E, backend="ode") for _ in range(2))
    seeded.reset(seed=0)
    plain.reset(seed=0)
    obs, _ = seeded.reset(seed=50, options={"reset_mask": np.array(later)})
    one = FormationEnv("mission", backend="ode")
    np.testing.assert_array_equal(obs[1], np.stack(list(one.reset(seed=51)[0].values())))
    # sub-episode 0 kept its generator: its next episode is the one it would have flown anyway
    a = seeded.reset(options={"reset_mask": np.array(first)})[0][0]
    np.testing.assert_array_equal(a, plain.reset(options={"reset_mask": np.array(first)})[0][0])
