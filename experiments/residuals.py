#!/usr/bin/env python
"""How a residual learner's corrections relate to the scripted baseline's command, near the
obstacles and away from them.

    python experiments/residuals.py --run RUN [--episodes 30] [--seed 5000] [--near 60] [--far 150] [--json FILE|-]

For a run trained with ``action.prior: scripted``, flown with its mean actions on the run's
scenario: per channel (theta, phi, delta_t), over the steps that start within ``near`` metres of an
obstacle surface and those that start beyond ``far``, the mean correction and its mean size as
fractions of the channel's bound, and the least-squares slope of the correction (in command units)
on the baseline's command of the same step, with their correlation. A negative slope damps what the
baseline commands, a positive one amplifies it. ``--episode SEED`` flies that one episode instead
and lists every step of every UAV: the nearest obstacle surface, the baseline's command and the
correction over its bound, and how the episode ended. ``--losses`` lists, for every UAV of the
episodes lost at an obstacle, its last ``--last`` steps: the mean baseline command and correction
in theta and phi, and the share of the baseline's pitch command the correction took back. Use
validation seeds (the default 5000 is the studies' validation range), not the held-out ones.

    python experiments/residuals.py --run RUN --episode 5080
    python experiments/residuals.py --run RUN --episodes 200 --losses
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from majppo import cli_io

CHANNELS = ("theta", "phi", "delta_t")
DODGE = 0.05  # rad: a lost UAV's mean pitch command at least this large is a vertical dodge (level: -0.016)


def corrections(run: str, seeds) -> dict:
    """Over every step of every UAV of the episodes: ``prior`` commands (n, 3), ``correction`` (n, 3),
    the nearest obstacle surface at the start of the step (``nearest``, n), ``step``, ``uav`` and
    ``episode`` (n); ``bound`` (3,) of the corrections; per episode of ``seeds``, its ``end`` (its
    termination or "truncated") and ``contact`` (the UAVs in obstacle contact at its last step)."""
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
                # seed: the episode the loop below is flying
                row = (env.prior_command[i], np.clip(actions[a], -bound, bound), nearest[a], env.t + 1, i, seed)
                rows.append(row)
        return actions

    def on_step(t, env, obs, rewards, infos):
        nearest.update({a: info["distances"]["nearest_obstacle"] for a, info in infos.items()})

    ends, contact = [], []
    for seed in seeds:
        result = play_episode(env, recorded, seed, on_step)
        ends.append(result.end)
        contact.append([i for i, a in enumerate(env.possible_agents) if result.infos[a].get("obstacle_contact")])
    env.close()
    prior, corr, dist, step, uav, episode = (np.array(c) for c in zip(*rows, strict=True))
    return {
        "prior": prior,
        "correction": corr,
        "nearest": dist,
        "step": step,
        "uav": uav,
        "episode": episode,
        "bound": bound,
        "seeds": [int(x) for x in seeds],
        "end": ends,
        "contact": contact,
    }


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
    ap.add_argument("--episode", type=cli_io.nonnegative_int, metavar="SEED", help="list the steps of this episode")
    ap.add_argument("--losses", action="store_true", help="the last steps of every UAV lost at an obstacle")
    ap.add_argument("--last", type=cli_io.positive_int, default=8, help="steps before a contact (with --losses)")
    args = ap.parse_args(argv)
    seeds = range(args.seed, args.seed + args.episodes) if args.episode is None else [args.episode]
    try:
        cli_io.check_json_dest(args.json)
        if args.far < args.near:
            raise cli_io.UsageError(f"--far {args.far}: below --near {args.near}")
        got = corrections(args.run, seeds)
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    if args.episode is not None:
        return _steps(args, got)
    if args.losses:
        return _losses(args, got)
    prior, corr, bound, dist = got["prior"], got["correction"], got["bound"], got["nearest"]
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


def _steps(args, got: dict) -> int:
    """The --episode listing: one row a step and UAV."""
    report = cli_io.report_stream(args.json)
    print(f"{args.run}: episode {args.episode}, {got['end'][0]}", file=report)
    print("step  UAV  nearest (m)   baseline theta   phi  delta_t   correction/bound theta   phi  delta_t", file=report)
    rows = []
    for t, i, d, p, c in zip(got["step"], got["uav"], got["nearest"], got["prior"], got["correction"], strict=True):
        c = c / got["bound"]
        cells = f"{p[0]:+14.2f} {p[1]:+5.2f} {p[2]:+8.2f}   {c[0]:+22.2f} {c[1]:+5.2f} {c[2]:+8.2f}"
        print(f"{t:4d} {i:4d} {d:12.1f}   {cells}", file=report)
        rows.append({"step": int(t), "uav": int(i), "nearest": float(d), "prior": p.tolist(), "correction": c.tolist()})
    if args.json:
        cli_io.write_json({"run": args.run, "episode": args.episode, "end": got["end"][0], "steps": rows}, args.json)
    return 0


def losses(got: dict, last: int) -> list[dict]:
    """Per UAV in obstacle contact at an episode's end: its last `last` steps' mean baseline command
    and correction (command units) in theta and phi, their nearest-obstacle range, and the share of
    the baseline's mean pitch command the mean correction took back (positive: damped; None where
    that command is no vertical dodge, below ``DODGE``)."""
    out = []
    for seed, end, lost in zip(got["seeds"], got["end"], got["contact"], strict=True):
        for i in lost:
            m = (got["episode"] == seed) & (got["uav"] == i)
            m &= got["step"] > got["step"][m].max() - last
            p, c = got["prior"][m].mean(axis=0), got["correction"][m].mean(axis=0)
            out.append(
                {
                    "episode": int(seed),
                    "uav": int(i),
                    "end": end,
                    "nearest": [float(got["nearest"][m].max()), float(got["nearest"][m].min())],
                    "prior": {"theta": float(p[0]), "phi": float(p[1])},
                    "correction": {"theta": float(c[0]), "phi": float(c[1])},
                    "theta_taken_back": float(-c[0] / p[0]) if abs(p[0]) >= DODGE else None,
                }
            )
    return out


def _losses(args, got: dict) -> int:
    """The --losses listing: one row per UAV lost at an obstacle."""
    rows = losses(got, args.last)
    report = cli_io.report_stream(args.json)
    seeds = f"{got['seeds'][0]}-{got['seeds'][-1]}"
    print(f"{args.run}: UAVs lost at an obstacle in episodes {seeds}, their last {args.last} steps", file=report)
    print("episode  UAV  nearest (m)   baseline theta    phi   correction theta    phi   theta taken back", file=report)
    for r in rows:
        p, c, (far, near), share = r["prior"], r["correction"], r["nearest"], r["theta_taken_back"]
        print(
            f"{r['episode']:7d} {r['uav']:4d} {far:6.0f}-{near:<5.0f}  {p['theta']:+14.2f} {p['phi']:+6.2f}"
            f"   {c['theta']:+16.2f} {c['phi']:+6.2f}   {'-' if share is None else f'{share:+.2f}':>16s}",
            file=report,
        )
    dodged = np.array([r["theta_taken_back"] for r in rows if r["theta_taken_back"] is not None])
    if len(dodged):
        print(
            f"{len(dodged)} of {len(rows)} dove or climbed (|theta| >= {DODGE} rad); the correction damped "
            f"{(dodged > 0).sum()} of them, median share taken back {np.median(dodged):+.2f}",
            file=report,
        )
    if args.json:
        cli_io.write_json({"run": args.run, "episodes": seeds, "last": args.last, "losses": rows}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
