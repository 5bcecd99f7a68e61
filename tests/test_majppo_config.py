"""Configuration loading, overrides and validation errors (they must name the key)."""

from pathlib import Path

import pytest

from majppo.config import ConfigError, load_config

ROOT = Path(__file__).resolve().parents[1]


def test_paper_yaml_is_section_7_1_2():
    c = load_config(ROOT / "configs/train/paper.yaml")
    assert (c.ppo.lr, c.ppo.clip, c.ppo.gamma, c.ppo.lam) == (1e-4, 0.2, 0.995, 0.95)
    assert (c.train.episodes_per_iteration, c.ppo.epochs, c.ppo.minibatch_size) == (20, 20, 512)
    assert (c.ppo.l2, c.ppo.entropy_coef, c.train.iterations) == (0.01, 0.001, 10_000)
    assert (c.algo.name, c.algo.xi, c.model.lstm_hidden, c.model.fc_hidden, c.model.action_var) == (
        "majppo",
        0.9,
        128,
        128,
        0.05,
    )


def test_all_shipped_configs_load():
    for f in (ROOT / "configs/train").glob("*.yaml"):
        load_config(f)


def test_overrides_parse_yaml_values():
    c = load_config(
        ROOT / "configs/train/quick.yaml",
        [
            "ppo.lr=3e-4",
            "algo.name=maippo",
            "train.workers=3",
            "env.scenario=null",
            "env.overrides={n_agents: 4}",
            "env.overrides.episode_len=30",
            "ppo.epochs=4.0",
        ],
    )
    assert c.ppo.lr == 3e-4 and c.algo.name == "maippo" and c.train.workers == 3 and c.env.scenario is None
    assert c.env.overrides == {"n_agents": 4, "episode_len": 30} and c.ppo.epochs == 4


@pytest.mark.parametrize(
    "override, message",
    [
        ("ppo.lrr=1e-3", "ppo.lrr: unknown key; known keys in ppo: lr, critic_lr, clip"),
        ("pppo.lr=1e-3", "pppo: unknown section"),
        ("ppo.lr=fast", "ppo.lr: expected a number"),
        ("ppo.lr=-1", "ppo.lr: must be > 0"),
        ("ppo.epochs=2.5", "ppo.epochs: expected an integer"),
        ("algo.name=qmix", "algo.name: unknown algorithm 'qmix'; choose one of maippo, majppo, mappo"),
        ("algo.xi=1.5", "algo.xi: must be in [0, 1]"),
        ("algo.joint_mode=max", "algo.joint_mode: must be one of mean, ema"),
        ("model.arch=gru", "model.arch: must be one of lstm, mlp"),
        ("ppo.target_kl=0", "ppo.target_kl: must be > 0 or null"),
        ("ppo.adv_clip=0", "ppo.adv_clip: must be > 0 or null"),
        (["ppo.adv_clip=5", "ppo.adv_norm=false"], "ppo.adv_clip: needs ppo.adv_norm"),
        ("ppo.lr_decay=1.5", "ppo.lr_decay: must be in [0, 1], got 1.5"),
        ("ppo.value_streams=terminal", "ppo.value_streams: expected a list, got 'terminal'"),
        ("ppo.value_streams=[3]", "ppo.value_streams[0]: expected a string, got 3"),
        ("ppo.value_streams=[terminal, terminal]", "ppo.value_streams: must name distinct reward components"),
        ("model.learn_std=yes please", "model.learn_std: expected true/false"),
        ("env.factory=jsbsim_env", "env.factory: must look like 'module:callable'"),
        ("train.iterations=0", "train.iterations: must be >= 1"),
        ("env.scenario=5", "env.scenario: expected a string or a mapping, got 5"),
        ("lr=3", "lr: override key must be section.key"),
    ],
)
def test_bad_config_names_the_key(override, message):
    with pytest.raises(ConfigError) as e:
        load_config(ROOT / "configs/train/paper.yaml", override if isinstance(override, list) else [override])
    assert message in str(e.value)


def test_unknown_key_in_yaml_file(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("ppo:\n  lr: 1.0e-3\n  clipp: 0.1\n")
    with pytest.raises(ConfigError, match=r"ppo\.clipp: unknown key"):
        load_config(p)
