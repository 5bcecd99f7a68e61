"""The mission variant: its reward cannot be gamed (sprint, contact, crash), its observation blocks
are what they say, and its slots fly to the target."""

import numpy as np
import pytest

from jsbsim_env import FormationEnv, load_scenario
from jsbsim_env.baselines.policies import ScriptedPolicy
from jsbsim_env.geometry import assign_slots, closest_approach, heading_frame, inertial_velocity, mission_slots
from jsbsim_env.task import rewards

MISSION = "configs/scenario/mission.yaml"
# what the scripted baseline reads
RANGE = {"observation__obstacle_sensor": "range", "observation__obstacle_order": "range"}


def fly(env, policy, seed):
    """Return summed over UAVs, per-step rewards (T, N), the last infos."""
    obs, _ = env.reset(seed=seed)
    policy.reset()
    steps = []
    while True:
        obs, rew, term, trunc, info = env.step(policy(obs))
        steps.append([rew[a] for a in env.possible_agents])
        if any(term.values()) or any(trunc.values()):
            return float(np.sum(steps)), np.array(steps), info


def test_slots_are_a_d_form_triangle_flying_to_the_target_at_v_target():
    s = mission_slots(3, 50.0)
    d = np.linalg.norm(s[:, None] - s[None], axis=-1)[np.triu_indices(3, 1)]
    np.testing.assert_allclose(d, 50.0)
    np.testing.assert_allclose(s.mean(0), 0.0, atol=1e-12)
    assert np.isclose(s[:, 0].max(), s[:, 0][s[:, 0] > 0]).all() and (s[:, 0] > 0).sum() == 2  # two abreast in front
    env = FormationEnv(MISSION)
    env.reset(seed=0)
    p0 = env.slot_positions
    env.step({a: env.action_space(a).sample() for a in env.agents})
    np.testing.assert_allclose(env.slot_positions - p0, [[40.0 * 0.5, 0, 0]] * 3)  # V_target x agent_step
    env.task.t[0] = env.scenario.episode_steps  # the slots at the episode's end
    np.testing.assert_allclose(env.slot_positions.mean(0), env.scenario.target_position)
    # each UAV takes the slot nearest its start: no cheaper assignment exists
    start, slots = env.task.start[0, :, :2], p0[:, :2]
    best = min(
        np.linalg.norm(start - slots[list(p)], axis=1).__pow__(2).sum()
        for p in __import__("itertools").permutations(range(3))
    )
    assert np.isclose(((start - slots) ** 2).sum(), best)
    assert list(assign_slots(np.array([[0.0, 0], [10, 0]]), np.array([[10.0, 0], [0, 0]]))) == [1, 0]


def test_heading_frame_turns_north_east_into_forward_right():
    d = np.array([[[10.0, 0.0, 1.0], [0.0, 10.0, 0.0]]])
    np.testing.assert_allclose(heading_frame(d, np.array([0.0])), [[[10, 0, 1], [0, 10, 0]]], atol=1e-12)
    np.testing.assert_allclose(heading_frame(d, np.array([np.pi / 2])), [[[0, -10, 1], [10, 0, 0]]], atol=1e-12)


