"""experiments/terms.py: a trained run's reward components and airspeed error per stretch, beside the
scripted baseline's on the same episodes; experiments/residuals.py: its corrections against the
baseline's command; the CLI contract of both."""

import json
from pathlib import Path

import numpy as np
import pytest

from majppo import cli
from majppo_helpers import load_tool

ROOT = Path(__file__).parents[1]
terms, residuals = load_tool("terms", "experiments"), load_tool("residuals", "experiments")


@pytest.fixture(scope="module")
def mission_run(tmp_path_factory):
    """One iteration of the mission configuration (the residual learner on the baseline), 6 steps."""
    run = tmp_path_factory.mktemp("terms") / "run"
    sets = ["train.iterations=1", "train.episodes_per_iteration=2", "train.eval_episodes=0", "train.rollout=inline"]
    sets += ["env.overrides.episode_steps=6", "ppo.minibatch_size=20", "train.checkpoint_every=1"]
    args = ["train", "--config", str(ROOT / "configs/train/mission.yaml"), "--out", str(run), "--no-progress"]
    assert cli.main(args + [a for kv in sets for a in ("--set", kv)]) == 0
    return run


def test_terms_of_the_run_beside_the_baseline(mission_run, capsys):
    assert terms.main(["--run", str(mission_run), "--episodes", "2", "--stretch", "3", "--json", "-"]) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)  # the JSON alone on stdout, the table on stderr
    assert "trained / scripted" in out.err
    assert set(data["trained"]) == set(data["scripted"])
    assert {"slot", "speed", "obstacle", "|V - V_target|"} <= set(data["trained"]) and "terminal" not in data["trained"]
    for policy in ("trained", "scripted"):
        for column, values in data[policy].items():
            assert len(values) == 2, column  # 6 steps in stretches of 3
            assert column == "|V - V_target|" or all(v <= 0 for v in values if column != "shaping")
    # the learner starts at the baseline: a fresh actor's corrections are small, not zero
    assert data["trained"]["speed"] == pytest.approx(data["scripted"]["speed"], rel=0.2, abs=0.05)


def test_terms_errors_are_one_line(tmp_path, capsys):
    assert terms.main(["--run", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --run") and err.count("\n") == 1


def test_residuals_of_the_run_against_the_baselines_command(mission_run, capsys):
    args = ["--run", str(mission_run), "--episodes", "2", "--near", "1e6", "--far", "1e6", "--json", "-"]
    assert residuals.main(args) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)
    assert "corrections of the baseline's command" in out.err
    assert data["near"]["steps"] == 2 * 6 * 3 and data["far"] == {"steps": 0}  # every step within 1e6 m
    for ch in residuals.CHANNELS:
        c = data["near"][ch]
        assert abs(c["mean"]) <= c["mean_abs"] <= 1.0 and -1.0 <= c["correlation"] <= 1.0
        assert 0 < c["mean_abs"] < 0.05  # a fresh actor corrects the baseline by little, not by nothing


def test_the_relation_of_corrections_to_the_prior_on_a_known_line():
    rng = np.random.default_rng(0)
    prior = rng.uniform(-0.5, 0.5, size=(200, 3))
    corr = -0.2 * prior + np.array([0.01, 0.0, -0.02])
    bound = np.array([0.25, 0.25, 0.5])
    rel = residuals.relation(prior, corr, bound)
    for k, ch in enumerate(residuals.CHANNELS):
        assert rel[ch]["slope"] == pytest.approx(-0.2) and rel[ch]["correlation"] == pytest.approx(-1.0)
        assert rel[ch]["mean"] == pytest.approx(corr[:, k].mean() / bound[k])
        assert rel[ch]["mean_abs"] == pytest.approx(np.abs(corr[:, k]).mean() / bound[k])


def test_residuals_errors_are_one_line(mission_run, tmp_path, capsys):
    for args, start in (
        (["--run", str(tmp_path / "nope")], "error: --run"),
        (["--run", str(mission_run), "--near", "100", "--far", "50"], "error: --far 50.0: below --near 100.0"),
    ):
        assert residuals.main(args) == 2
        err = capsys.readouterr().err
        assert err.startswith(start) and err.count("\n") == 1
    with pytest.raises(SystemExit):
        residuals.main(["--run", str(mission_run), "--near", "-3"])
    assert "must be a finite number > 0" in capsys.readouterr().err


def test_residuals_list_the_steps_of_one_episode(mission_run, capsys):
    assert residuals.main(["--run", str(mission_run), "--episode", "5001", "--json", "-"]) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)
    assert f"episode 5001, {data['end']}" in out.err and data["end"] == "truncated"  # 6 steps, no loss
    assert [(r["step"], r["uav"]) for r in data["steps"]] == [(t, i) for t in range(1, 7) for i in range(3)]
    summary = residuals.corrections(str(mission_run), [5001])
    for r, prior in zip(data["steps"], summary["prior"], strict=True):  # the same flight as the summary's
        assert r["prior"] == prior.tolist() and all(abs(c) <= 1.0 for c in r["correction"])


