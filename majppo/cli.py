"""Command line: ``majppo train`` and ``majppo eval`` (subparsers; a ``replay`` command can be added
by registering another subparser in ``build_parser``)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _add_train(sub) -> None:
    p = sub.add_parser("train", help="train MAJPPO / MAIPPO / MAPPO from a YAML configuration")
    p.add_argument("--config", help="training YAML (configs/train/*.yaml); with --resume the run's own config.yaml is used")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--seed", type=int, help="overrides train.seed")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a configuration key, e.g. --set ppo.lr=3e-4 (value parsed as YAML)")
    p.add_argument("--resume", action="store_true", help="continue from RUN_DIR/checkpoints/last.pt")
    p.add_argument("--workers", type=int, help="rollout worker processes (default: train.workers or CPU count)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_train)


def _add_eval(sub) -> None:
    p = sub.add_parser("eval", help="deterministic (mean-action) evaluation of a trained run")
    p.add_argument("--run", required=True, help="run directory")
    p.add_argument("--checkpoint", help="checkpoint file (default: RUN/checkpoints/last.pt)")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=1_000_000_000, help="first seed; episodes use seed, seed+1, ...")
    p.add_argument("--backend", help="override env.backend")
    p.add_argument("--json", help="write per-episode values and the summary to this file")
    p.set_defaults(func=cmd_eval)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="majppo", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_train(sub)
    _add_eval(sub)
    return parser


def cmd_train(args) -> int:
    import yaml

    from .config import ConfigError, apply_overrides, config_from_dict
    from .trainer import Trainer

    sets = list(args.set)
    if args.seed is not None:
        sets.append(f"train.seed={args.seed}")
    run_dir = Path(args.out)
    try:
        if args.resume:
            src = run_dir / "config.yaml"
            if not src.exists():
                print(f"error: --resume: {src} does not exist", file=sys.stderr)
                return 2
        else:
            if not args.config:
                print("error: --config is required (unless --resume)", file=sys.stderr)
                return 2
            src = Path(args.config)
        with open(src) as f:
            data = yaml.safe_load(f) or {}
        cfg = config_from_dict(apply_overrides(data, sets))
    except ConfigError as e:
        print(f"configuration error: {e}", file=sys.stderr)
        return 2
    try:
        trainer = Trainer(cfg, run_dir, resume=args.resume, workers=args.workers, progress=not args.no_progress)
    except (FileExistsError, FileNotFoundError, ImportError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        out = trainer.train()
    except KeyboardInterrupt:
        print("aborted; resume from the last checkpoint with --resume", file=sys.stderr)
        return 130
    finally:
        trainer.close()
    if out["interrupted"]:
        print(f"interrupted after iteration {out['iteration']}; checkpoint written, continue with --resume")
        return 130
    print(f"done: {out['iteration']} iterations, run in {run_dir}")
    return 0


def cmd_eval(args) -> int:
    import torch

    from .evaluate import TrainedPolicy, evaluate, format_table, write_json
    from .rollout import EnvFactory

    torch.set_num_threads(1)  # batch-1 inference: threads only add synchronisation

    policy = TrainedPolicy.from_run(args.run, args.checkpoint)
    factory = EnvFactory.from_config(policy.cfg.env, backend=args.backend)
    seeds = list(range(args.seed, args.seed + args.episodes))
    rows = evaluate(policy, factory, seeds)
    print(format_table(rows, title=f"{args.run} (iteration {policy.iteration}, {policy.cfg.algo.name}), "
                                   f"{len(seeds)} episodes, seeds {seeds[0]}..{seeds[-1]}"))
    if args.json:
        write_json(rows, args.json, run=str(args.run), iteration=policy.iteration, seeds=seeds)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
