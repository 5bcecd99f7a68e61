"""tools/conditions.py: a trained policy and the scripted baseline in conditions it was not trained
in, each condition on the same episodes; bad condition files named."""

import json
from pathlib import Path

import numpy as np
import pytest

from majppo import cli
from majppo_helpers import load_tool

ROOT = Path(__file__).parents[1]
conditions = load_tool("conditions")

TINY = [
    "train.iterations=1",
    "train.episodes_per_iteration=2",
    "env.overrides.episode_steps=10",
    "train.rollout=inline",
    "train.eval_episodes=0",
    "ppo.minibatch_size=20",
]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("conditions") / "tiny"
    args = ["train", "--config", str(ROOT / "configs/train/mission.yaml"), "--out", str(run), "--no-progress"]
    assert cli.main(args + [a for kv in TINY for a in ("--set", kv)]) == 0
    return run


def test_the_matrix_flies_every_condition_on_the_same_episodes(tiny_run, tmp_path, capsys):
    file = tmp_path / "c.yaml"
    file.write_text('calm: []\nhead_10: ["env.overrides.wind__steady=[-10, 0, 0]"]\node: [env.backend=ode_numba]\n')
    out = tmp_path / "m.json"
    args = ["--run", str(tiny_run), "--conditions", str(file), "--episodes", "2", "--seed", "5000", "--workers", "2"]
    assert conditions.main(args + ["--json", str(out), "--figure", str(tmp_path / "m.png")]) == 0
    r = json.loads(out.read_text())
    assert list(r["conditions"]) == ["calm", "head_10", "ode"] and r["policies"] == ["trained", "scripted"]
    assert (tmp_path / "m.png").stat().st_size > 0
    calm, head = r["conditions"]["calm"]["trained"], r["conditions"]["head_10"]["trained"]
    assert calm != head and calm["ep_len"] > 0 and r["conditions"]["ode"]["trained"] != calm
    assert "| head_10 |" in capsys.readouterr().out
    # the calm row is the policy's own evaluation on those episodes
    assert (
        cli.main(
            ["eval", "--run", str(tiny_run), "--episodes", "2", "--seed", "5000", "--json", str(tmp_path / "e.json")]
        )
        == 0
    )
    e = json.loads((tmp_path / "e.json").read_text())["summary"]
    assert calm["E_d"] == pytest.approx(e["E_d"]["mean"]) and calm["return"] == pytest.approx(e["return"]["mean"])


@pytest.mark.parametrize("file", sorted((ROOT / "configs/conditions").glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_condition_builds_its_env(tiny_run, file):
    from majppo.replay import replay_setup

    for name, sets in conditions.read_conditions(str(file)).items():
        env = replay_setup(run=tiny_run, policy="scripted", sets=sets)[0]()
        env.reset(seed=1)
        if name == "airframe":  # each UAV its own factors
            assert env.airframe is not None and np.ptp(env.airframe, axis=0).min() > 0
        env.close()


@pytest.mark.parametrize(
    "text, message",
    [
        ("[1, 2]", "expected a mapping at the top level"),
        ("calm: yes", "calm: expected a list of KEY=VALUE strings"),
        ("fast: [ppo.lr=0.1]", "a condition changes env keys only"),
        ('bad: ["env.overrides.wind__gusts=storm"]', "wind.gusts: 'storm' is not one of"),
    ],
)
def test_bad_condition_files_are_named(tiny_run, tmp_path, capsys, text, message):
    file = tmp_path / "c.yaml"
    file.write_text(text + "\n")
    args = ["--run", str(tiny_run), "--conditions", str(file), "--episodes", "1", "--no-baseline", "--workers", "1"]
    assert conditions.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_in_wind_a_start_is_the_calm_start_carried_by_the_air():
    from jsbsim_env import FormationEnv

    calm, windy = (FormationEnv("mission", backend="ode_numba", **kw) for kw in ({}, {"wind__steady": [-10.0, 0, 0]}))
    calm.reset(seed=4)
    windy.reset(seed=4)
    np.testing.assert_allclose(windy.uav.airspeed, np.linalg.norm(calm._x[:, 3:6], axis=1), rtol=1e-12)
    assert (np.linalg.norm(windy._x[:, 3:6], axis=1) < np.linalg.norm(calm._x[:, 3:6], axis=1)).all()  # headwind
