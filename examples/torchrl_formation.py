"""TorchRL on the formation task: ``PettingZooWrapper`` over the PettingZoo env as it is built
(``jsbsim_env.formation_v0.parallel_env``), TorchRL's ``check_env_specs``, then a short training of
a shared Gaussian policy by REINFORCE on the wrapper's rollouts (TorchRL's modules and
distributions). Prints the learning figure: the mean reward per UAV step of the first and the last
batch of rollouts.

    python examples/torchrl_formation.py --iters 6
"""

from __future__ import annotations

import argparse

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs
from torchrl.modules import ProbabilisticActor, TanhNormal

from jsbsim_env import formation_v0

GROUP = "uav"  # PettingZooWrapper groups the agents uav_0 .. uav_{N-1} by their name's prefix


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iters", type=int, default=6, help="policy updates")
    ap.add_argument("--episodes", type=int, default=2, help="rollouts (episodes) per update")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    torch.manual_seed(args.seed)
    env = PettingZooWrapper(formation_v0.parallel_env(), use_mask=False, return_state=True, seed=args.seed)
    check_env_specs(env)
    obs_dim = env.observation_spec[GROUP, "observation"].shape[-1]
    act_dim = env.full_action_spec[GROUP, "action"].shape[-1]
    net = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, 2 * act_dim), NormalParamExtractor())
    module = TensorDictModule(net, in_keys=[(GROUP, "observation")], out_keys=[(GROUP, "loc"), (GROUP, "scale")])
    spec = env.full_action_spec[GROUP, "action"]
    policy = ProbabilisticActor(
        module,
        in_keys=[(GROUP, "loc"), (GROUP, "scale")],
        out_keys=[(GROUP, "action")],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": spec.space.low, "high": spec.space.high},
        return_log_prob=True,
        log_prob_key=(GROUP, "log_prob"),
    )
    opt = torch.optim.Adam(policy.parameters(), lr=3e-4)
    means = []
    for _ in range(args.iters):
        batch = [env.rollout(10_000, policy) for _ in range(args.episodes)]  # to the episode's end
        rewards = [td["next", GROUP, "reward"].squeeze(-1) for td in batch]  # (T, N)
        means.append(torch.cat(rewards).mean().item())
        loss = 0.0
        for td, r in zip(batch, rewards, strict=True):
            ret = r.flip(0).cumsum(0).flip(0)  # reward to go per UAV
            adv = (ret - ret.mean()) / (ret.std() + 1e-6)
            loss = loss - (td[GROUP, "log_prob"] * adv.detach()).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    print(
        f"TorchRL PettingZooWrapper + check_env_specs, formation, {args.iters} x {args.episodes} episodes: "
        f"mean step reward per UAV {means[0]:.3f} (first batch) -> {means[-1]:.3f} (last)"
    )


if __name__ == "__main__":
    main()
