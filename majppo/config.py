"""Training configuration: typed dataclasses loaded from one YAML file per run.

Every hyper-parameter lives here, with the paper's value (section 7.1.2) as the default where the
paper gives one. ``load_config(path, overrides)`` reads a YAML file, applies ``--set key=value``
overrides (values parsed with ``yaml.safe_load``) and validates everything *before* a run starts;
an error always names the offending key, e.g. ``ppo.lrr: unknown key; known keys in ppo: ...``.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """A configuration key is unknown or its value is invalid (the message names the key; one line,
    whatever the key or YAML's own message hold)."""

    def __init__(self, message):
        super().__init__(" ".join(str(message).split()))


@dataclass
class AlgoConfig:
    name: str = "majppo"  # maippo | majppo | mappo
    xi: float = 0.9  # MAJPPO mixing weight of the agent's own value (eqs. 8-9); 1.0 == MAIPPO
    joint_mode: str = "mean"  # mean | ema  (see majppo.algos.joint_values)
    share_params: bool = False  # one actor (and for maippo/majppo one critic) for all agents, agent one-hot appended
    agent_id: bool = True  # with share_params: the one-hot id (false: none, for a team whose slots tell roles)


@dataclass
class ModelConfig:
    arch: str = "lstm"  # lstm (7.1.1) | mlp (FC+tanh in place of the LSTM)
    lstm_hidden: int = 128  # 7.1.1
    fc_hidden: int = 128  # 7.1.1
    action_var: float = 0.05  # 7.1.1: fixed covariance 0.05 I
    learn_std: bool = False  # not in the paper: make log-std a trainable parameter (init from action_var)
    actor_out_gain: float = 0.01  # orthogonal init gain of the last actor layer (small => mean starts mid-box)
    obs_norm: bool = True  # not in the paper: running mean/var observation (and state) normalisation
    obs_clip: float = 10.0  # clip normalised observations to +-obs_clip


@dataclass
class PPOConfig:
    lr: float = 1e-4  # Adam, actor and critic
    critic_lr: float | None = None  # null => same as lr
    clip: float = 0.2
    gamma: float = 0.995
    lam: float = 0.95
    epochs: int = 20
    minibatch_size: int = 512  # samples (time steps) per minibatch, per learner
    chunk_len: int = 10  # recurrent training: sequence chunk length
    entropy_coef: float = 0.001
    l2: float = 0.01  # L2 regularisation, applied as Adam's (coupled) weight_decay
    max_grad_norm: float = 0.5  # gradient clipping (global norm, per network)
    value_norm: bool = True  # running mean/var normalisation of value targets
    adv_norm: bool = True  # per-learner advantage normalisation over the batch
    # robust normalisation instead (median, 1.4826 x MAD) with the advantages clipped at +-adv_clip: the
    # few episodes that lose a UAV then weigh a bounded multiple of the others in the gradient (null: off)
    adv_clip: float | None = None
    target_kl: float | None = None  # stop an update's epochs once the epoch's mean approx-KL exceeds it
    lr_decay: float = 0.0  # the last fraction of train.iterations over which the rates fall linearly (0: constant)
    # reward components (names in the env's infos[agent]["reward_components"]) each learned by a value
    # head of its own with its own target normalisation, the rest of the reward by one more head; the
    # value is their sum (a hybrid reward architecture). []: one head, the whole reward
    value_streams: list[str] = field(default_factory=list)


@dataclass
class EnvConfig:
    factory: str = "jsbsim_env:FormationEnv"  # "module:callable", imported in every worker
    # passed as config= to the factory: a path, a shipped scenario's name, null, or the scenario itself,
    # as a new run's config.yaml holds it (majppo.trainer), so that editing the file changes no run
    scenario: str | dict | None = None
    backend: str = "jsbsim"  # passed as backend= to the factory
    overrides: dict = field(default_factory=dict)  # passed as **overrides to the factory


@dataclass
class TrainConfig:
    iterations: int = 10_000
    episodes_per_iteration: int = 20
    checkpoint_every: int = 50
    keep_checkpoints: int | None = 20  # iter_*.pt files kept (oldest deleted; null = keep all); last.pt always
    seed: int = 0
    workers: int | None = None  # 0/null => os.cpu_count()
    rollout: str = "process"  # process | inline (in the trainer process, for debugging) | ray (majppo[ray])
    mp_context: str | None = None  # fork | forkserver | spawn | null (platform default)
    inference_batch: int | None = 5  # rows of every policy-inference call (padded: independent of the workers)
    num_envs: int = 32  # episodes of each worker's vector env (rounded down to whole inference batches, one at least)
    worker_timeout: float = 600.0  # seconds without an answer from a worker => error
    eval_episodes: int = 0  # deterministic evaluation at each checkpoint (0 = off)
    eval_seed: int = 1_000_000_000  # first seed of the fixed evaluation seed set
    # Ray backend (train.rollout=ray; see majppo/README.md "Ray"): null = $RAY_ADDRESS if set, else a new
    # local Ray instance of ray_num_cpus CPUs (same as "local"); "auto" = the cluster started on this machine
    # with `ray start` (error if none); "HOST:PORT" (or "ray://HOST:PORT") = that cluster's head node
    ray_address: str | None = None
    ray_num_cpus: int | None = None  # CPUs of a new local Ray instance (null = all); ignored on a cluster
    ray_cpus_per_worker: float = 1.0  # CPUs each rollout actor reserves (workers default: cluster CPUs / this)
    ray_max_failures: int = 3  # actor losses tolerated within one collection; one more stops the run (checkpoint)
    ray_start_timeout: float = 120.0  # seconds for a (replacement) actor to start and build its envs
    # trainer's torch threads (null = torch default). 1: these networks are small, and with cores shared
    # with workers or other jobs, OpenMP barriers across a busy core make updates many times slower
    torch_threads: int | None = 1


@dataclass
class Config:
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    train: TrainConfig = field(default_factory=TrainConfig)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


ALGOS = ("maippo", "majppo", "mappo")
# torch seeds are 64-bit and episode seeds are train.seed * 10**10 + k (majppo.trainer.SEED_STRIDE)
SEED_LIMIT = 2**63 // 10**10
ARCHS = ("lstm", "mlp")
JOINT_MODES = ("mean", "ema")
ROLLOUTS = ("process", "inline", "ray")
MP_CONTEXTS = (None, "fork", "forkserver", "spawn")


# ----------------------------------------------------------------------------- parsing


def _coerce(key: str, value: Any, tp: Any) -> Any:
    """Check ``value`` against the annotation ``tp`` (ints are accepted for floats)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return _coerce(key, value, inner[0])
        for tp_i in inner:  # str | dict: the first type the value is
            try:
                return _coerce(key, value, tp_i)
            except ConfigError:
                pass
        names = {str: "a string", dict: "a mapping"}
        raise ConfigError(f"{key}: expected {' or '.join(names.get(t, t.__name__) for t in inner)}, got {value!r}")
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{key}: expected true/false, got {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ConfigError(f"{key}: expected an integer, got {value!r}")
    if tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if isinstance(value, str):  # YAML 1.1 reads "1e-4" (no dot) as a string
            try:
                return float(value)
            except ValueError:
                pass
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{key}: expected a string, got {value!r}")
    if origin is list:
        if value is None:
            return []
        if isinstance(value, list):
            return [_coerce(f"{key}[{k}]", v, args[0]) for k, v in enumerate(value)]
        raise ConfigError(f"{key}: expected a list, got {value!r}")
    if tp is dict or origin is dict:
        if value is None:
            return {}
        if isinstance(value, dict):
            return dict(value)
        raise ConfigError(f"{key}: expected a mapping, got {value!r}")
    raise ConfigError(f"{key}: unsupported type {tp}")  # pragma: no cover


def _build_section(name: str, cls: type, data: Any):
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{name}: expected a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls)]
    kwargs = {}
    for k, v in data.items():
        if k not in known:
            raise ConfigError(f"{name}.{k}: unknown key; known keys in {name}: {', '.join(known)}")
        kwargs[k] = _coerce(f"{name}.{k}", v, hints[k])
    return cls(**kwargs)


def config_from_dict(data: dict | None) -> Config:
    data = data or {}
    if not isinstance(data, dict):
        raise ConfigError(f"configuration: expected a mapping at top level, got {type(data).__name__}")
    hints = typing.get_type_hints(Config)
    sections = [f.name for f in dataclasses.fields(Config)]
    for k in data:
        if k not in sections:
            raise ConfigError(f"{k}: unknown section; known sections: {', '.join(sections)}")
    cfg = Config(**{s: _build_section(s, hints[s], data.get(s)) for s in sections})
    validate(cfg)
    return cfg


def apply_overrides(data: dict, overrides: list[str] | None) -> dict:
    """Apply ``section.key=value`` strings to a raw config dict (values parsed as YAML)."""
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in (data or {}).items()}
    for item in overrides or []:
        if "=" not in item:
            raise ConfigError(f"{item}: override must look like section.key=value")
        key, raw = item.split("=", 1)
        key = key.strip()
        parts = key.split(".")
        if len(parts) < 2:
            raise ConfigError(f"{key}: override key must be section.key (e.g. ppo.lr)")
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError as e:
            raise ConfigError(f"{key}: cannot parse value {raw!r}: {e}") from None
        node = data.setdefault(parts[0], {})
        if not isinstance(node, dict):
            raise ConfigError(f"{parts[0]}: expected a mapping")
        for p in parts[1:-1]:  # nested keys only inside dict-valued fields, e.g. env.overrides.n_agents
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"{key}: {p} is not a mapping")
        node[parts[-1]] = value
    return data


def load_config(path: str | Path | None, overrides: list[str] | None = None) -> Config:
    data: dict = {}
    if path is not None:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: expected a mapping at top level")
    return config_from_dict(apply_overrides(data, overrides))


def save_config(cfg: Config, path: str | Path) -> None:
    with open(path, "w") as f:
        yaml.safe_dump(cfg.to_dict(), f, sort_keys=False)


def _require(cond: bool, key: str, msg: str) -> None:
    if not cond:
        raise ConfigError(f"{key}: {msg}")


def validate(cfg: Config) -> None:
    a, m, p, e, t = cfg.algo, cfg.model, cfg.ppo, cfg.env, cfg.train
    _require(a.name in ALGOS, "algo.name", f"unknown algorithm {a.name!r}; choose one of {', '.join(ALGOS)}")
    _require(0.0 <= a.xi <= 1.0, "algo.xi", f"must be in [0, 1], got {a.xi}")
    _require(
        a.joint_mode in JOINT_MODES, "algo.joint_mode", f"must be one of {', '.join(JOINT_MODES)}, got {a.joint_mode!r}"
    )
    _require(m.arch in ARCHS, "model.arch", f"must be one of {', '.join(ARCHS)}, got {m.arch!r}")
    _require(m.lstm_hidden > 0, "model.lstm_hidden", "must be > 0")
    _require(m.fc_hidden > 0, "model.fc_hidden", "must be > 0")
    _require(m.action_var > 0, "model.action_var", "must be > 0")
    _require(m.actor_out_gain > 0, "model.actor_out_gain", "must be > 0")
    _require(m.obs_clip > 0, "model.obs_clip", "must be > 0")
    _require(p.lr > 0, "ppo.lr", "must be > 0")
    _require(p.critic_lr is None or p.critic_lr > 0, "ppo.critic_lr", "must be > 0 or null")
    _require(0 < p.clip < 1, "ppo.clip", "must be in (0, 1)")
    _require(0 <= p.gamma <= 1, "ppo.gamma", "must be in [0, 1]")
    _require(0 <= p.lam <= 1, "ppo.lam", "must be in [0, 1]")
    _require(p.epochs >= 1, "ppo.epochs", "must be >= 1")
    _require(p.minibatch_size >= 1, "ppo.minibatch_size", "must be >= 1")
    _require(p.chunk_len >= 1, "ppo.chunk_len", "must be >= 1")
    _require(p.entropy_coef >= 0, "ppo.entropy_coef", "must be >= 0")
    _require(p.l2 >= 0, "ppo.l2", "must be >= 0")
    _require(p.max_grad_norm > 0, "ppo.max_grad_norm", "must be > 0")
    _require(p.target_kl is None or p.target_kl > 0, "ppo.target_kl", "must be > 0 or null")
    _require(p.adv_clip is None or p.adv_clip > 0, "ppo.adv_clip", "must be > 0 or null")
    _require(p.adv_clip is None or p.adv_norm, "ppo.adv_clip", "needs ppo.adv_norm: true (it is a normalisation)")
    _require(
        len(set(p.value_streams)) == len(p.value_streams) and all(p.value_streams),
        "ppo.value_streams",
        f"must name distinct reward components, got {p.value_streams!r}",
    )
    _require(0 <= p.lr_decay <= 1, "ppo.lr_decay", f"must be in [0, 1], got {p.lr_decay}")
    _require(
        ":" in e.factory and all(e.factory.split(":", 1)),
        "env.factory",
        f"must look like 'module:callable', got {e.factory!r}",
    )
    _require(t.iterations >= 1, "train.iterations", "must be >= 1")
    _require(t.episodes_per_iteration >= 1, "train.episodes_per_iteration", "must be >= 1")
    _require(t.checkpoint_every >= 1, "train.checkpoint_every", "must be >= 1")
    _require(t.keep_checkpoints is None or t.keep_checkpoints >= 1, "train.keep_checkpoints", "must be >= 1 or null")
    _require(0 <= t.seed < SEED_LIMIT, "train.seed", f"must be in [0, 2**63 / 10**10), got {t.seed}")
    _require(0 <= t.eval_seed < 2**63, "train.eval_seed", f"must be in [0, 2**63), got {t.eval_seed}")
    _require(t.workers is None or t.workers >= 0, "train.workers", "must be >= 0 or null")
    _require(t.rollout in ROLLOUTS, "train.rollout", f"must be one of {', '.join(ROLLOUTS)}")
    _require(t.mp_context in MP_CONTEXTS, "train.mp_context", "must be fork, forkserver, spawn or null")
    _require(t.inference_batch is None or t.inference_batch >= 1, "train.inference_batch", "must be >= 1 or null")
    _require(
        isinstance(t.num_envs, int) and not isinstance(t.num_envs, bool) and t.num_envs >= 1,
        "train.num_envs",
        "must be an integer >= 1",
    )
    _require(t.worker_timeout > 0, "train.worker_timeout", "must be > 0")
    _require(
        t.ray_address is None or bool(t.ray_address.strip()),
        "train.ray_address",
        "must be null, local, auto, HOST:PORT or ray://HOST:PORT",
    )
    _require(t.ray_num_cpus is None or t.ray_num_cpus >= 1, "train.ray_num_cpus", "must be >= 1 or null")
    _require(t.ray_cpus_per_worker > 0, "train.ray_cpus_per_worker", "must be > 0")
    _require(t.ray_max_failures >= 0, "train.ray_max_failures", "must be >= 0")
    _require(t.ray_start_timeout > 0, "train.ray_start_timeout", "must be > 0")
    _require(t.eval_episodes >= 0, "train.eval_episodes", "must be >= 0")
    _require(t.torch_threads is None or t.torch_threads >= 1, "train.torch_threads", "must be >= 1 or null")
