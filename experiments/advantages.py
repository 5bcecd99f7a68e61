#!/usr/bin/env python
"""How much of a training batch's advantage variance the episodes that lose a UAV carry.

    python experiments/advantages.py --run RUN [--iterations 2] [--clip 3 5 10] [--json FILE|-]

From the run's last checkpoint, the batches of its next ``--iterations`` iterations (the training
episodes, exploration on, in this process; the run directory is only read) and the advantages the
update computes from them (MAJPPO's joint ones for MAJPPO), before normalisation. Reported: the
episodes in which a UAV was lost (terminated: contact or crash), their share of the advantage
variance, the advantages' std with and without them, and per ``--clip`` c the same share after the
robust normalisation of ``ppo.adv_clip = c`` (majppo/README.md).
"""

from __future__ import annotations

import argparse
import sys

import torch

from majppo import cli_io


def loss_share(adv: torch.Tensor, mask: torch.Tensor, lost: torch.Tensor) -> float:
    """The share of the summed squared deviations from the mean of adv (agents, E, T), over the valid
    steps of `mask` (E, T), that lies in the episodes `lost` (E,)."""
    m = mask.bool().expand_as(adv)
    dev = (adv - adv[m].mean()) ** 2 * m
    total = dev.sum()
    return float(dev[:, lost].sum() / total) if total > 0 else 0.0


def measure(run: str, iterations: int, clips: list[float]) -> dict:
    from majppo.algos import MultiAgentPPO, robust_advantages
    from majppo.buffer import pad_episodes
    from majppo.policy import EnvSpec
    from majppo.rollout import EpisodeSpec, InlineBackend
    from majppo.run import Run
    from majppo.trainer import episode_seed

    the_run = Run(run)
    cfg = the_run.config
    ckpt = the_run.load_checkpoint()
    env = the_run.env_factory()()
    learner = MultiAgentPPO(cfg, EnvSpec.from_env(env))
    env.close()
    learner.load_state_dict(ckpt["learner"])
    E = cfg.train.episodes_per_iteration
    its = range(ckpt["iteration"] + 1, ckpt["iteration"] + 1 + iterations)
    seeds = [episode_seed(cfg.train.seed, it, E, k) for it in its for k in range(E)]
    specs = [EpisodeSpec(j, seed) for j, seed in enumerate(seeds)]
    backend = InlineBackend(cfg, record_state=learner.centralised)
    try:
        episodes = backend.collect(learner.bundle.get_weights(), specs)
    finally:
        backend.close()
    batch = pad_episodes(episodes, cfg.ppo.chunk_len)
    adv, mask = learner.prepare(batch)["adv"].double(), batch.mask
    lost = batch.terminated.any(-1)
    m = mask.bool().expand_as(adv)
    kept = adv[:, ~lost][m[:, ~lost]]
    out = {
        "run": run,
        "checkpoint_iteration": ckpt["iteration"],
        "episodes": len(episodes),
        "episodes_with_a_loss": int(lost.sum()),
        "loss_share": loss_share(adv, mask, lost),
        "std": float(adv[m].std()),
        "std_without_losses": float(kept.std()) if kept.numel() > 1 else float("nan"),
        "clipped": {},
    }
    for c in clips:
        z = robust_advantages(adv, mask.double().expand_as(adv), c)  # over all agents, as for a shared actor
        out["clipped"][str(c)] = {
            "loss_share": loss_share(z, mask, lost),
            "clipped_fraction": float(((z.abs() >= c) & m).sum() / m.sum()),
        }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a run directory (config.yaml, checkpoints/)")
    ap.add_argument("--iterations", type=cli_io.positive_int, default=2, help="batches to collect")
    ap.add_argument("--clip", type=float, nargs="*", default=[3.0, 5.0, 10.0], help="ppo.adv_clip values")
    ap.add_argument("--json", metavar="FILE|-", help="also write the figures as JSON (- for stdout alone)")
    args = ap.parse_args(argv)
    try:
        cli_io.check_json_dest(args.json)
        if any(c <= 0 for c in args.clip):
            raise cli_io.UsageError(f"--clip: every value must be > 0, got {args.clip}")
        out = measure(args.run, args.iterations, args.clip)
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    report = cli_io.report_stream(args.json)
    print(
        f"{args.run} at iteration {out['checkpoint_iteration']}: {out['episodes_with_a_loss']} of "
        f"{out['episodes']} episodes lose a UAV and carry {100 * out['loss_share']:.1f} % of the advantage "
        f"variance; std {out['std']:.2f}, {out['std_without_losses']:.2f} without them",
        file=report,
    )
    for c, v in out["clipped"].items():
        print(
            f"  ppo.adv_clip={c}: their share {100 * v['loss_share']:.1f} %, "
            f"{100 * v['clipped_fraction']:.2f} % of the samples clipped",
            file=report,
        )
    if args.json:
        cli_io.write_json(out, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
