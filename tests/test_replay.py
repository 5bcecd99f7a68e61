"""majppo replay: a tiny trained checkpoint of the real FormationEnv and hand-written policies give
valid .rrd files; deterministic; clear errors."""

import subprocess
import sys
from pathlib import Path

import pytest

from majppo import cli
from majppo import replay as replay_module
from test_recording import chunks, rows, verify

ROOT = Path(__file__).parents[1]
STEPS = 10
TINY = [
    "train.iterations=1",
    "train.episodes_per_iteration=2",
    f"env.overrides.episode_steps={STEPS}",
    "env.backend=jsbsim",
    "train.rollout=inline",
    "train.workers=1",
    "train.eval_episodes=0",
    "model.lstm_hidden=16",
    "model.fc_hidden=16",
    "ppo.epochs=1",
    "ppo.minibatch_size=20",
    "train.checkpoint_every=1",
]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """One PPO iteration of 2 episodes of 10 steps on the JSBSim formation env (a real checkpoint)."""
    run = tmp_path_factory.mktemp("replay") / "tiny"
    args = ["train", "--config", str(ROOT / "configs/train/quick.yaml"), "--out", str(run), "--no-progress"]
    assert cli.main(args + [a for kv in TINY for a in ("--set", kv)]) == 0
    assert (run / "checkpoints/last.pt").exists()
    return run


def replay(*args) -> int:
    return cli.main(["replay", *args])


def test_replay_trained_checkpoint(tiny_run, tmp_path, capsys):
    out = tmp_path / "trained.rrd"
    assert replay("--run", str(tiny_run), "--episodes", "2", "--seed", "5", "--rrd", str(out)) == 0
    text = capsys.readouterr().out
    assert f"wrote {out}" in text and f"rerun {out}" in text and "policy trained" in text
    assert text.count(f"{STEPS} steps") == 2
    verify(out)
    ch = chunks(out)
    for E in ("/episode_0", "/episode_1"):
        assert rows(ch, f"{E}/plots/reward/total", "Scalars:scalars") == STEPS
        assert rows(ch, f"{E}/world/uav_2", "Transform3D:translation") == STEPS + 1
    # mean actions: the same seeds replay the same episodes
    assert replay("--run", str(tiny_run), "--episodes", "2", "--seed", "5", "--rrd", str(tmp_path / "again.rrd")) == 0
    again = capsys.readouterr().out
    assert [ln for ln in again.splitlines() if ln.startswith("episode")] == [
        ln for ln in text.splitlines() if ln.startswith("episode")
    ]


def test_replay_default_path_is_in_the_run(tiny_run, capsys):
    assert replay("--run", str(tiny_run), "--seed", "1") == 0
    verify(tiny_run / "replay.rrd")
    assert f"rerun {tiny_run / 'replay.rrd'}" in capsys.readouterr().out


@pytest.mark.parametrize("policy", ["zero", "random"])
def test_replay_hand_written_policies(policy, tmp_path, capsys):
    out = tmp_path / f"{policy}.rrd"
    assert replay("--policy", policy, "--set", "env.overrides.episode_steps=4", "--rrd", str(out), "--seed", "2") == 0
    verify(out)
    assert rows(chunks(out), "/episode_0/plots/command/delta_t", "Scalars:scalars") == 4
    first = capsys.readouterr().out
    assert replay("--policy", policy, "--set", "env.overrides.episode_steps=4", "--rrd", str(out), "--seed", "2") == 0
    assert capsys.readouterr().out == first  # random is seeded too


def test_replay_scripted_policy_or_a_clear_error(tmp_path, capsys, monkeypatch):
    out = tmp_path / "scripted.rrd"
    try:
        from jsbsim_env.baselines.policies import ScriptedPolicy  # noqa: F401 - imported to see whether it can be

        available = True
    except ImportError:
        available = False
    code = replay("--policy", "scripted", "--set", "env.overrides.episode_steps=3", "--rrd", str(out))
    if available:
        assert code == 0
        verify(out)
    else:
        assert (
            code == 2
            and "--policy scripted needs jsbsim_env.baselines.policies:ScriptedPolicy" in capsys.readouterr().err
        )
    monkeypatch.setattr(replay_module, "SCRIPTED_POLICY", "jsbsim_env.no_such_module:ScriptedPolicy")
    assert replay("--policy", "scripted", "--rrd", str(tmp_path / "x.rrd")) == 2
    assert "use --policy random" in capsys.readouterr().err


def test_replay_flies_the_baseline_on_a_learners_scenario(tmp_path, capsys):
    """--run RUN --policy scripted|zero: the run's scenario, with the sensor and actions they fly (the
    mission's learner reads another obstacle sensor and corrects the baseline's commands)."""
    import yaml

    from majppo.config import load_config

    run = tmp_path / "run"
    run.mkdir()
    sets = ["env.overrides.action__prior=scripted", "env.overrides.episode_steps=3"]
    (run / "config.yaml").write_text(yaml.safe_dump(load_config("configs/train/mission.yaml", sets).to_dict()))
    for policy in ("scripted", "zero"):
        assert replay("--run", str(run), "--policy", policy, "--rrd", str(tmp_path / f"{policy}.rrd")) == 0
        assert "3 steps" in capsys.readouterr().out
    bad = ["--set", "env.overrides.observation__obstacle_sensor=approach"]  # --set wins, and is refused clearly
    assert replay("--run", str(run), "--policy", "scripted", *bad, "--rrd", str(tmp_path / "x.rrd")) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "set observation.obstacle_sensor to range" in err


def test_replay_errors(tmp_path, capsys):
    assert replay("--rrd", str(tmp_path / "a.rrd")) == 2
    assert "give --run RUN_DIR or --policy" in capsys.readouterr().err
    assert replay("--policy", "trained") == 2
    assert "needs --run" in capsys.readouterr().err
    assert replay("--run", str(tmp_path / "nowhere")) == 2
    assert "--run" in (err := capsys.readouterr().err) and "no such run directory" in err
    toy = ["--set", "env.factory=majppo.toy:ToyFormationEnv", "--set", "env.backend=numpy"]
    assert replay("--policy", "zero", *toy, "--rrd", str(tmp_path / "toy.rrd")) == 2
    assert "cannot record" in capsys.readouterr().err


def test_replay_console_script_help():
    r = subprocess.run(
        [sys.executable, "-m", "majppo.cli", "replay", "--help"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0 and "--spawn" in r.stdout and "--episodes" in r.stdout


def test_zero_policy_means_trim_throttle_as_in_fly():
    """One zero policy for majppo replay, tools/plots.py (both through replay_setup) and tools/fly.py:
    zero pitch and bank at the trim throttle of V_target (the table row of docs/environments.md), not throttle 0."""
    import numpy as np

    from jsbsim_env.baselines.policies import ZeroPolicy

    factory, name, make_policy = replay_module.replay_setup(policy="zero")
    env = factory()
    try:
        obs, _ = env.reset(seed=0)
        policy = make_policy(env)
        assert isinstance(policy, ZeroPolicy)
        act, ref = policy(obs), ZeroPolicy(env)(obs)
        for a in env.possible_agents:
            np.testing.assert_array_equal(act[a], ref[a])
            assert act[a][:2].tolist() == [0.0, 0.0] and 0.4 < act[a][2] < 0.6  # trim at 40 m/s: 0.53
    finally:
        env.close()