def test_the_losses_summarise_the_last_steps_of_each_uav_lost_at_an_obstacle(mission_run, capsys):
    # two episodes of 10 steps and 2 UAVs; in the second UAV 1 meets an obstacle
    steps, uavs = np.tile(np.repeat(np.arange(1, 11), 2), 2), np.tile([0, 1], 20)
    episode = np.repeat([7, 8], 20)
    prior = np.zeros((40, 3))
    prior[:, 0] = np.where(steps > 6, -0.3, 0.1)  # a dive commanded in the last 4 steps
    corr = np.zeros((40, 3))
    corr[:, 0] = np.where(steps > 6, 0.2, -0.5)  # two thirds of it taken back
    nearest = 100.0 - 10.0 * steps
    got = dict(prior=prior, correction=corr, nearest=nearest, step=steps, uav=uavs, episode=episode)
    got.update(seeds=[7, 8], end=["truncated", "obstacle contact: UAV [1]"], contact=[[], [1]])
    (row,) = residuals.losses(got, last=4)
    assert (row["episode"], row["uav"], row["nearest"]) == (8, 1, [30.0, 0.0])
    assert row["prior"]["theta"] == pytest.approx(-0.3) and row["correction"]["theta"] == pytest.approx(0.2)
    assert row["theta_taken_back"] == pytest.approx(2 / 3)
    got["prior"][:, 0] = np.where(steps > 6, -0.04, 0.1)  # a level flight's pitch is no dodge: no share
    assert residuals.losses(got, last=4)[0]["theta_taken_back"] is None
    # the listing of a run: its 6-step episodes lose no UAV
    assert residuals.main(["--run", str(mission_run), "--episodes", "2", "--losses", "--json", "-"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["losses"] == [] and "lost at an obstacle in episodes 5000-5001" in out.err


def test_terms_speed_error_is_the_airspeed_one_of_E_v():
    """In wind the ground speed is not the airspeed: the column is what E_v adds up at each step."""
    from jsbsim_env import FormationEnv

    env = FormationEnv("mission", backend="ode", wind__steady=[-10.0, 0.0, 0.0])  # a 10 m/s headwind
    env.reset(seed=0)
    for _ in range(3):
        before = env.task.metric_sums[0, 2]
        env.step({a: np.array([0.0, 0.0, 0.5], np.float32) for a in env.agents})
        assert terms.speed_error(env) == pytest.approx(env.task.metric_sums[0, 2] - before, rel=1e-9)
    ground = np.abs(np.linalg.norm(env.uav_states[:, 3:6], axis=1) - env.scenario.V_target).mean()
    assert abs(ground - terms.speed_error(env)) > 5.0  # the wind shows: the ground speed's would differ
    env.close()
