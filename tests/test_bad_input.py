"""Bad input of every shape (hypothesis): scenario YAML and overrides, training config keys and
``--set`` values, actions, command-line arguments. Each either works or stops with the project's
named error (ScenarioError, ConfigError, a ValueError naming the action, or the commands' one line on
stderr with exit status 2): no other exception, no traceback, no hang, and no run directory left
that a later run would take for a real one. The examples hypothesis found are kept as plain tests
(the ``test_found_*`` ones)."""

import contextlib
import dataclasses
import io
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from jsbsim_env import FormationEnv, Scenario, ScenarioError, load_scenario
from majppo import cli, factories
from majppo.config import Config, ConfigError, apply_overrides, config_from_dict
from majppo.trainer import Trainer
from majppo_helpers import TOY, toy_config

ROOT = Path(__file__).parents[1]
FAST = settings(
    max_examples=150, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)
SLOW = settings(  # the slow-marked ones: each example that works trains or evaluates
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

# ----------------------------------------------------------------------------- values

NUMBERS = st.one_of(
    st.integers(),
    st.integers(-3, 3),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 0.5, 1e-9, 1e308, -1e308, 2**63, 2**64, 10**30]),
)
WORDS = st.one_of(
    st.text(max_size=8),
    st.sampled_from(["", "none", "jsbsim", "ode", "paper", "range", "scripted", "1e-4", ".nan", "[1, 2]", "{a: 1}"]),
)
SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, WORDS)
VALUES = st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(WORDS, inner, max_size=3), max_leaves=6
)