def test_observation_blocks_hold_what_they_name():
    NEAREST = {"observation__obstacle_order": "range"}
    env = FormationEnv(MISSION, observation__obstacle_sensor="bearing_range", **NEAREST)
    obs, _ = env.reset(seed=3)
    sl = env.observation_layout.slices
    assert list(sl) == ["own", "others", "obstacles", "attitude", "heading", "time", "relative", "slot"]
    assert env.observation_space("uav_0").shape == (env.observation_layout.size,)
    x, psi = env.uav_states, env.uav_states[:, 8]
    for i, a in enumerate(env.possible_agents):
        o = obs[a]
        assert env.observation_space(a).contains(o)
        rel = o[sl["relative"]].reshape(2, 3)
        others = [j for j in range(3) if j != i]
        np.testing.assert_allclose(rel, heading_frame((x[others, :3] - x[i, :3])[None], psi[i : i + 1])[0], atol=1e-3)
        np.testing.assert_allclose(
            o[sl["slot"]],
            heading_frame((env.slot_positions[i] - x[i, :3])[None, None], psi[i : i + 1])[0, 0],
            atol=1e-3,
        )
        ob = o[sl["obstacles"]].reshape(env.M, 4)
        assert (np.diff(ob[:, 0]) >= 0).all()  # nearest first
        d = env.task.obs_dist[0, i]
        np.testing.assert_allclose(
            ob[:, 0], np.sort(np.minimum(d, env.scenario.d_detection)) / env.scenario.d_detection, atol=1e-6
        )
        seen = ob[:, 0] < 1.0
        np.testing.assert_allclose(np.linalg.norm(ob[seen, 1:], axis=1), 1.0, atol=1e-5)
        assert (ob[~seen, 1:] == 0).all()
    # obstacle_sensor: position: the same ranges, the vector to the centre over d_detection
    pos_env = FormationEnv(MISSION, observation__obstacle_sensor="position", **NEAREST)
    o_pos, _ = pos_env.reset(seed=3)
    cruise = {a: np.array([0.05, 0.0, 0.6], np.float32) for a in env.possible_agents}
    for _ in range(16):  # until the first obstacles are detected
        obs, o_pos = env.step(cruise)[0], pos_env.step(cruise)[0]
    x, psi, seen_some = env.uav_states, env.uav_states[:, 8], 0
    for i, a in enumerate(pos_env.possible_agents):
        ob = o_pos[a][sl["obstacles"]].reshape(env.M, 4)
        assert pos_env.observation_space(a).contains(o_pos[a])
        np.testing.assert_array_equal(ob[:, 0], obs[a][sl["obstacles"]].reshape(env.M, 4)[:, 0])
        order = np.argsort(np.minimum(env.task.obs_dist[0, i], env.scenario.d_detection), kind="stable")
        d = heading_frame((env.obstacles - x[i, :3])[None], psi[i : i + 1])[0][order] / env.scenario.d_detection
        seen = ob[:, 0] < 1.0
        seen_some += seen.sum()
        np.testing.assert_allclose(ob[seen, 1:], d[seen], atol=1e-5)
        assert (ob[~seen, 1:] == 0).all()
    assert 0 < seen_some < 3 * env.M
    # obstacle_order: approach: the same detected obstacles, least predicted closest approach first
    app_env = FormationEnv(MISSION, observation__obstacle_sensor="position", observation__obstacle_order="approach")
    app_env.reset(seed=3)
    for _ in range(16):
        o_app = app_env.step(cruise)[0]
    vel = inertial_velocity(x)
    for i, a in enumerate(app_env.possible_agents):
        ob, near = o_app[a][sl["obstacles"]].reshape(env.M, 4), o_pos[a][sl["obstacles"]].reshape(env.M, 4)
        seen = ob[:, 0] < 1.0
        assert sorted(map(tuple, ob.round(6))) == sorted(map(tuple, near.round(6)))  # a permutation
        horizon = env.scenario.d_detection / np.linalg.norm(vel, axis=1).min()
        d = env.scenario.d_detection * ob[seen, 1:]  # heading frame, back to the north-east-up frame
        c, s = np.cos(psi[i]), np.sin(psi[i])
        centres = x[i, :3] + np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]])
        cpa = closest_approach(x[i : i + 1, :3], vel[i : i + 1], centres, horizon)[0]
        assert (np.diff(cpa) >= -1e-3).all()
    # obstacle_sensor: approach: per obstacle the time and the offset from its centre of the point
    # where the present course comes nearest it
    ca_env = FormationEnv(MISSION, observation__obstacle_sensor="approach", observation__obstacle_order="approach")
    ca_env.reset(seed=3)
    for _ in range(16):
        o_ca = ca_env.step(cruise)[0]
    sl_ca = ca_env.observation_layout.slices["obstacles"]
    for i, a in enumerate(ca_env.possible_agents):
        assert ca_env.observation_space(a).contains(o_ca[a])
        ob, app = o_ca[a][sl_ca].reshape(env.M, 5), o_app[a][sl["obstacles"]].reshape(env.M, 4)
        np.testing.assert_array_equal(ob[:, 0], app[:, 0])  # the same order as the position sensor's
        seen = ob[:, 0] < 1.0
        assert ((ob[seen, 1] >= 0) & (ob[seen, 1] <= 1)).all() and (ob[~seen, 1:] == 0).all()
        miss = env.scenario.d_detection * np.linalg.norm(ob[seen, 2:], axis=1)
        horizon = env.scenario.d_detection / np.linalg.norm(vel, axis=1).min()
        detected = env.obstacles[env.task.obs_dist[0, i] < env.scenario.d_detection]
        expected = np.sort(closest_approach(x[i : i + 1, :3], vel[i : i + 1], detected, horizon)[0])
        np.testing.assert_allclose(miss, expected, atol=0.05)
    # the paper's observation is unchanged by the layout: own, others, ranges
    paper = FormationEnv()
    o = paper.reset(seed=3)[0]["uav_1"]
    assert list(paper.observation_layout.slices) == ["own", "others", "obstacle_range"]
    np.testing.assert_allclose(o[:6], paper.uav_states[1, :6], rtol=1e-6)


