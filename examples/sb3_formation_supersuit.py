"""Stable-Baselines3 PPO, stock settings, on the formation task through SuperSuit: the PettingZoo
parallel env as a vector env of its agents (one shared policy), concatenated copies of it. Prints
the learning figure: the mean return per UAV of the deterministic shared policy over a few
evaluation episodes before and after training.

    python examples/sb3_formation_supersuit.py --steps 6144
"""

from __future__ import annotations

import argparse

import numpy as np
import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

from jsbsim_env import formation_v0


def evaluate(model, episodes: int, seed: int) -> float:
    env = formation_v0.parallel_env()
    returns = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        total = dict.fromkeys(env.possible_agents, 0.0)
        while env.agents:
            actions = {a: model.predict(obs[a], deterministic=True)[0] for a in env.agents}
            obs, rewards, _, _, _ = env.step(actions)
            for a, r in rewards.items():
                total[a] += r
        returns.append(np.mean(list(total.values())))
    return float(np.mean(returns))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=6144, help="training env steps (UAV steps, all copies)")
    ap.add_argument("--copies", type=int, default=2, help="concatenated copies of the env")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=4, help="evaluation episodes before and after")
    args = ap.parse_args(argv)
    env = ss.pettingzoo_env_to_vec_env_v1(formation_v0.parallel_env())
    env = ss.concat_vec_envs_v1(env, args.copies, num_cpus=0, base_class="stable_baselines3")  # copies by pickling
    # PPO(seed=...) would call env.seed(), which SuperSuit 3.11's ConcatVecEnv lacks: seed torch and numpy here
    set_random_seed(args.seed)
    model = PPO("MlpPolicy", env, n_steps=256, verbose=0)
    before = evaluate(model, args.episodes, args.seed + 1000)
    model.learn(total_timesteps=args.steps)
    after = evaluate(model, args.episodes, args.seed + 1000)
    print(f"sb3 PPO + SuperSuit, formation, {args.steps} steps: mean return per UAV {before:.2f} -> {after:.2f}")


if __name__ == "__main__":
    main()
