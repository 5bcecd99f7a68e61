"""tools/terms.py: a trained run's reward components and airspeed error per stretch, beside the
scripted baseline's on the same episodes; the CLI contract."""

import importlib.util
import json
from pathlib import Path

import pytest

from majppo import cli

ROOT = Path(__file__).parents[1]
spec = importlib.util.spec_from_file_location("terms", ROOT / "tools/terms.py")
terms = importlib.util.module_from_spec(spec)
spec.loader.exec_module(terms)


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
