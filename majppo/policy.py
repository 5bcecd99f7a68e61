"""The acting half of the agents: actors + observation normalisers, as shipped to rollout workers.

``ActorBundle`` is everything needed to pick actions (no critics, no optimisers). Its weights travel
to workers as plain numpy arrays (``get_weights`` / ``set_weights``): once per iteration, and never as
torch shared-memory tensors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from .config import Config
from .networks import Actor
from .normalize import Identity, RunningMeanStd


@dataclass
class EnvSpec:
    """What the trainer needs to know about an environment (read from its spaces once)."""

    agents: list[str]
    obs_dims: list[int]
    act_low: list[np.ndarray]
    act_high: list[np.ndarray]
    state_dim: int | None  # None if the env has no state()

    @classmethod
    def from_env(cls, env) -> EnvSpec:
        agents = list(env.possible_agents)
        obs_dims, lows, highs = [], [], []
        for a in agents:
            o, s = env.observation_space(a), env.action_space(a)
            if len(o.shape) != 1 or len(s.shape) != 1:
                raise ValueError(f"agent {a}: only flat Box observation/action spaces are supported")
            obs_dims.append(int(o.shape[0]))
            lows.append(np.asarray(s.low, np.float32))
            highs.append(np.asarray(s.high, np.float32))
        state_space = getattr(env, "state_space", None)
        state_dim = int(state_space.shape[0]) if state_space is not None else None
        return cls(agents, obs_dims, lows, highs, state_dim)

    @classmethod
    def from_vector(cls, venv) -> EnvSpec:
        """Of a vector env (majppo.vector): its envs' (ParallelVecEnv), or its single-agent spaces,
        which every agent shares."""
        if hasattr(venv, "envs"):
            return cls.from_env(venv.envs[0])
        o, s = venv.single_observation_space, venv.single_action_space
        if len(o.shape) != 1 or len(s.shape) != 1:
            raise ValueError("only flat Box observation/action spaces are supported")
        agents = list(venv.possible_agents)
        state_space = getattr(venv, "state_space", None)
        state_dim = int(state_space.shape[-1]) if state_space is not None else None
        low, high = np.asarray(s.low, np.float32), np.asarray(s.high, np.float32)
        return cls(agents, [int(o.shape[0])] * len(agents), [low] * len(agents), [high] * len(agents), state_dim)

    @property
    def n_agents(self) -> int:
        return len(self.agents)

    def fits(self, other: EnvSpec) -> bool:
        """Whether a policy of this spec can fly an env of `other`: the same agents, observation sizes
        and action bounds."""
        bounds = zip(self.act_low + self.act_high, other.act_low + other.act_high, strict=True)
        return (self.agents, self.obs_dims) == (other.agents, other.obs_dims) and all(
            np.array_equal(a, b) for a, b in bounds
        )


def make_normalizer(enabled: bool, dim: int):
    return RunningMeanStd((dim,)) if enabled else Identity()


class ActorBundle(nn.Module):
    def __init__(self, cfg: Config, spec: EnvSpec):
        super().__init__()
        m = cfg.model
        self.spec = spec
        self.share = cfg.algo.share_params
        self.obs_clip = m.obs_clip
        n = spec.n_agents
        self.id_dim = n if self.share and cfg.algo.agent_id else 0  # the one-hot id's width
        if self.share:
            if len(set(spec.obs_dims)) != 1 or any(
                not (np.array_equal(spec.act_low[0], lo) and np.array_equal(spec.act_high[0], hi))
                for lo, hi in zip(spec.act_low, spec.act_high, strict=True)
            ):
                raise ValueError("algo.share_params needs identical observation and action spaces for all agents")
            # parameter sharing: one actor, the agent's one-hot id appended to its observation
            self.actors = nn.ModuleList(
                [
                    Actor(
                        spec.obs_dims[0] + self.id_dim,
                        spec.act_low[0],
                        spec.act_high[0],
                        m.lstm_hidden,
                        m.fc_hidden,
                        m.action_var,
                        m.learn_std,
                        m.actor_out_gain,
                        m.arch,
                    )
                ]
            )
            self.obs_norms = [make_normalizer(m.obs_norm, spec.obs_dims[0])]
        else:
            self.actors = nn.ModuleList(
                [
                    Actor(d, lo, hi, m.lstm_hidden, m.fc_hidden, m.action_var, m.learn_std, m.actor_out_gain, m.arch)
                    for d, lo, hi in zip(spec.obs_dims, spec.act_low, spec.act_high, strict=True)
                ]
            )
            self.obs_norms = [make_normalizer(m.obs_norm, d) for d in spec.obs_dims]

    # -- which network / normaliser serves agent i
    def actor_of(self, i: int) -> Actor:
        return self.actors[0 if self.share else i]

    def norm_of(self, i: int):
        return self.obs_norms[0 if self.share else i]

    def actor_input(self, i: int, obs):
        """Normalised observation of agent i (numpy or torch, (..., D)); one-hot id appended if shared."""
        x = torch.as_tensor(self.norm_of(i).normalize(obs, self.obs_clip), dtype=torch.float32)
        if not self.id_dim:
            return x
        onehot = torch.zeros(*x.shape[:-1], self.spec.n_agents)
        onehot[..., i] = 1.0
        return torch.cat([x, onehot], dim=-1)

    def initial_state(self, batch: int):
        H = self.actors[0].trunk.hidden
        return [(torch.zeros(batch, H), torch.zeros(batch, H)) for _ in range(self.spec.n_agents)]

    @torch.inference_mode()
    def step(self, obs: list[np.ndarray], hidden):
        """One step for a batch of environments: obs[i] (k, D_i) -> means[i] (k, A_i) numpy, hidden."""
        n = self.spec.n_agents
        if self.share:  # all agents through the one actor in a single call
            k = obs[0].shape[0]
            x = torch.cat([self.actor_input(i, obs[i]) for i in range(n)], 0)
            h = torch.cat([hc[0] for hc in hidden], 0)
            c = torch.cat([hc[1] for hc in hidden], 0)
            mean, (h, c) = self.actors[0].step(x, (h, c))
            mean = mean.numpy()
            return (
                [mean[i * k : (i + 1) * k] for i in range(n)],
                [(h[i * k : (i + 1) * k], c[i * k : (i + 1) * k]) for i in range(n)],
            )
        means, new_hidden = [], []
        for i in range(n):
            mean, hc = self.actors[i].step(self.actor_input(i, obs[i]), hidden[i])
            means.append(mean.numpy())
            new_hidden.append(hc)
        return means, new_hidden

    def stds(self) -> list[np.ndarray]:
        return [self.actor_of(i).std.detach().numpy().astype(np.float64) for i in range(self.spec.n_agents)]

    # -- transport
    def get_weights(self) -> dict:
        return {
            "actors": {k: v.detach().cpu().numpy().copy() for k, v in self.actors.state_dict().items()},
            "obs_norms": [nm.state_dict() for nm in self.obs_norms],
        }

    def set_weights(self, w: dict) -> None:
        self.actors.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in w["actors"].items()})
        for nm, d in zip(self.obs_norms, w["obs_norms"], strict=True):
            nm.load_state_dict(d)
