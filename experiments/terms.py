#!/usr/bin/env python
"""Where a trained team gains or loses against the scripted baseline: the reward's components and
the airspeed error, per stretch of the episode, for both on the same episodes.

    python experiments/terms.py --run RUN [--episodes 20] [--seed 5000] [--stretch 10] [--json FILE|-]

Both fly the run's scenario (the baseline with its ENV_OVERRIDES, as in the study); each cell is the
mean over the episodes' steps in that stretch and over the UAVs of one component of
``infos[agent]["reward_components"]`` (the terminal cost apart), and of |V - V_target| (m/s, V the airspeed: the
per-step term of E_v). Use validation seeds (the default 5000 is the studies' validation range), not
the held-out ones.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from majppo import cli_io


def speed_error(env) -> float:
    """|V - V_target| averaged over the UAVs, V the airspeed that E_v measures (not the ground speed,
    which differs from it in wind)."""
    return float(np.abs(np.atleast_1d(env.uav.airspeed) - env.scenario.V_target).mean())


def stretches(run: str, policy: str, seeds, stretch: int) -> dict[str, list[float]]:
    """Per column (components, then "|V - V_target|"), the mean per stretch of `stretch` steps."""
    from majppo.episode import play_episode
    from majppo.replay import replay_setup

    factory, _, make_policy = replay_setup(run=run, policy=policy)
    env = factory()
    pol = make_policy(env)
    sums: dict[str, dict[int, list[float]]] = {}

    def on_step(t, env, obs, rewards, infos):
        if t == 0:
            return
        parts = [i["reward_components"] for i in infos.values()]  # the UAVs still flying
        row = {n: np.mean([p[n] for p in parts]) for n in parts[0] if n != "terminal"}
        row["|V - V_target|"] = speed_error(env)
        for name, v in row.items():
            sums.setdefault(name, {}).setdefault((t - 1) // stretch, []).append(float(v))

    for seed in seeds:
        play_episode(env, pol, seed, on_step)
    env.close()
    return {name: [float(np.mean(per[k])) for k in sorted(per)] for name, per in sums.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cli_io.run_episode_arguments(ap, episodes=20)
    ap.add_argument("--stretch", type=cli_io.positive_int, default=10, help="steps per stretch")
    args = ap.parse_args(argv)
    seeds = range(args.seed, args.seed + args.episodes)
    try:
        cli_io.check_json_dest(args.json)
        out = {p: stretches(args.run, p, seeds, args.stretch) for p in ("trained", "scripted")}
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    report = cli_io.report_stream(args.json)
    n = max(len(v) for v in out["trained"].values())
    print(f"{args.run}: trained / scripted, mean per step and UAV, seeds {seeds.start}-{seeds.stop - 1}", file=report)
    names = list(out["trained"])
    print("steps    " + "".join(f"{c:>22s}" for c in names), file=report)
    for k in range(n):
        cells = []
        for c in names:
            a, b = out["trained"][c], out["scripted"].get(c, [])
            cells.append(f"{a[k] if k < len(a) else float('nan'):+10.3f} /{b[k] if k < len(b) else float('nan'):+8.3f}")
        lo = k * args.stretch + 1
        print(f"{lo:3d}-{lo + args.stretch - 1:3d}  " + "".join(f"{c:>22s}" for c in cells), file=report)
    if args.json:
        cli_io.write_json(
            {"run": args.run, "seeds": [seeds.start, seeds.stop - 1], "stretch": args.stretch, **out}, args.json
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