def _dotted_keys(d: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in d.items():
        out.append(prefix + k)
        if isinstance(v, dict) and v and all(isinstance(x, str) for x in v):
            out += _dotted_keys(v, f"{prefix}{k}.")
    return out


SCENARIO_KEYS = _dotted_keys(dataclasses.asdict(Scenario()))
CONFIG_KEYS = [k for k in _dotted_keys(Config().to_dict()) if "." in k]


def _set_dotted(data: dict, key: str, value) -> None:
    parts = key.split(".")
    node = data
    for p in parts[:-1]:
        nxt = node.get(p)
        if not isinstance(nxt, dict):
            nxt = node[p] = {}
        node = nxt
    node[parts[-1]] = value


def scenario_or_error(fn):
    """fn() gives a Scenario or raises ScenarioError; anything else fails the test."""
    try:
        s = fn()
    except ScenarioError as e:
        assert str(e) and "\n" not in str(e).strip(), str(e)
        return None
    assert isinstance(s, Scenario)
    return s


# ----------------------------------------------------------------------------- scenario


@FAST
@given(st.dictionaries(st.one_of(st.sampled_from(SCENARIO_KEYS), WORDS), VALUES, max_size=4))
def test_scenario_mappings_load_or_are_named(items):
    data: dict = {}
    for k, v in items.items():
        _set_dotted(data, k, v)
    scenario_or_error(lambda: load_scenario(data))


@FAST
@given(st.sampled_from(SCENARIO_KEYS), VALUES)
def test_scenario_overrides_load_or_are_named(key, value):
    scenario_or_error(lambda: load_scenario("paper", **{key.replace(".", "__"): value}))


YAML_TEXT = st.one_of(
    st.text(max_size=60),
    st.builds(lambda k, v: f"{k}: {v}\n", st.sampled_from(SCENARIO_KEYS), st.text(max_size=12)),
    st.builds(lambda d: yaml.safe_dump(d), st.dictionaries(st.sampled_from(SCENARIO_KEYS), VALUES, max_size=3)),
    st.sampled_from(["[1, 2]", "- a\n- b\n", "a: [", "num_uavs: !!python/object:os.system x", "\t: :", "{"]),
)


@FAST
@given(YAML_TEXT)
@example("a: [")  # found: a YAML syntax error escaped as yaml.YAMLError
def test_scenario_files_load_or_are_named(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("scn") / "s.yaml"
    path.write_text(text)
    s = scenario_or_error(lambda: load_scenario(str(path)))
    if s is not None:
        assert s.to_dict() == load_scenario(s).to_dict()  # what loaded is a scenario that loads again


def test_found_a_scenario_file_that_is_not_yaml_is_a_scenario_error(tmp_path):
    (tmp_path / "s.yaml").write_text("num_uavs: [")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(str(tmp_path / "s.yaml"))
    (tmp_path / "t.yaml").write_text("num_uavs: !!python/object:os.system x")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(str(tmp_path / "t.yaml"))


# ----------------------------------------------------------------------------- training config


def config_or_error(fn):
    try:
        cfg = fn()
    except ConfigError as e:
        assert str(e) and "\n" not in str(e).strip(), str(e)
        return None
    assert isinstance(cfg, Config)
    return cfg


SET_KEYS = st.one_of(st.sampled_from(CONFIG_KEYS), WORDS, st.sampled_from(["ppo", "env.overrides.x.y", "a.b.c", "."]))
SET_RAW = st.one_of(st.text(max_size=10), VALUES.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip()))


@FAST
@given(st.lists(st.tuples(SET_KEYS, SET_RAW), max_size=4), st.booleans())
def test_set_overrides_validate_or_are_named(sets, with_equals):
    base = yaml.safe_load((ROOT / "configs/train/toy.yaml").read_text())
    items = [f"{k}={v}" if with_equals or i else f"{k}{v}" for i, (k, v) in enumerate(sets)]
    config_or_error(lambda: config_from_dict(apply_overrides(base, items)))


@FAST
@given(st.dictionaries(st.one_of(st.sampled_from(CONFIG_KEYS), WORDS), VALUES, max_size=4))
def test_config_mappings_validate_or_are_named(items):
    data: dict = {}
    for k, v in items.items():
        _set_dotted(data, k, v)
    config_or_error(lambda: config_from_dict(data))


@pytest.mark.slow
@SLOW
@given(st.integers(min_value=0), st.integers(min_value=0))
@example(2**64, 0)  # found: torch.manual_seed overflowed (a traceback from the trainer)
@example(0, 2**70)
def test_seeds_that_validate_train(tmp_path_factory, seed, eval_seed):
    """Every seed the config accepts runs (the seeds of episodes, of the noise, of torch and numpy)."""
    cfg = config_or_error(
        lambda: toy_config(
            "train.iterations=1", "train.eval_episodes=1", f"train.seed={seed}", f"train.eval_seed={eval_seed}"
        )
    )
    if cfg is None:
        return
    tr = Trainer(cfg, tmp_path_factory.mktemp("seed") / "r", progress=False)
    try:
        assert tr.train()["iteration"] == 1
    finally:
        tr.close()


def test_found_a_seed_beyond_torchs_range_is_a_config_error():
    with pytest.raises(ConfigError, match="train.seed"):
        toy_config(f"train.seed={2**64}")
    with pytest.raises(ConfigError, match="train.eval_seed"):
        toy_config(f"train.eval_seed={2**70}")


# ----------------------------------------------------------------------------- actions


@pytest.fixture(scope="module")
def formation_env():
    env = FormationEnv(config="paper", backend="ode", num_uavs=2, num_obstacles=1)
    env.reset(seed=0)
    yield env
    env.close()


ARRAYS = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.float16, np.int64, np.int8, np.bool_, np.complex64]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
    elements=None,
)
ACTION = st.one_of(
    ARRAYS,
    hnp.arrays(np.float64, 3, elements=st.floats(allow_nan=True, allow_infinity=True)),
    st.lists(st.one_of(NUMBERS, WORDS, st.none()), min_size=0, max_size=4),
    SCALARS,
    st.just(object()),
)
AGENTS = st.sampled_from(["uav_0", "uav_1", "uav_2", "", "UAV_0", 0])


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(st.one_of(st.dictionaries(AGENTS, ACTION, max_size=3), SCALARS, st.lists(ACTION, max_size=2)))
@example({"uav_0": np.array([1j, 0, 0]), "uav_1": np.zeros(3)})  # found: a TypeError from numpy's conversion
@example({"uav_0": ["a", 0, 0], "uav_1": np.zeros(3)})  # found: numpy's "could not convert string to float"
def test_actions_step_or_are_named(formation_env, actions):
    env = formation_env
    if not env.agents:
        env.reset(seed=0)
    try:
        obs, rew, term, trunc, _ = env.step(actions)
    except ValueError as e:
        assert "action" in str(e), str(e)
        assert "\n" not in str(e)
    else:
        assert all(np.isfinite(o).all() for o in obs.values()) and all(math.isfinite(r) for r in rew.values())
        if any(term.values()) or any(trunc.values()):
            env.reset(seed=0)
    ok = env.step({a: np.zeros(3) for a in env.possible_agents})  # a refused action changed nothing
    assert all(np.isfinite(o).all() for o in ok[0].values())


