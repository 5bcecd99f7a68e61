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


def train_tiny(run, *sets):
    args = ["train", "--config", str(ROOT / "configs/train/mission.yaml"), "--out", str(run), "--no-progress"]
    assert cli.main(args + [a for kv in TINY + list(sets) for a in ("--set", kv)]) == 0
    return run


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    return train_tiny(tmp_path_factory.mktemp("conditions") / "tiny")


def test_the_matrix_flies_every_condition_on_the_same_episodes(tiny_run, tmp_path, capsys):
    file = tmp_path / "c.yaml"
    file.write_text('calm: []\nhead_10: ["env.overrides.wind__steady=[-10, 0, 0]"]\node: [env.backend=ode_numba]\n')
    out = tmp_path / "m.json"
    args = ["--run", str(tiny_run), "--conditions", str(file), "--episodes", "2", "--seed", "5000", "--workers", "2"]
    assert conditions.main(args + ["--json", str(out), "--figure", str(tmp_path / "m.png")]) == 0
    r = json.loads(out.read_text())
    assert list(r["conditions"]) == ["calm", "head_10", "ode"] and r["policies"] == ["trained", "scripted"]
    assert (tmp_path / "m.png").stat().st_size > 0
    calm, head = ({k: v["mean"] for k, v in r["conditions"][c]["trained"].items()} for c in ("calm", "head_10"))
    assert calm != head and calm["ep_len"] > 0 and r["conditions"]["ode"]["trained"]["E_d"]["mean"] != calm["E_d"]
    assert r["conditions"]["calm"]["trained"]["E_d"]["per_run"] == [calm["E_d"]]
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


def test_the_baseline_flies_a_condition_of_the_learners_action_as_its_calm(tiny_run, tmp_path):
    file = tmp_path / "c.yaml"
    file.write_text("calm: []\nfade: [env.overrides.action__residual_clearance=1000.0]\n")
    out = tmp_path / "f.json"
    args = ["--run", str(tiny_run), "--conditions", str(file), "--episodes", "1", "--seed", "5000", "--workers", "2"]
    assert conditions.main(args + ["--json", str(out)]) == 0
    r = json.loads(out.read_text())["conditions"]
    assert r["fade"]["scripted"] == r["calm"]["scripted"]  # the baseline has no correction to fade
    assert r["fade"]["trained"]["E_h"] != r["calm"]["trained"]["E_h"]  # the learner's, within 1 km, does


def test_labelled_runs_are_seeds_of_one_policy_and_all_fly_the_first_runs_env(tiny_run, tmp_path):
    from majppo.evaluate import mean_metrics

    second = train_tiny(tmp_path / "second", "train.seed=1")
    gusty = train_tiny(tmp_path / "gusty", "env.overrides.wind__gusts=moderate")
    file = tmp_path / "c.yaml"
    file.write_text("calm: []\n")
    out = tmp_path / "m.json"
    args = ["--run", f"calm={tiny_run}", "--run", f"calm={second}", "--run", f"gusts={gusty}"]
    args += ["--conditions", str(file), "--episodes", "2", "--seed", "5000", "--workers", "2", "--no-baseline"]
    args += ["--json", str(out)]
    assert conditions.main(args + ["--markdown", str(tmp_path / "m.md")]) == 0
    r = json.loads(out.read_text())
    assert r["policies"] == ["calm", "gusts"] and r["env_run"] == str(tiny_run)
    seeds = range(5000, 5002)
    calm, gusts = r["conditions"]["calm"]["calm"], r["conditions"]["calm"]["gusts"]
    assert calm["E_d"]["per_run"] == [mean_metrics(run, "trained", [], seeds)["E_d"] for run in (tiny_run, second)]
    assert calm["E_d"]["mean"] == pytest.approx(np.mean(calm["E_d"]["per_run"]))
    assert calm["E_d"]["ci95"][0] <= calm["E_d"]["mean"] <= calm["E_d"]["ci95"][1]
    # the gust-trained policy flies the first run's calm air, not the gusts of its own training
    assert gusts["E_d"]["per_run"] == [mean_metrics(gusty, "trained", [], seeds, env_run=tiny_run)["E_d"]]
    assert gusts["E_d"]["per_run"] != [mean_metrics(gusty, "trained", [], seeds)["E_d"]]
    assert "| calm | gusts |" in (tmp_path / "m.md").read_text()