def test_mission_reward_terms_are_bounded_costs_that_sum_to_the_reward():
    env = FormationEnv(MISSION)
    m = env.reward_cfg.mission
    rng = np.random.default_rng(0)
    for seed in range(3):
        env.reset(seed=seed)
        while env.agents:
            _, rew, term, _, info = env.step(
                {a: rng.uniform(env.action_space(a).low, env.action_space(a).high) for a in env.agents}
            )
            for a, r in rew.items():
                c = info[a]["reward_components"]
                assert set(c) == {"slot", "formation", "altitude", "speed", "obstacle", "shaping", "terminal"}
                assert np.isclose(sum(c.values()), r)
                assert all(v <= 0 for k, v in c.items() if k != "shaping")  # shaping pays a falling proximity
                assert abs(c["shaping"]) <= m.w_shaping * m.cap
                assert r - c["terminal"] >= -m.bound - 1e-9


def test_sprinting_does_not_pay_on_the_mission_reward():
    """The scripted baseline flown for 40, 46 and 52 m/s on the same episodes (it trims at its speed
    +- 10 m/s, and 62 m/s is near the top speed). A crash is costlier still (tested below), so the
    order is compared on the episodes every speed survives."""
    speeds = (40.0, 46.0, 52.0)
    env = FormationEnv(MISSION, **RANGE)
    policies = {v: ScriptedPolicy(FormationEnv(MISSION, V_target=v, **RANGE)) for v in speeds}
    compared = 0
    for seed in range(5):
        runs = {v: fly(env, policies[v], seed) for v in speeds}
        if any(r[2]["uav_0"]["termination"] for r in runs.values()):
            continue
        compared += 1
        ret = [runs[v][0] for v in speeds]
        assert ret[0] > ret[1] > ret[2], (seed, ret)
    assert compared >= 3


@pytest.mark.parametrize("clearance", [0.0, 60.0])  # an altitude error excused near the obstacle buys no contact
def test_a_path_through_an_obstacle_scores_worse_than_one_around_it(clearance):
    # one obstacle on the rear UAV's line; the baseline with and without its obstacle field
    scen = dict(num_obstacles=1, obstacle_box={"pn": [500, 500], "pe": [0, 0], "h": [200, 200]}, **RANGE)
    env = FormationEnv(MISSION, reward__mission__altitude_clearance=clearance, **scen)
    around = ScriptedPolicy(env)
    through = ScriptedPolicy(env, k_o=0.0)
    results = {}
    for name, pol in (("around", around), ("through", through)):
        results[name] = []
        for seed in range(3):
            ret, _, info = fly(env, pol, seed)
            results[name].append((ret, info["uav_0"]["episode_metrics"]["obstacle_contact"]))
    assert all(c == 1.0 for _, c in results["through"]) and all(c == 0.0 for _, c in results["around"])
    assert info["uav_0"]["termination"].startswith("obstacle contact")  # the mission loses a UAV that hits one
    for (r_around, _), (r_through, _) in zip(results["around"], results["through"], strict=True):
        assert r_around > r_through


