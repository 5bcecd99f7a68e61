#!/usr/bin/env python
"""How a residual learner's corrections relate to the scripted baseline's command, near the
obstacles and away from them.

    python tools/residuals.py --run RUN [--episodes 30] [--seed 5000] [--near 60] [--far 150] [--json FILE|-]

For a run trained with ``action.prior: scripted``, flown with its mean actions on the run's
scenario: per channel (theta, phi, delta_t), over the steps that start within ``near`` metres of an
obstacle surface and those that start beyond ``far``, the mean correction and its mean size as
fractions of the channel's bound, and the least-squares slope of the correction (in command units)
on the baseline's command of the same step, with their correlation. A negative slope damps what the
baseline commands, a positive one amplifies it. Use validation seeds (the default 5000 is the
studies' validation range), not the held-out ones.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from majppo import cli_io

CHANNELS = ("theta", "phi", "delta_t")


def corrections(run: str, seeds) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(prior commands (n, 3), corrections (n, 3), their bounds (3,), nearest obstacle surface at the
    start of each step (n,)) over every step of every UAV of the episodes."""
    from majppo.episode import play_episode
    from majppo.replay import replay_setup

    factory, _, make_policy = replay_setup(run=run, policy="trained")
    env = factory()
    if env.scenario.action.prior != "scripted":
        env.close()
        raise cli_io.UsageError(f"--run {run}: its actions are not corrections of a baseline (action.prior: none)")
    policy = make_policy(env)
    bound = env.action_space(env.possible_agents[0]).high.astype(float)
    rows, nearest = [], {}

    def recorded(obs):
        actions = policy(obs)
        for i, a in enumerate(env.possible_agents):
            if a in actions:
                rows.append((env.prior_command[i], np.clip(actions[a], -bound, bound), nearest[a]))
        return actions

    def on_step(t, env, obs, rewards, infos):
        nearest.update({a: info["distances"]["nearest_obstacle"] for a, info in infos.items()})

    for seed in seeds:
        play_episode(env, recorded, seed, on_step)
    env.close()
    prior, corr, dist = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
    return prior, corr, bound, dist


def relation(prior: np.ndarray, corr: np.ndarray, bound: np.ndarray) -> dict[str, dict[str, float]]:
    """Per channel: mean and mean |correction| over its bound, slope and correlation on the prior."""
    out = {}
    for k, name in enumerate(CHANNELS):
        x, y = prior[:, k], corr[:, k]
        spread = x.std() > 0 and y.std() > 0
        out[name] = {
            "mean": float(y.mean() / bound[k]),
            "mean_abs": float(np.abs(y).mean() / bound[k]),
            "slope": float(np.polyfit(x, y, 1)[0]) if x.std() > 0 else float("nan"),
            "correlation": float(np.corrcoef(x, y)[0, 1]) if spread else float("nan"),
        }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cli_io.run_episode_arguments(ap, episodes=30)
    ap.add_argument("--near", type=cli_io.positive_float, default=60.0, help="m: steps this close to an obstacle")
    ap.add_argument("--far", type=cli_io.positive_float, default=150.0, help="m: steps at least this far from all")
    args = ap.parse_args(argv)
    seeds = range(args.seed, args.seed + args.episodes)
    try:
        cli_io.check_json_dest(args.json)
        if args.far < args.near:
            raise cli_io.UsageError(f"--far {args.far}: below --near {args.near}")
        prior, corr, bound, dist = corrections(args.run, seeds)
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    out = {}
    for name, mask in (("near", dist < args.near), ("far", dist >= args.far)):
        out[name] = {"steps": int(mask.sum())}
        if mask.sum() > 1:
            out[name].update(relation(prior[mask], corr[mask], bound))
    report = cli_io.report_stream(args.json)
    print(f"{args.run}: corrections of the baseline's command, seeds {seeds.start}-{seeds.stop - 1}", file=report)
    print("steps                 channel   mean/bound  |mean|/bound   slope on prior  correlation", file=report)
    for name, limit in (("near", f"< {args.near:g} m"), ("far", f">= {args.far:g} m")):
        part = out[name]
        if CHANNELS[0] not in part:
            print(f"{name} {limit:>9s} {part['steps']:5d}  (too few steps)", file=report)
            continue
        for ch in CHANNELS:
            c = part[ch]
            print(
                f"{name} {limit:>9s} {part['steps']:5d}  {ch:>8s}   {c['mean']:+9.3f}  {c['mean_abs']:12.3f}"
                f"   {c['slope']:+14.3f}  {c['correlation']:+11.2f}",
                file=report,
            )
    if args.json:
        cli_io.write_json(
            {"run": args.run, "seeds": [seeds.start, seeds.stop - 1], "near": args.near, "far": args.far, **out},
            args.json,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
