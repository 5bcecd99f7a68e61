"""Batch layout and GAE.

Episodes arrive whole (``rollout.Episode``). They are padded to a common length ``T`` (a multiple of
``chunk_len``) with a validity mask, so every tensor is ``(E, T, ...)``. For the critic pass, each
agent's observation sequence is extended by one step: the observation after the last step is placed
at index ``length`` (``obs_ext``, ``(E, T + 1, D)``), so a recurrent critic evaluates the final
observation with its hidden state carried through the episode, which is the value to bootstrap
from on truncation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from .rollout import Episode


@dataclass
class PaddedBatch:
    lengths: torch.Tensor  # (E,) long
    mask: torch.Tensor  # (E, T) float, 1 on real steps
    obs: list[torch.Tensor]  # per agent (E, T, D)
    obs_ext: list[torch.Tensor]  # per agent (E, T + 1, D): final obs at index length
    actions: list[torch.Tensor]  # per agent (E, T, A)
    rewards: torch.Tensor  # (E, T, N)
    terminated: torch.Tensor  # (E, N) bool
    states_ext: torch.Tensor | None  # (E, T + 1, S): state after the last step at index length
    reward_parts: torch.Tensor | None = None  # (E, T, N, K): the ppo.value_streams components

    @property
    def T(self) -> int:
        return self.mask.shape[1]


def pad_episodes(episodes: list[Episode], chunk_len: int) -> PaddedBatch:
    E = len(episodes)
    n = len(episodes[0].obs)
    lengths = np.array([ep.length for ep in episodes])
    T = int(math.ceil(lengths.max() / chunk_len) * chunk_len)
    mask = np.zeros((E, T), np.float32)
    for e, L in enumerate(lengths):
        mask[e, :L] = 1.0

    def pad(seqs: list[np.ndarray], length: int, finals: list[np.ndarray] | None = None) -> torch.Tensor:
        out = np.zeros((E, length, *seqs[0].shape[1:]), np.float32)
        for e, s in enumerate(seqs):
            out[e, : len(s)] = s
            if finals is not None:
                out[e, len(s)] = finals[e]
        return torch.from_numpy(out)

    obs = [pad([ep.obs[i] for ep in episodes], T) for i in range(n)]
    obs_ext = [pad([ep.obs[i] for ep in episodes], T + 1, [ep.final_obs[i] for ep in episodes]) for i in range(n)]
    actions = [pad([ep.actions[i] for ep in episodes], T) for i in range(n)]
    rewards = pad([ep.rewards for ep in episodes], T)
    states_ext = None
    if episodes[0].states is not None:
        states_ext = pad([ep.states[:-1] for ep in episodes], T + 1, [ep.states[-1] for ep in episodes])
    reward_parts = None
    if episodes[0].reward_parts is not None:
        reward_parts = pad([ep.reward_parts for ep in episodes], T)
    return PaddedBatch(
        torch.from_numpy(lengths),
        torch.from_numpy(mask),
        obs,
        obs_ext,
        actions,
        rewards,
        torch.from_numpy(np.stack([ep.terminated for ep in episodes])),
        states_ext,
        reward_parts,
    )


def compute_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    bootstrap: torch.Tensor,
    terminated: torch.Tensor,
    lengths: torch.Tensor,
    gamma: float,
    lam: float,
):
    """Generalised advantage estimation (eqs. 5-6) on padded episodes.

    rewards, values: (..., E, T); bootstrap: (..., E) value of the observation after the last step;
    terminated: (..., E) bool; lengths: (E,). At the last step t = length - 1 the next value is
    ``bootstrap`` if the episode was truncated and 0 if it terminated; the advantage recursion
    stops there either way. Returns (advantages, returns = advantages + values), 0 on padding.
    The leading dims (agents, value heads) run in one pass: every operation is elementwise, so each
    sequence gets the numbers a call of its own would give.
    """
    T = rewards.shape[-1]
    next_value_end = torch.where(terminated, torch.zeros_like(bootstrap), bootstrap)
    adv = torch.zeros_like(values)
    last = torch.zeros(rewards.shape[:-1], dtype=values.dtype)
    for t in reversed(range(T)):
        is_last = lengths - 1 == t
        v_next = values[..., t + 1] if t + 1 < T else torch.zeros_like(last)
        v_next = torch.where(is_last, next_value_end, v_next)
        delta = rewards[..., t] + gamma * v_next - values[..., t]
        last = delta + gamma * lam * torch.where(is_last, torch.zeros_like(last), last)
        last = torch.where(t < lengths, last, torch.zeros_like(last))
        adv[..., t] = last
    valid = (torch.arange(T) < lengths[:, None]).to(values.dtype)
    return adv, (adv + values) * valid


def to_chunks(x: torch.Tensor, chunk_len: int) -> torch.Tensor:
    """(E, T, ...) -> (E * T / chunk_len, chunk_len, ...); chunks never cross episodes."""
    E, T = x.shape[:2]
    return x.reshape(E * (T // chunk_len), chunk_len, *x.shape[2:])


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    return (x * mask).sum() / mask.sum().clamp(min=1.0)