def test_an_early_crash_scores_worse_than_every_surviving_episode():
    env = FormationEnv(MISSION, **RANGE)
    m, T = env.reward_cfg.mission, env.scenario.episode_steps
    rest = m.rest_bound(env.scenario.obstacle_contact_ends)
    # contact ends the mission's episodes: no step after it can hold one; shaping sums to >= -w cap
    assert rest == m.bound - m.contact - m.w_shaping * m.cap
    survivors = [fly(env, ScriptedPolicy(env), seed)[0] for seed in range(5)]

    class Dive:
        def reset(self):
            pass

        def __call__(self, obs):
            return {a: np.array([-0.5, 0.0, 1.0], np.float32) for a in obs}

    for seed in range(5):
        ret, steps, info = fly(env, Dive(), seed)
        assert info["uav_0"]["termination"].startswith("ground contact")
        t = len(steps)
        assert t < T
        lost = rest * (T + 1 - t) + m.w_shaping * m.cap + m.loss
        terminal = np.array([info[a]["reward_components"]["terminal"] for a in env.possible_agents])
        crashed = terminal != 0  # termination own: the UAVs on the ground
        assert crashed.any()
        np.testing.assert_allclose(terminal[crashed], -lost)
        # each crashed UAV's crash costs more than the worst possible rest of its episode
        assert (steps[-1][crashed] < -(T - t) * rest).all()
        assert ret < min(survivors)


def test_mission_reward_keys_are_validated_by_name():
    with pytest.raises(ValueError, match="reward.mission.slot_scale"):
        load_scenario(MISSION, reward__mission__slot_scale=0.0)
    with pytest.raises(ValueError, match="reward.mission.w_slott"):
        load_scenario(MISSION, reward__mission__w_slott=1.0)
    with pytest.raises(ValueError, match="observation.obstacle_sensor"):
        load_scenario(MISSION, observation__obstacle_sensor="lidar")
    with pytest.raises(ValueError, match="observation.obstacle_order"):
        load_scenario(MISSION, observation__obstacle_order="random")
    # the range sensor keeps the obstacles' own order: an approach order there would be ignored
    with pytest.raises(
        ValueError, match=r"observation.obstacle_order: approach .* \(set observation.obstacle_order: range\)"
    ):
        load_scenario(MISSION, observation__obstacle_sensor="range")
    assert load_scenario(MISSION, **RANGE).observation.obstacle_order == "range"
    with pytest.raises(ValueError, match=r"d_detection: 0.5 is outside the allowed range \[1.0, "):
        load_scenario(MISSION, d_detection=0.5)
    with pytest.raises(ValueError, match="termination: 'mine' is not one of"):
        load_scenario(MISSION, termination="mine")
    for key in ("obstacle_contact_ends", "observation__slot", "observation__relative"):
        with pytest.raises(ValueError, match=key.replace("__", ".") + ": expected true or false"):
            load_scenario(MISSION, **{key: "yes"})
    with pytest.raises(ValueError, match="range-only"):
        ScriptedPolicy(FormationEnv(MISSION))


def test_slot_centre_flies_the_target_line_at_v_target():
    target = np.array([1000.0, 0.0, 200.0])
    np.testing.assert_allclose(rewards.slot_centre(25.0, 0.0, target, 40.0), target)
    np.testing.assert_allclose(rewards.slot_centre(10.0, 30.0, target, 40.0), [430.0, 0.0, 200.0])


def test_departing_slots_leave_level_with_the_team_and_keep_pace_with_v_target():
    env = FormationEnv(MISSION, reward__mission__slot_schedule="depart")
    env.reset(seed=4)
    p0 = env.slot_positions
    assert p0[:, 0].mean() == pytest.approx(env.task.start[0, :, 0].mean())
    assert p0[:, 1].mean() == pytest.approx(env.scenario.target_position[1])
    env.task.t[0] = env.scenario.episode_steps
    np.testing.assert_allclose(env.slot_positions - p0, [[40.0 * 25.0, 0, 0]] * 3)
    with pytest.raises(ValueError, match="reward.mission.slot_schedule"):
        load_scenario(MISSION, reward__mission__slot_schedule="wait")


