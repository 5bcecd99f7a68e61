"""majppo.run.Run: a run directory's config, env factory, checkpoints and trained policy, and the
one-line errors naming the argument that is wrong."""

import pytest

from majppo import cli_io
from majppo.policy import EnvSpec
from majppo.run import Run
from majppo.trainer import Trainer, load_run_config
from majppo_helpers import toy_config


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("run") / "toy"
    t = Trainer(toy_config("train.iterations=2", "train.rollout=inline"), run, progress=False)
    t.train()
    t.close()
    return run


def test_a_run_reads_its_config_checkpoints_policy_and_env(toy_run):
    run = Run(toy_run)
    assert run.config == load_run_config(toy_run)
    assert run.latest_checkpoint() == toy_run / "checkpoints/last.pt" == run.checkpoint()
    assert run.iteration() == 2 == run.load_checkpoint()["iteration"]
    first = sorted((toy_run / "checkpoints").glob("iter_*.pt"))[0]
    assert run.policy(first).iteration == 1 and run.policy().iteration == 2  # a named one, the latest
    env = run.env_factory()()
    try:
        assert run.policy().spec.fits(EnvSpec.from_env(env))
    finally:
        env.close()
    assert run.env_factory(["env.overrides.episode_len=7"]).overrides["episode_len"] == 7  # majppo's --set


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda d: Run(d / "nowhere").checkpoint(), "--run {d}/nowhere: no such run directory"),
        (lambda d: Run(d).checkpoint(), "--run {d}: no checkpoint in {d}/checkpoints"),
        (lambda d: Run(d).policy(d / "x.pt"), "--checkpoint {d}/x.pt: no such file"),
        (lambda d: Run(d).config_dict(), "--run {d}: {d}/config.yaml does not exist"),
        (lambda d: Run(d, arg="run").config_dict(), "run {d}: {d}/config.yaml does not exist"),
    ],
)
def test_bad_runs_are_named_in_one_line(tmp_path, make, message):
    with pytest.raises(cli_io.UsageError) as e:
        make(tmp_path)
    assert str(e.value) == message.format(d=tmp_path)


def test_a_file_that_is_no_checkpoint_is_named(tmp_path):
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints/last.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(cli_io.UsageError, match=r"^--run .*last\.pt"):
        Run(tmp_path).policy()
    with pytest.raises(cli_io.UsageError, match=r"^--checkpoint .*last\.pt"):
        Run(tmp_path).policy(tmp_path / "checkpoints/last.pt")
