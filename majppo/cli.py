"""Command line: ``majppo train``, ``majppo eval``, ``majppo replay`` and ``majppo study`` (subparsers).

The arguments and their dispatch only: the work is done by majppo.trainer, majppo.evaluate,
majppo.replay and majppo.study, the conventions (errors, --json, arguments naming files) are majppo.cli_io's.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import cli_io


def _add_train(sub) -> None:
    from .config import ROLLOUTS

    p = sub.add_parser("train", help="train MAJPPO / MAIPPO / MAPPO from a YAML configuration")
    p.add_argument(
        "--config",
        help="training YAML, or the name of a shipped one (configs/train/NAME.yaml, "
        "e.g. quick); with --resume the run's own config.yaml is used",
    )
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--seed", type=cli_io.nonnegative_int, help="overrides train.seed")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a configuration key, e.g. --set ppo.lr=3e-4 (value parsed as YAML)",
    )
    p.add_argument("--resume", action="store_true", help="continue from RUN_DIR/checkpoints/last.pt")
    p.add_argument(
        "--workers",
        type=cli_io.positive_int,
        help="rollout workers: processes or Ray actors (default: train.workers, "
        "else the CPU count, with Ray the cluster's CPUs)",
    )
    p.add_argument(
        "--rollout", choices=ROLLOUTS, help="rollout engine, overrides train.rollout (ray: pip install 'majppo[ray]')"
    )
    p.add_argument("--backend", help="simulator, overrides env.backend (jsbsim, ode or ode_numba for jsbsim_env)")
    p.add_argument(
        "--ray-address",
        metavar="auto|local|HOST:PORT",
        help="Ray cluster to join, overrides train.ray_address (default: $RAY_ADDRESS, else a local instance)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    cli_io.trust_arguments(p)
    p.set_defaults(func=cmd_train)


def _add_eval(sub) -> None:
    p = sub.add_parser("eval", help="deterministic (mean-action) evaluation of a trained run")
    p.add_argument("--run", required=True, help="run directory")
    p.add_argument("--checkpoint", help="checkpoint file (default: RUN/checkpoints/last.pt)")
    p.add_argument("--episodes", type=cli_io.positive_int, default=20)
    p.add_argument(
        "--seed", type=cli_io.nonnegative_int, default=1_000_000_000, help="first seed; episodes use seed, seed+1, ..."
    )
    p.add_argument("--backend", help="simulator, overrides env.backend (jsbsim, ode or ode_numba for jsbsim_env)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="fly the run's policy in its env changed by an env key, e.g. --set env.overrides.wind__gusts=light",
    )
    p.add_argument(
        "--json",
        metavar="FILE|-",
        help="write per-episode values and the summary to FILE (- for stdout; the table then goes to stderr)",
    )
    cli_io.trust_arguments(p)
    p.set_defaults(func=cmd_eval)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="majppo", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _add_train(sub)
    _add_eval(sub)
    _add_replay(sub)
    _add_study(sub)
    return parser


def cmd_train(args) -> int:
    from .checkpoint import CheckpointError
    from .config import ConfigError, apply_overrides, config_from_dict
    from .rollout import WorkerError
    from .run_lock import RunBusyError
    from .trainer import RunWriteError, Trainer

    cli_io.allow_factories(args)
    sets = list(args.set)
    if args.seed is not None:
        sets.append(f"train.seed={args.seed}")
    if args.rollout is not None:
        sets.append(f"train.rollout={args.rollout}")
    if args.ray_address is not None:
        sets.append(f"train.ray_address='{args.ray_address}'")  # quoted: YAML would read 1.2.3.4:80 oddly
    if args.backend is not None:
        sets.append(f"env.backend={json.dumps(args.backend)}")  # a string, whatever YAML would make of it
    run_dir = Path(args.out)
    if args.resume:
        src = run_dir / "config.yaml"
        if not src.exists():
            raise cli_io.UsageError(f"--resume: {src} does not exist")
        data = cli_io.read_yaml("--resume", src)
    else:
        if not args.config:
            raise cli_io.UsageError("--config is required (unless --resume)")
        data = cli_io.read_yaml("--config", cli_io.config_path(args.config))
    try:
        cfg = config_from_dict(apply_overrides(data, sets))
    except ConfigError as e:  # names the key
        return cli_io.fail(e)
    if args.backend is not None:  # an env that cannot be built names the flag, not only env.backend
        from .config import ROLLOUTS
        from .rollout import EnvFactory

        was = f" (the simulator; the rollout engine is --rollout {args.backend})" if args.backend in ROLLOUTS else ""
        try:
            factory = EnvFactory.from_config(cfg.env)
        except ImportError as e:  # FactoryNotAllowed: a factory of a file, not allowed
            return cli_io.fail(e)
        check_env(factory, f"--backend {args.backend}{was}")
    try:
        trainer = Trainer(
            cfg,
            run_dir,
            resume=args.resume,
            workers=args.workers,
            progress=not args.no_progress,
            trust_checkpoint=args.trust_checkpoint,
        )
    except (
        CheckpointError,
        ConfigError,
        ValueError,  # an env whose spaces the learner cannot use (majppo.policy), say
        FileExistsError,
        FileNotFoundError,
        ImportError,
        RunBusyError,
        WorkerError,
    ) as e:  # WorkerError: Ray unreachable
        return cli_io.fail(e)
    except OSError as e:  # a full disk before the first iteration
        return cli_io.fail(f"--out {run_dir}: {e.strerror or e}" + (f" ({e.filename})" if e.filename else ""))
    try:
        out = trainer.train()
    except KeyboardInterrupt:
        print("aborted; resume from the last checkpoint with --resume", file=sys.stderr)
        return 130
    except ImportError as e:  # e.g. ray missing in a worker's environment
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RunWriteError as e:  # a full disk: the message names the checkpoint to resume from
        return cli_io.fail(e)
    except WorkerError as e:  # rollouts failed for good (the trainer checkpointed what was complete)
        if getattr(e, "at_start", False):  # no backend at all: a setup error, like a bad configuration
            print(f"error: {e}", file=sys.stderr)
            return 2
        ck = getattr(e, "checkpoint", None)
        where = (
            f"run saved at iteration {trainer.iteration} in {ck}; continue with --resume"
            if ck
            else "no checkpoint written (no iteration completed)"
        )
        print(f"error: rollouts failed: {e}\n{where}", file=sys.stderr)
        return 3
    finally:
        trainer.close()
    if out["interrupted"]:
        print(f"interrupted after iteration {out['iteration']}; checkpoint written, continue with --resume")
        return 130
    print(f"done: {out['iteration']} iterations, run in {run_dir}")
    return 0


def check_env(factory, arg: str):
    """Build the env once, so that a bad env (an unknown backend, say) is an error naming `arg`
    before any episode runs; its EnvSpec."""
    from .policy import EnvSpec

    try:
        env = factory()
    except (ValueError, TypeError, ImportError) as e:
        raise cli_io.UsageError(f"{arg}: {e}") from None
    try:
        return EnvSpec.from_env(env)
    finally:
        env.close()


def cmd_eval(args) -> int:
    import torch

    from .config import ConfigError
    from .evaluate import evaluate, format_table, write_json
    from .run import Run

    torch.set_num_threads(1)  # batch-1 inference: threads only add synchronisation

    cli_io.check_json_dest(args.json)
    cli_io.allow_factories(args)
    run = Run(args.run)
    policy = run.policy(args.checkpoint, trust=args.trust_checkpoint)
    for kv in args.set:  # a training key changes nothing the evaluation flies
        if not kv.startswith("env."):
            raise cli_io.UsageError(f"--set {kv}: an evaluation changes env keys only (env.*)")
    try:  # the env of the checkpoint's config (the policy's), changed as asked
        factory = run.env_factory(args.set, backend=args.backend, config=policy.cfg)
    except ConfigError as e:  # names the key
        raise cli_io.UsageError(str(e)) from None
    changes = ([f"--backend {args.backend}"] if args.backend else []) + [f"--set {kv}" for kv in args.set]
    arg = " ".join(changes) or f"--run {args.run}: env"
    if not policy.spec.fits(check_env(factory, arg)):
        raise cli_io.UsageError(f"{arg}: the run's policy cannot fly this env (its agents, observations, actions)")
    seeds = list(range(args.seed, args.seed + args.episodes))
    rows = evaluate(policy, factory, seeds)
    print(
        format_table(
            rows,
            title=f"{args.run} (iteration {policy.iteration}, {policy.cfg.algo.name}), "
            f"{len(seeds)} episodes, seeds {seeds[0]}..{seeds[-1]}",
        ),
        file=cli_io.report_stream(args.json),
    )
    if args.json:
        write_json(rows, args.json, run=str(args.run), iteration=policy.iteration, seeds=seeds)
    return 0


def _add_replay(sub) -> None:
    from .replay import POLICIES, SCRIPTED_POLICY, ZERO_POLICY

    p = sub.add_parser(
        "replay",
        help="record deterministic episodes to a rerun .rrd file (and open the viewer)",
        description="Run episodes of a trained policy (--run) or of a hand-written one (--policy) "
        "in the env with render_mode='rerun' and write them to an .rrd file.",
    )
    p.add_argument("--run", help="run directory: its config.yaml builds the env, its checkpoint is the policy")
    p.add_argument(
        "--policy",
        choices=POLICIES,
        help=f"trained (default with --run; mean actions), scripted ({SCRIPTED_POLICY}), "
        f"zero ({ZERO_POLICY}: zero pitch and bank, trim throttle) or random",
    )
    p.add_argument("--checkpoint", help="checkpoint file (default: RUN/checkpoints/last.pt)")
    p.add_argument(
        "--config",
        help="training YAML (or a shipped one's name) whose env section builds the env "
        "when there is no --run (default: the built-in defaults, jsbsim_env:FormationEnv)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a configuration key of the env section, e.g. --set env.overrides.num_uavs=5",
    )
    p.add_argument("--backend", help="simulator, overrides env.backend (jsbsim, ode or ode_numba for jsbsim_env)")
    p.add_argument("--episodes", type=cli_io.positive_int, default=1)
    p.add_argument(
        "--seed", type=cli_io.nonnegative_int, default=1_000_000_000, help="first seed; episodes use seed, seed+1, ..."
    )
    p.add_argument("--rrd", help="output file (default: RUN/replay.rrd, or ./replay.rrd without --run)")
    p.add_argument("--spawn", action="store_true", help="also stream to a rerun viewer started for it")
    cli_io.trust_arguments(p)
    p.set_defaults(func=cmd_replay)


def cmd_replay(args) -> int:
    from .replay import replay

    cli_io.allow_factories(args)
    return replay(
        args.run,
        args.policy,
        args.checkpoint,
        args.config,
        args.set,
        args.backend,
        episodes=args.episodes,
        seed=args.seed,
        rrd=args.rrd,
        spawn=args.spawn,
        trust=args.trust_checkpoint,
    )


def _add_study(sub) -> None:
    from .study import cli as study_cli

    p = sub.add_parser(
        "study",
        help="a learning study from a YAML grid (configs/study/*.yaml): train, evaluate, tabulate with CIs",
        description=study_cli.DESCRIPTION,
    )
    study_cli.add_arguments(p)
    p.set_defaults(func=study_cli.run)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except cli_io.UsageError as e:
        return cli_io.fail(e)


if __name__ == "__main__":
    sys.exit(main())
