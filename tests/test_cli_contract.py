"""The command-line contract of ``majppo`` and tools/ (majppo.cli_io): ``--json -`` gives JSON alone on
stdout with the report on stderr, one JSON shape per command, and every error is one line naming the
argument, exit status 2, no traceback."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from jsbsim_env.resources import shipped_scenarios
from majppo import cli
from majppo_helpers import TOY, load_tool

ROOT = Path(__file__).parents[1]


def _sets(*kv):
    return [a for item in kv for a in ("--set", item)]


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("contract") / "toy"
    args = ["train", "--config", str(ROOT / "configs/train/toy.yaml"), "--out", str(run), "--no-progress"]
    assert cli.main(args + _sets(*TOY, "train.iterations=1", "train.eval_episodes=0")) == 0
    return run


def json_alone_on_stdout(capsys):
    """The JSON parsed from stdout (all of it) and stderr, where the report went."""
    out = capsys.readouterr()
    return json.loads(out.out), out.err


# ----------------------------------------------------------------------------- --json -


def test_trim_json_to_stdout_is_always_a_list(capsys, tmp_path, monkeypatch):
    trim = load_tool("trim")
    monkeypatch.chdir(tmp_path)
    assert not trim.main(["--backend", "ode", "--airspeed", "25", "--json", "-"])
    data, err = json_alone_on_stdout(capsys)
    assert isinstance(data, list) and len(data) == 1 and data[0]["airspeed"] == 25.0
    assert "Va (m/s)" in err
    assert not trim.main(["--backend", "ode", "--airspeed", "25", "30", "--json", "two.json"])
    assert [r["airspeed"] for r in json.loads((tmp_path / "two.json").read_text())] == [25.0, 30.0]
    assert "Va (m/s)" in capsys.readouterr().out  # without --json - the report stays on stdout


def test_fly_json_to_stdout(capsys, tmp_path, monkeypatch):
    fly = load_tool("fly")
    monkeypatch.chdir(tmp_path)
    argv = ["--policy", "zero", "--episodes", "1", "--set", "env.overrides.episode_steps=3"]
    assert fly.main([*argv, "--json", "-"]) == 0
    data, err = json_alone_on_stdout(capsys)
    assert data["seeds"] == [0] and data["episodes"]["ep_len"] == [3.0]
    assert "E_d" in err and "mean" in err
    assert not (tmp_path / "-").exists()


def test_crossval_json_to_stdout(capsys, tmp_path, monkeypatch):
    crossval = load_tool("crossval")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(crossval.cv, "all_cases", lambda episodes, seed: crossval.cv.open_loop_cases()[:1])
    monkeypatch.setattr(crossval, "step_responses", lambda: {})
    assert crossval.main(["--json", "-"]) == 0
    data, err = json_alone_on_stdout(capsys)
    assert list(data["cases"]) == ["trim_hold_25"] and data["passed"]
    assert "overall: PASS" in err
    assert not (tmp_path / "-").exists()


def test_eval_json_to_stdout(toy_run, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["eval", "--run", str(toy_run), "--episodes", "2", "--seed", "4", "--json", "-"]) == 0
    data, err = json_alone_on_stdout(capsys)
    assert data["seeds"] == [4, 5] and len(data["episodes"]["return"]) == 2
    assert "mean" in err and "return" in err
    assert not (tmp_path / "-").exists()


def test_eval_flies_the_runs_policy_in_its_env_changed_by_set(toy_run, tmp_path):
    def ev(name, *sets):
        args = ["eval", "--run", str(toy_run), "--episodes", "2", "--seed", "4", "--json", str(tmp_path / name)]
        assert cli.main(args + _sets(*sets)) == 0
        return json.loads((tmp_path / name).read_text())["episodes"]

    own = ev("own.json")
    assert ev("same.json", "env.overrides.episode_len=20") == own  # the run's own value: its own env
    assert ev("wide.json", "env.overrides.d_form=2.0")["return"] != own["return"]


# ----------------------------------------------------------------------------- errors


def cli_error(capsys, call, arg: str) -> str:
    """Run a command that must fail on `arg`: exit status 2, no traceback, and a last stderr line
    ``error: ...`` naming the argument (argparse's own errors put the usage line before it)."""
    try:
        code = call()
    except SystemExit as e:  # argparse
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert "error: " in last and arg in last, err
    return last


def test_majppo_eval_errors(toy_run, tmp_path, capsys):
    def ev(*a):
        return lambda: cli.main(["eval", *a])

    cli_error(capsys, ev("--run", str(tmp_path / "nowhere")), "--run")
    (tmp_path / "empty").mkdir()
    assert "no checkpoint" in cli_error(capsys, ev("--run", str(tmp_path / "empty")), "--run")
    cli_error(capsys, ev("--run", str(toy_run), "--checkpoint", str(tmp_path / "x.pt")), "--checkpoint")
    (tmp_path / "junk.pt").write_text("not a checkpoint")
    cli_error(capsys, ev("--run", str(toy_run), "--checkpoint", str(tmp_path / "junk.pt")), "--checkpoint")
    cli_error(capsys, ev("--run", str(toy_run), "--episodes", "0"), "--episodes")
    cli_error(capsys, ev("--run", str(toy_run), "--seed", "-1"), "--seed")
    cli_error(capsys, ev("--run", str(toy_run), "--backend", "bogus"), "--backend")
    assert "env keys only" in cli_error(capsys, ev("--run", str(toy_run), "--set", "ppo.lr=1"), "--set ppo.lr=1")
    cli_error(capsys, ev("--run", str(toy_run), "--set", "env.overrides.bogus=1"), "--set env.overrides.bogus=1")
    cli_error(capsys, ev("--run", str(toy_run), "--set", "env.bogus=1"), "env.bogus")
    last = cli_error(capsys, ev("--run", str(toy_run), "--set", "env.overrides.n_agents=4"), "env.overrides.n_agents")
    assert "cannot fly this env" in last
    cli_error(capsys, ev("--run", str(toy_run), "--json", str(tmp_path / "no/dir/e.json")), "--json")


def test_majppo_train_errors(tmp_path, capsys):
    def train(*a):
        return lambda: cli.main(["train", "--out", str(tmp_path / "run"), "--no-progress", *a])

    toy = str(ROOT / "configs/train/toy.yaml")
    cli_error(capsys, train("--config", str(tmp_path / "missing.yaml")), "--config")
    (tmp_path / "bad.yaml").write_text("ppo: [1, 2\n")
    cli_error(capsys, train("--config", str(tmp_path / "bad.yaml")), "--config")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    cli_error(capsys, train("--config", str(tmp_path / "list.yaml")), "--config")
    cli_error(capsys, train("--config", toy, "--workers", "0"), "--workers")
    cli_error(capsys, train("--config", toy, "--seed", "-3"), "--seed")
    cli_error(capsys, train("--config", toy, "--set", "ppo.lrr=1"), "ppo.lrr")
    cli_error(capsys, train("--config", toy, "--set", "env.backend=bogus"), "env")
    cli_error(capsys, train("--config", toy, "--backend", "bogus"), "--backend bogus")
    # --backend is the simulator in every command; the rollout engine is --rollout
    assert "--rollout ray" in cli_error(capsys, train("--config", toy, "--backend", "ray"), "--backend ray")
    cli_error(capsys, train("--config", toy, "--rollout", "bogus"), "--rollout")
    assert not (tmp_path / "run").exists()  # the checks come before anything is written


def test_majppo_train_backend_and_rollout_flags(tmp_path):
    """--backend overrides env.backend (the simulator, as in eval and replay), --rollout train.rollout;
    both are saved in the run's config.yaml."""
    import yaml

    run = tmp_path / "run"
    args = [
        "train",
        "--config",
        str(ROOT / "configs/train/toy.yaml"),
        "--out",
        str(run),
        "--no-progress",
        *_sets(*TOY, "train.iterations=1", "train.eval_episodes=0", "env.backend=other", "train.rollout=process"),
    ]
    assert cli.main(args + ["--backend", "numpy", "--rollout", "inline"]) == 0
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["env"]["backend"] == "numpy" and cfg["train"]["rollout"] == "inline"


def test_majppo_replay_errors(tmp_path, capsys):
    def replay(*a):
        return lambda: cli.main(["replay", "--rrd", str(tmp_path / "r.rrd"), *a])

    cli_error(capsys, replay("--policy", "zero", "--episodes", "0"), "--episodes")
    cli_error(capsys, replay("--policy", "zero", "--config", str(tmp_path / "missing.yaml")), "--config")
    cli_error(capsys, replay("--run", str(tmp_path / "nowhere")), "--run")
    cli_error(capsys, replay("--policy", "zero", "--run", str(tmp_path / "nowhere")), "--run")


def test_tool_errors(tmp_path, capsys):
    trim, fly, crossval = load_tool("trim"), load_tool("fly"), load_tool("crossval")
    cli_error(capsys, lambda: trim.main(["--aircraft", "cessna999"]), "--aircraft")
    cli_error(capsys, lambda: trim.main(["--airspeed", "-5"]), "--airspeed")
    cli_error(capsys, lambda: fly.main(["--episodes", "0"]), "--episodes")
    cli_error(capsys, lambda: fly.main(["--scenario", str(tmp_path / "missing.yaml")]), "--scenario")
    cli_error(capsys, lambda: fly.main(["--set", "env.overrides.no_such_key=1"]), "--set")
    cli_error(capsys, lambda: fly.main(["--set", "novalue"]), "--set")
    cli_error(capsys, lambda: fly.main(["--set", "episode_steps=3"]), "--set episode_steps=3")  # majppo's keys
    cli_error(capsys, lambda: fly.main(["--set", "train.seed=3"]), "--set train.seed=3")  # env keys only
    cli_error(capsys, lambda: fly.main(["--json", str(tmp_path / "no/dir/f.json")]), "--json")
    if "mission" in shipped_scenarios():  # its bearing-and-range sensor is not what the scripted policy reads
        cli_error(capsys, lambda: fly.main(["--scenario", "mission", "--policy", "scripted"]), "--policy scripted")
    cli_error(capsys, lambda: crossval.main(["--sim-hz", "7"]), "--sim-hz")
    cli_error(capsys, lambda: crossval.main(["--episodes", "-1"]), "--episodes")
    cli_error(capsys, lambda: crossval.main(["--json", str(tmp_path / "no/dir/c.json")]), "--json")


def test_plots_and_bench_errors(tmp_path, capsys):
    plots = load_tool("plots")
    cli_error(
        capsys,
        lambda: plots.main(["--policy", "zero", "--out", str(tmp_path / "p"), "--set", "env.no_such_key=1"]),
        "env.no_such_key",
    )
    cli_error(capsys, lambda: plots.main([str(tmp_path / "nowhere"), "--out", str(tmp_path / "p")]), "nowhere")
    # bench in a subprocess: loading it sets the BLAS thread variables of the process
    r = subprocess.run(
        [sys.executable, str(ROOT / "tools/bench.py"), "--json", str(tmp_path / "no/dir/b.json")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"error: --json {tmp_path / 'no/dir/b.json'}: directory {tmp_path / 'no/dir'} does not exist"
    ]


def test_random_policy_flies_the_same_episode_in_fly_replay_and_plots(tmp_path):
    """An episode of --policy random is a function of its seed: tools/fly.py's second episode from
    seed 1000 is the episode majppo replay and tools/plots.py (both majppo.replay.replay_setup) fly
    from seed 1001 alone."""
    from majppo.episode import play_episode
    from majppo.replay import replay_setup

    fly = load_tool("fly")
    out = tmp_path / "fly.json"
    argv = ["--policy", "random", "--seed", "1000", "--episodes", "2", "--backend", "ode"]
    sets = ["env.overrides.episode_steps=4"]  # one --set grammar: the same values to both
    assert fly.main([*argv, "--set", *sets, "--json", str(out)]) == 0
    flown = json.loads(out.read_text())["episodes"]["return"]
    factory, _, make_policy = replay_setup(policy="random", sets=sets, backend="ode")
    env = factory()
    try:
        alone = [play_episode(env, make_policy(env), seed).total_return for seed in (1001, 1000)]
    finally:
        env.close()
    assert alone == [flown[1], flown[0]]
    assert flown[0] != flown[1]  # the two seeds fly different actions


def test_fly_and_majppo_read_a_set_alike():
    """``--set KEY=VALUE`` is one grammar: tools/fly.py builds the env majppo's commands build from
    the same values (majppo.config.apply_overrides): nested scenario keys, the scenario, the backend."""
    import dataclasses

    from jsbsim_env import FormationEnv
    from majppo.replay import replay_setup

    fly = load_tool("fly")
    sets = [
        "env.scenario=tracking",
        "env.backend=ode",
        "env.overrides.num_obstacles=2",
        "env.overrides.reward__variant=paper",
    ]
    scenario, overrides = fly.parse_sets(sets)
    assert (scenario, overrides) == ("tracking", {"num_obstacles": 2, "reward__variant": "paper", "backend": "ode"})
    envs = [FormationEnv(config=scenario, **overrides), replay_setup(policy="random", sets=sets)[0]()]
    try:
        a, b = (dataclasses.asdict(e.scenario) for e in envs)
    finally:
        for e in envs:
            e.close()
    assert a == b and a["num_obstacles"] == 2 and a["reward"]["variant"] == "paper" and a["backend"] == "ode"
    whole = fly.parse_sets(["env.overrides={episode_steps: 7}", "env.overrides.num_obstacles=3"])[1]
    assert whole == {"episode_steps": 7, "num_obstacles": 3}  # a mapping, then a key of it: as majppo's