def test_transfer_flies_runs_of_both_backends_on_both_from_one_command(tiny_run, tmp_path):
    from majppo.evaluate import mean_metrics

    ode = train_tiny(tmp_path / "ode", "env.backend=ode_numba")
    out = tmp_path / "t.json"
    args = ["--run", f"jsbsim_trained={tiny_run}", "--run", f"ode_trained={ode}", "--no-baseline"]
    args += ["--conditions", str(ROOT / "configs/conditions/backends.yaml"), "--episodes", "2", "--seed", "5000"]
    md = tmp_path / "t.md"
    assert (
        conditions.main(args + ["--workers", "2", "--against", "jsbsim", "--json", str(out), "--markdown", str(md)])
        == 0
    )
    report = json.loads(out.read_text())
    r, gap = report["conditions"], report["differences"]
    seeds = range(5000, 5002)
    # on its own backend each policy scores its own evaluation; on the other one, something else
    for label, run, own, other in [
        ("jsbsim_trained", tiny_run, "jsbsim", "ode"),
        ("ode_trained", ode, "ode", "jsbsim"),
    ]:
        assert r[own][label]["E_d"]["per_run"] == [mean_metrics(run, "trained", [], seeds)["E_d"]]
        assert r[other][label]["E_d"]["per_run"] != r[own][label]["E_d"]["per_run"]
        # --against: per run, the other condition less the named one
        want = r["ode"][label]["E_v"]["per_run"][0] - r["jsbsim"][label]["E_v"]["per_run"][0]
        assert list(gap) == ["ode"] and gap["ode"][label]["E_v"]["per_run"] == [pytest.approx(want)]
    assert "| condition - jsbsim | policy |" in md.read_text() and "| ode | ode_trained | " in md.read_text()


def test_a_report_keeps_the_runs_of_an_earlier_one_as_if_flown_with_them(tiny_run, tmp_path, capsys):
    """The seeds of a label flown in two sessions (the first session's runs gone): the second report,
    given the first, holds what one report of both runs would."""
    second = train_tiny(tmp_path / "second", "train.seed=1")
    file = tmp_path / "c.yaml"
    file.write_text("calm: []\node: [env.backend=ode_numba]\n")
    common = ["--conditions", str(file), "--episodes", "2", "--seed", "5000", "--workers", "2", "--against", "calm"]
    both, first, merged = (tmp_path / f"{n}.json" for n in ("both", "first", "merged"))
    assert conditions.main(["--run", f"p={tiny_run}", "--run", f"p={second}", *common, "--json", str(both)]) == 0
    assert conditions.main(["--run", f"p={tiny_run}", *common, "--json", str(first)]) == 0
    earlier = json.loads(first.read_text())
    earlier["machine"] = earlier["run_machines"][str(tiny_run)] = {**earlier["machine"], "cpu": "Other CPU"}
    first.write_text(json.dumps(earlier))
    md = tmp_path / "m.md"
    args = ["--run", f"p={second}", *common, "--keep", str(first), "--json", str(merged), "--markdown", str(md)]
    assert conditions.main(args) == 0
    a, b = json.loads(both.read_text()), json.loads(merged.read_text())
    assert b["runs"] == a["runs"] == {"p": [str(tiny_run), str(second)]}
    assert b["conditions"]["calm"]["p"] == a["conditions"]["calm"]["p"]
    assert b["conditions"]["ode"]["p"] == a["conditions"]["ode"]["p"]
    assert b["differences"] == a["differences"]
    assert b["run_machines"][str(tiny_run)]["cpu"] == "Other CPU" and "Machines: Other CPU" in md.read_text()
    capsys.readouterr()
    other = [a if a != "5000" else "5001" for a in common]  # other episodes: nothing to keep
    assert conditions.main(["--run", f"p={second}", *other, "--keep", str(first)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --keep {first}: not a report of") and err.count("\n") == 1


def test_against_names_a_condition_of_the_file(tiny_run, capsys):
    args = ["--run", str(tiny_run), "--conditions", str(ROOT / "configs/conditions/backends.yaml"), "--against", "calm"]
    assert conditions.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "--against calm: not a condition of" in err and "['jsbsim', 'ode']" in err and len(err.splitlines()) == 1


def test_a_run_whose_policy_does_not_fit_the_first_runs_env_is_named(tiny_run, tmp_path, capsys):
    two = train_tiny(tmp_path / "two", "env.overrides.num_uavs=2")
    args = ["--run", str(tiny_run), "--run", f"b={two}", "--episodes", "1", "--workers", "1"]
    assert conditions.main(args) == 2
    assert f"--run {two}: its policy's agents, observations or actions are not those of" in capsys.readouterr().err
    assert conditions.main(["--run", f"scripted={tiny_run}"]) == 2
    assert "the label 'scripted' is the baseline's" in capsys.readouterr().err


@pytest.mark.parametrize("file", sorted((ROOT / "configs/conditions").glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_condition_builds_its_env(tiny_run, file):
    from majppo.replay import replay_setup

    for name, sets in conditions.read_conditions(str(file)).items():
        for policy, flown in (("trained", sets), ("scripted", conditions.baseline_sets(sets))):
            env = replay_setup(run=tiny_run, policy=policy, sets=flown)[0]()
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
    np.testing.assert_allclose(windy.uav.airspeed, np.linalg.norm(calm.uav_states[:, 3:6], axis=1), rtol=1e-12)
    assert (
        np.linalg.norm(windy.uav_states[:, 3:6], axis=1) < np.linalg.norm(calm.uav_states[:, 3:6], axis=1)
    ).all()  # headwind
