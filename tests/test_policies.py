"""The scripted baseline flies the paper's scenario; random and zero policies; tools/fly.py end to end."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jsbsim_env.baselines.policies import ScriptedPolicy, ZeroPolicy, lattice_slots, localise
from jsbsim_env.task.formation_env import FormationEnv
from majppo.episode import RandomPolicy
from majppo.evaluate import evaluate

ROOT = Path(__file__).parents[1]
SEEDS = range(5)


@pytest.fixture(scope="module")
def paper_rows():
    rows = {}
    for name, make in (
        ("scripted", ScriptedPolicy),
        ("zero", ZeroPolicy),
        ("random", lambda e: RandomPolicy(e, seed=0)),
    ):
        rows[name] = evaluate(make(FormationEnv(backend="jsbsim")), lambda: FormationEnv(backend="jsbsim"), SEEDS)
    return rows


def test_scripted_flies_the_paper_scenario_without_collision(paper_rows):
    r = paper_rows["scripted"]
    assert r["collision"] == [0.0] * len(SEEDS)  # no obstacle contact, no crash
    assert r["success"] == [1.0] * len(SEEDS)
    assert r["ep_len"] == [50.0] * len(SEEDS)
    # well inside the paper's Table 1 (MAJPPO: E_d 3098, E_h 971, E_v 116) on these seeds
    assert np.mean(r["E_d"]) < 1500 and np.mean(r["E_h"]) < 400 and np.mean(r["E_v"]) < 200


def test_scripted_beats_random_and_zero(paper_rows):
    s, z, rnd = (np.mean(paper_rows[k]["E_d"]) for k in ("scripted", "zero", "random"))
    assert s < 0.5 * z and s < 0.5 * rnd
    assert np.mean(paper_rows["scripted"]["return"]) > max(
        np.mean(paper_rows["zero"]["return"]), np.mean(paper_rows["random"]["return"])
    )


def test_policies_give_valid_actions_and_reset():
    env = FormationEnv(backend="ode", num_uavs=4, num_obstacles=2)
    obs, _ = env.reset(seed=3)
    for pol in (ScriptedPolicy(env), ZeroPolicy(env), RandomPolicy(env, seed=1)):
        if hasattr(pol, "reset"):
            pol.reset()
        act = pol(obs)
        assert set(act) == set(env.possible_agents)
        for a, v in act.items():
            assert v.dtype == np.float32 and env.action_space(a).contains(v)
    # the scripted policy is deterministic once reset: the same episode twice gives the same actions
    pol = ScriptedPolicy(env)
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=5)
        pol.reset()
        acts = []
        for _ in range(4):
            act = pol(obs)
            acts.append(np.concatenate([act[a] for a in env.possible_agents]))
            obs, *_ = env.step(act)
        runs.append(np.array(acts))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_scripted_reads_no_env_internals():
    """Built from an env that is never reset (it has no obstacles, no state), the policy keeps no
    reference to it and flies another env from that env's observations alone."""
    designer_env = FormationEnv(backend="jsbsim")
    pol = ScriptedPolicy(designer_env)
    assert not hasattr(designer_env, "obstacles")
    assert not any(isinstance(v, FormationEnv) for v in vars(pol).values())
    rows = evaluate(pol, lambda: FormationEnv(backend="jsbsim"), [11])
    assert rows["collision"] == [0.0] and rows["success"] == [1.0]


def test_localise_from_ranges():
    c = np.array([500.0, 30.0, 210.0])
    curved = np.array([[300.0 + 20 * k, 0.5 * k**2, 200.0 + 0.2 * k**3] for k in range(6)])  # not planar
    (est,) = localise(curved, np.linalg.norm(curved - c, axis=1))
    np.testing.assert_allclose(est, c, atol=1e-6)
    planar = curved.copy()
    planar[:, 2] = 200.0  # a level track: the height of the centre is known up to its sign
    cands = localise(planar, np.linalg.norm(planar - c, axis=1))
    assert len(cands) == 2
    np.testing.assert_allclose(sorted(x[2] for x in cands), [190.0, 210.0], atol=1e-6)
    for x in cands:
        np.testing.assert_allclose(x[:2], c[:2], atol=1e-6)
    straight = planar.copy()
    straight[:, 1] = 0.0  # a straight track: a ring of centres around it, all at the true distance
    cands = localise(straight, np.linalg.norm(straight - c, axis=1))
    assert len(cands) == 8
    for x in cands:
        np.testing.assert_allclose(
            np.linalg.norm(straight - x, axis=1), np.linalg.norm(straight - c, axis=1), atol=1e-6
        )


def test_lattice_slots_keep_d_form():
    for n in (2, 3):
        s = lattice_slots(n, 50.0)
        d = np.linalg.norm(s[:, None] - s[None], axis=-1)[np.triu_indices(n, 1)]
        np.testing.assert_allclose(d, 50.0)
    s = lattice_slots(7, 50.0)
    d = np.linalg.norm(s[:, None] - s[None], axis=-1)[np.triu_indices(7, 1)]
    assert d.min() == pytest.approx(50.0) and (np.isclose(d, 50.0)).sum() == 12  # the hexagon and its centre


def test_fly_tool_end_to_end(tmp_path):
    js = tmp_path / "fly.json"
    r = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools/fly.py"),
            "--policy",
            "scripted",
            "--episodes",
            "2",
            "--seed",
            "7",
            "--json",
            str(js),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    for key in ("E_d", "E_h", "E_v", "collision", "success", "return", "mean"):
        assert key in r.stdout
    data = json.loads(js.read_text())
    assert data["seeds"] == [7, 8] and data["policy"] == "scripted" and len(data["episodes"]["E_d"]) == 2
    assert data["summary"]["collision"]["n"] == 2
    r = subprocess.run(
        [sys.executable, str(ROOT / "tools/fly.py"), "--policy", "zero", "--episodes", "1"]
        + ["--set", "env.overrides.no_such_key=1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "no_such_key" in r.stderr