def test_obstacle_contact_ends_the_episode_when_the_scenario_says_so():
    scen = dict(num_obstacles=1, obstacle_box={"pn": [500, 500], "pe": [0, 0], "h": [200, 200]}, **RANGE)
    for ends in (True, False):
        env = FormationEnv(MISSION, obstacle_contact_ends=ends, **scen)
        ret, steps, info = fly(env, ScriptedPolicy(env, k_o=0.0), 0)
        m = info["uav_0"]["episode_metrics"]
        assert m["obstacle_contact"] == 1.0 and m["collision"] == 1.0 and m["crash"] == 0.0
        assert (len(steps) < env.scenario.episode_steps) == ends
        if ends:
            assert info["uav_0"]["termination"].startswith("obstacle contact: UAV [") and m["success"] == 0.0


@pytest.mark.parametrize("who", ["team", "own"])
def test_termination_own_ends_only_the_culprits_flight(who):
    """One obstacle on the rear UAV's line (UAV 2 starts behind): with termination own only the UAV
    in contact terminates and pays the terminal cost; the others are truncated at no cost."""
    scen = dict(num_obstacles=1, obstacle_box={"pn": [500, 500], "pe": [0, 0], "h": [200, 200]}, **RANGE)
    env = FormationEnv(MISSION, termination=who, **scen)
    pol = ScriptedPolicy(env, k_o=0.0)
    obs, _ = env.reset(seed=0)
    while True:
        obs, rew, term, trunc, info = env.step(pol(obs))
        if any(term.values()) or any(trunc.values()):
            break
    assert info["uav_0"]["termination"].startswith("obstacle contact")
    hit = np.array([info[a]["obstacle_contact"] for a in env.possible_agents])
    assert hit.any() and not hit.all()
    cost = np.array([info[a]["reward_components"]["terminal"] for a in env.possible_agents])
    ended = np.array([term[a] for a in env.possible_agents])
    np.testing.assert_array_equal(ended, hit if who == "own" else np.ones(3, bool))
    np.testing.assert_array_equal(ended, ~np.array([trunc[a] for a in env.possible_agents]))
    assert (cost[ended] < 0).all() and (cost[~ended] == 0).all()


def test_the_slot_and_altitude_terms_have_their_own_caps_in_the_reward_and_its_bound():
    m = load_scenario(
        MISSION,
        reward__mission__slot_cap=6.0,
        reward__mission__w_slot=1.0,
        reward__mission__altitude_cap=5.0,
        reward__mission__w_altitude=1.0,
        reward__mission__w_speed=1.0,
        reward__mission__w_shaping=0.0,
    ).reward.mission
    pos = np.array([[0.0, 0.0, 200.0], [0.0, 50.0, 60.0]])  # the second 140 m below the target
    slots = pos + np.array([[300.0, 0.0, 0.0], [900.0, 0.0, 0.0]])  # 3 and 9 slot scales away
    pair = rewards.pair_distances(pos)
    target = np.array([1000.0, 0.0, 200.0])
    r = rewards.mission(pos, np.full(2, 40.0), slots, pair, np.zeros((2, 0)), np.zeros(2), target, 40.0, 50.0, m)
    np.testing.assert_allclose(r["slot"], [-3.0, -6.0])
    np.testing.assert_allclose(r["altitude"], [0.0, -5.0])  # 7 altitude scales, capped at 5
    assert m.bound == 6.0 + 5.0 + 2.0 * (1 + 1 + 4) + 30.0
    for key in ("slot_cap", "altitude_cap"):
        with pytest.raises(ValueError, match=f"reward.mission.{key}"):
            load_scenario(MISSION, **{f"reward__mission__{key}": 0.0})


