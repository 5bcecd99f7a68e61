"""RLlib PPO on the formation task as a multi-agent env: RLlib's ``ParallelPettingZooEnv`` over
``jsbsim_env.formation_v0.parallel_env``, one policy shared by the UAVs, RLlib's default model.
Prints the learning figure: the mean episode return (summed over the UAVs) of the first and the
last training iteration.

    python examples/rllib_formation.py --iters 4
"""

from __future__ import annotations

import argparse
import math

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

from jsbsim_env import formation_v0


def make_env(config):
    return ParallelPettingZooEnv(formation_v0.parallel_env(**config))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iters", type=int, default=4, help="training iterations")
    ap.add_argument("--batch", type=int, default=600, help="env steps per iteration")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False, configure_logging=False)
    register_env("jsbsim_formation", make_env)
    config = (
        PPOConfig()
        .environment("jsbsim_formation")
        .env_runners(num_env_runners=0)
        .multi_agent(policies={"shared"}, policy_mapping_fn=lambda agent_id, *a, **kw: "shared")
        .training(train_batch_size_per_learner=args.batch, minibatch_size=min(128, args.batch), num_epochs=4)
        .debugging(seed=args.seed)
    )
    algo = config.build_algo()
    returns = []
    for _ in range(args.iters):
        result = algo.train()
        returns.append(result["env_runners"].get("episode_return_mean", math.nan))
    algo.stop()
    ray.shutdown()
    print(
        f"RLlib PPO, formation, {args.iters} x {args.batch} steps: mean episode return "
        f"{returns[0]:.2f} (first iteration) -> {returns[-1]:.2f} (last)"
    )


if __name__ == "__main__":
    main()
