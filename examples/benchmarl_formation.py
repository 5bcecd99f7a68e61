"""BenchMARL's MAPPO on the formation task (``jsbsim_env.benchmarl_task.formation_task``), with
BenchMARL's own experiment, algorithm and model configs, shortened. Prints the learning figure: the
mean reward per UAV step of the first and the last collected batch.

    python examples/benchmarl_formation.py --frames 3000
"""

from __future__ import annotations

import argparse
import tempfile

from benchmarl.algorithms import MappoConfig
from benchmarl.experiment import Experiment, ExperimentConfig
from benchmarl.experiment.callback import Callback
from benchmarl.models.mlp import MlpConfig

from jsbsim_env.benchmarl_task import formation_task


class StepRewards(Callback):
    """The mean reward per UAV step of every collected batch."""

    def __init__(self):
        super().__init__()
        self.means = []

    def on_batch_collected(self, batch):
        group = next(iter(self.experiment.group_map))
        self.means.append(batch.get(("next", group, "reward")).mean().item())


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=3000, help="collected env steps")
    ap.add_argument("--batch", type=int, default=500, help="env steps per collected batch")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cfg = ExperimentConfig.get_from_yaml()
    cfg.max_n_frames = args.frames
    cfg.on_policy_collected_frames_per_batch = args.batch
    cfg.on_policy_n_envs_per_worker = 1
    cfg.on_policy_minibatch_size = min(cfg.on_policy_minibatch_size, args.batch)
    cfg.on_policy_n_minibatch_iters = 4
    cfg.lr = 3e-4
    cfg.evaluation = False
    cfg.render = False
    cfg.loggers = []
    cfg.create_json = False
    cfg.checkpoint_at_end = False
    steps = StepRewards()
    with tempfile.TemporaryDirectory() as folder:
        cfg.save_folder = folder
        experiment = Experiment(
            task=formation_task(),
            algorithm_config=MappoConfig.get_from_yaml(),
            model_config=MlpConfig.get_from_yaml(),
            critic_model_config=MlpConfig.get_from_yaml(),
            seed=args.seed,
            config=cfg,
            callbacks=[steps],
        )
        experiment.run()
    print(
        f"BenchMARL MAPPO, formation, {args.frames} frames: mean step reward per UAV "
        f"{steps.means[0]:.3f} (first batch) -> {steps.means[-1]:.3f} (last of {len(steps.means)})"
    )


if __name__ == "__main__":
    main()