def test_altitude_clearance_fades_the_altitude_error_near_an_obstacle_surface():
    m = load_scenario(MISSION, reward__mission__altitude_clearance=60.0).reward.mission
    pos = np.array([[500.0, 0.0, 240.0]] * 5)  # 40 m above the target altitude: 2 scales
    gap = np.array([0.0, 15.0, 30.0, 60.0, 200.0])  # surface distance of the nearer of two obstacles
    obs_dist = np.column_stack([gap, gap + 50.0])
    target = np.array([1000.0, 0.0, 200.0])
    pair = rewards.pair_distances(pos)

    def terms(m):
        return rewards.mission(pos, np.full(5, 40.0), pos, pair, obs_dist, np.zeros(5), target, 40.0, 50.0, m)

    np.testing.assert_allclose(terms(m)["altitude"], -m.w_altitude * 2.0 * np.array([0.0, 0.25, 0.5, 1.0, 1.0]))
    off = load_scenario(MISSION).reward.mission
    assert off.altitude_clearance == 0.0
    np.testing.assert_allclose(terms(off)["altitude"], -off.w_altitude * 2.0)
    for part in ("slot", "formation", "speed", "obstacle"):  # the other terms do not see it
        np.testing.assert_array_equal(terms(m)[part], terms(off)[part])
    assert m.bound == off.bound  # a term that only shrinks leaves the crash cost as it is
    with pytest.raises(ValueError, match="reward.mission.altitude_clearance"):
        load_scenario(MISSION, reward__mission__altitude_clearance=-1.0)


def test_shaping_pays_the_fall_of_the_proximity_and_telescopes_over_an_episode():
    scen = dict(num_obstacles=1, obstacle_box={"pn": [500, 500], "pe": [0, 0], "h": [200, 200]}, **RANGE)
    env = FormationEnv(
        MISSION,
        reward__mission__w_shaping=3.0,
        reward__mission__w_slot=1.0,
        reward__mission__slot_cap=2.0,
        reward__mission__altitude_cap=2.0,
        **scen,
    )
    m = env.reward_cfg.mission
    # slot 2 x 1, altitude 2 x 2, then the cap 2 x (formation 1 + speed 3 + proximity 4 + shaping 3), contact
    assert m.bound == 2.0 * 1 + 2.0 * 2 + 2.0 * (1 + 3 + 4 + 3) + 30.0
    pol = ScriptedPolicy(env)
    obs, _ = env.reset(seed=0)
    near0, shaping, prox = env.task.near[0].copy(), [], []
    while env.agents:
        obs, _, _, _, info = env.step(pol(obs))
        c = [info[a]["reward_components"] for a in env.possible_agents]
        shaping.append([x["shaping"] for x in c])
        prox.append([x["obstacle"] for x in c])
    shaping, near = np.array(shaping), -np.array(prox) / m.w_proximity  # no contact: obstacle = -w near
    assert (near.max(axis=0) > 0.01).all()  # every UAV came near the obstacle
    np.testing.assert_allclose(shaping, m.w_shaping * (np.vstack([near0, near[:-1]]) - near), atol=1e-9)
    np.testing.assert_allclose(shaping.sum(axis=0), m.w_shaping * (near0 - near[-1]), atol=1e-9)
    env0 = FormationEnv(MISSION, reward__mission__w_shaping=0.0, **scen)
    env0.reset(seed=0)
    assert "shaping" not in env0.step(ScriptedPolicy(env0)(env0._observations()))[4]["uav_0"]["reward_components"]


@pytest.mark.parametrize("course_speed", ["actual", "target"])
def test_course_speed_target_makes_the_proximity_independent_of_airspeed(course_speed):
    scen = dict(num_obstacles=1, obstacle_box={"pn": [500, 500], "pe": [10, 10], "h": [200, 200]})
    env = FormationEnv(MISSION, reward__mission__course_speed=course_speed, **scen)
    env.reset(seed=0)
    env.task.pos = np.array([[[400.0, 0.0, 200.0]] * 3])  # 100 m short of the obstacle, heading at it
    near = []
    for speed in (30.0, 40.0, 50.0):
        env.task.vel = np.array([[[speed, 0.0, 0.0]] * 3])
        near.append(env.task._proximity()[0, 0])
    if course_speed == "target":  # the course flown at V_target = 40 m/s for 3 s: 120 m, past the centre
        np.testing.assert_allclose(near, near[1], rtol=1e-12)
        assert near[1] == pytest.approx((1.0 - 10.0 / 50.0) ** 2)  # closest centre distance 10 m
    else:  # at 30 m/s the course stops 10 m short of the closest point: slowing down pays
        assert near[0] < near[1] == pytest.approx(near[2])
    with pytest.raises(ValueError, match="reward.mission.course_speed"):
        load_scenario(MISSION, reward__mission__course_speed="fast")
