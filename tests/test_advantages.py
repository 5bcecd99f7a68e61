"""experiments/advantages.py: the share of a batch's advantage variance in the episodes that lose a UAV,
before and after the robust normalisation; the CLI contract."""

import json
from pathlib import Path

import pytest
import torch

from majppo import cli
from majppo_helpers import load_tool

ROOT = Path(__file__).parents[1]
advantages = load_tool("advantages", "experiments")


def test_loss_share_of_a_known_batch():
    adv = torch.tensor([[[1.0, -1.0, 0.0], [10.0, -10.0, 99.0]]])  # 1 agent, 2 episodes, 3 steps
    mask = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 0.0]])  # the second episode is 2 steps long
    # mean over the 5 valid steps 0; squared deviations 1 + 1 + 0 and 100 + 100
    assert advantages.loss_share(adv, mask, torch.tensor([False, True])) == pytest.approx(200 / 202)
    assert advantages.loss_share(adv, mask, torch.tensor([False, False])) == 0.0


def test_the_tool_reads_a_run_and_leaves_it_as_it_was(tmp_path, capsys):
    run = tmp_path / "run"
    sets = ["train.iterations=1", "train.episodes_per_iteration=3", "train.eval_episodes=0", "train.rollout=inline"]
    sets += ["env.overrides.episode_steps=6", "ppo.minibatch_size=20", "train.checkpoint_every=1"]
    args = ["train", "--config", str(ROOT / "configs/train/mission.yaml"), "--out", str(run), "--no-progress"]
    assert cli.main(args + [a for kv in sets for a in ("--set", kv)]) == 0
    capsys.readouterr()
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    assert advantages.main(["--run", str(run), "--iterations", "1", "--clip", "5", "--json", "-"]) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)  # the JSON alone on stdout, the report on stderr
    assert "of the advantage variance" in out.err
    assert data["episodes"] == 3 and data["checkpoint_iteration"] == 1
    assert 0.0 <= data["loss_share"] <= 1.0 and data["std"] > 0
    assert set(data["clipped"]) == {"5.0"} and 0 <= data["clipped"]["5.0"]["clipped_fraction"] < 1
    assert before == {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}


@pytest.mark.parametrize(
    "argv, message",
    [(["--run", "nope"], "error: --run nope"), (["--run", "x", "--clip", "0"], "error: --clip")],
)
def test_errors_are_one_line(argv, message, capsys):
    assert advantages.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1
