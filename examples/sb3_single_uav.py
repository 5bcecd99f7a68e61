"""Stable-Baselines3 PPO, stock settings, on the single-UAV task (the paper's method 2: attitude
commands) by its Gymnasium id. Prints the learning figure: the mean return of the deterministic
policy over a few evaluation episodes before and after training.

    python examples/sb3_single_uav.py --steps 8192
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import jsbsim_env  # noqa: F401  (registers the ids)

ID = "jsbsim_env/UAVNavigationAttitude-v0"  # actions in [-1, 1], rewards x 1e-3, 50 steps


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=8192, help="training env steps")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=10, help="evaluation episodes before and after")
    args = ap.parse_args(argv)
    model = PPO("MlpPolicy", ID, seed=args.seed, verbose=0)
    eval_env = Monitor(gym.make(ID))
    eval_env.reset(seed=args.seed + 1000)
    before, _ = evaluate_policy(model, eval_env, n_eval_episodes=args.episodes, deterministic=True)
    model.learn(total_timesteps=args.steps)
    eval_env.reset(seed=args.seed + 1000)
    after, _ = evaluate_policy(model, eval_env, n_eval_episodes=args.episodes, deterministic=True)
    print(f"sb3 PPO {ID}, {args.steps} steps: mean return {before:.2f} -> {after:.2f}")


if __name__ == "__main__":
    main()