def test_found_actions_numpy_cannot_convert_are_named(formation_env):
    env = formation_env
    env.reset(seed=0)
    for bad in (np.array([1j, 0, 0]), ["a", 0, 0], {"x": 1}, object()):
        with pytest.raises(ValueError, match="action of 'uav_0'"):
            env.step({"uav_0": bad, "uav_1": np.zeros(3)})


# ----------------------------------------------------------------------------- command line


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("badcli") / "toy"
    tr = Trainer(toy_config("train.iterations=1"), run, progress=False)
    tr.train()
    tr.close()
    return run


def run_cli(argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = cli.main(argv)
        except SystemExit as e:  # argparse's own errors
            code = e.code
    return code, err.getvalue()


def assert_named_error(code, err):
    event(f"exit status {code}")  # --hypothesis-show-statistics: how many examples ran, how many were refused
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err, err
    if code == 2:
        last = err.strip().split("\n")[-1]  # not splitlines: it splits at \x1c-\x1e, which a fuzzed argument holds
        assert last.startswith(("error: ", "usage: ", "majppo")), err
        assert "error" in last, err


SMALL = st.one_of(st.integers(-2, 3).map(str), WORDS)
EVAL_ARGS = st.lists(
    st.one_of(
        st.tuples(st.sampled_from(["--episodes", "--seed", "--backend", "--checkpoint", "--allow-factory"]), SMALL),
        st.tuples(st.just("--set"), st.builds(lambda k, v: f"{k}={v}", st.sampled_from(CONFIG_KEYS) | WORDS, SET_RAW)),
        st.tuples(st.sampled_from(["--json", "--trust-checkpoint", "--bogus", "-h"])),
        st.tuples(WORDS),
    ),
    max_size=4,
).map(lambda groups: [a for g in groups for a in g])


@pytest.mark.slow
@SLOW
@given(EVAL_ARGS)
@example(["--set", "env.overrides.episode_len=1e9"])  # a float count: refused, not an endless episode
def test_eval_arguments_work_or_are_one_line(toy_run, tmp_path_factory, monkeypatch, args):
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))  # --json FILE lands here
    monkeypatch.setattr(factories, "_allowed", set())
    # episodes bounded: the arguments' point is their shape, not a long evaluation
    code, err = run_cli(["eval", "--run", str(toy_run), *args, "--episodes", "1"])
    assert_named_error(code, err)


TRAIN_ARGS = st.lists(
    st.one_of(
        st.tuples(st.sampled_from(["--seed", "--workers", "--backend", "--config"]), SMALL),
        st.tuples(st.just("--set"), st.builds(lambda k, v: f"{k}={v}", st.sampled_from(CONFIG_KEYS) | WORDS, SET_RAW)),
        st.tuples(st.sampled_from(["--resume", "--no-progress", "--trust-checkpoint", "--bogus"])),
    ),
    max_size=3,
).map(lambda groups: [a for g in groups for a in g])
# what a fuzzed argument could make long: the trainer runs one short iteration in this process
BOUNDED = ["train.iterations=1", "train.eval_episodes=0", "train.rollout=inline", "env.overrides={episode_len: 10}"]


@pytest.mark.slow
@SLOW
@given(TRAIN_ARGS)
def test_train_arguments_work_or_leave_no_run(tmp_path_factory, monkeypatch, args):
    monkeypatch.setattr(factories, "_allowed", set())
    out = tmp_path_factory.mktemp("train") / "run"
    sets = [a for kv in [*TOY, *BOUNDED] for a in ("--set", kv)]
    code, err = run_cli(["train", "--config", "toy", "--out", str(out), "--no-progress", *args, *sets])
    assert_named_error(code, err)
    if code != 0:  # nothing a later run would take for a real one: no checkpoint, so it starts clean
        assert not (out / "checkpoints/last.pt").exists()


def test_found_a_toy_env_count_yaml_read_as_a_string_is_named(toy_run, capsys):
    """``--set env.overrides.episode_len=1e9``: YAML 1.1 reads 1e9 as a string; the toy env took it and
    failed with a TypeError in its first reset."""
    code, err = run_cli(["eval", "--run", str(toy_run), "--set", "env.overrides.episode_len=1e9"])
    assert code == 2 and "episode_len must be an integer" in err.strip().splitlines()[-1], err
    from majppo.toy import ToyFormationEnv

    with pytest.raises(ValueError, match="n_agents must be an integer >= 1"):
        ToyFormationEnv(n_agents=0)
    with pytest.raises(ValueError, match="config must be a mapping"):
        ToyFormationEnv(config=[1, 2])
