#!/usr/bin/env python
"""Fly a hand-written policy in FormationEnv and print the metrics table of ``majppo eval``.

    python tools/fly.py --policy scripted --episodes 100 --seed 0
    python tools/fly.py --policy random --episodes 20 --seed 0 --backend ode --json random.json
    python tools/fly.py --policy zero --scenario tracking --set env.overrides.num_obstacles=10

Episodes use the seeds S, S+1, ..., S+N-1 (the env's reset seed); the same code as ``majppo eval``
(majppo.evaluate.evaluate, format_table, write_json) runs and reports them, so scripted and learned
policies are measured alike. --set is majppo's (``majppo eval``/``replay``/``train``, parsed by
majppo.config.apply_overrides, values as YAML), its env keys: env.overrides.KEY=VALUE a scenario key
(``__`` for a nested one: env.overrides.reward__variant=tracking), env.scenario=NAME, env.backend=ode.
"""

from __future__ import annotations

import argparse
import sys
import time

from majppo import cli_io

POLICIES = ("scripted", "random", "zero")


ENV_KEYS = ("scenario", "backend", "overrides")  # of majppo's env section: fly flies FormationEnv


def parse_sets(items: list[str], scenario=None) -> tuple:
    """(scenario, FormationEnv's keyword overrides, backend among them) of the ``--set`` values, read
    as majppo reads its own (majppo.config.apply_overrides) onto an env section of `scenario`."""
    from majppo.config import ConfigError, apply_overrides

    for item in items:
        key = item.partition("=")[0].strip()
        if "=" not in item or not key.startswith("env.") or key.split(".")[1] not in ENV_KEYS:
            raise cli_io.UsageError(
                f"--set {item}: expected env.overrides.KEY=VALUE, env.scenario=NAME or env.backend=NAME "
                "(the keys of majppo's --set)"
            )
    try:
        env = apply_overrides({"env": {"scenario": scenario}}, items)["env"]
    except ConfigError as e:  # names the key
        raise cli_io.UsageError(f"--set {e}") from None
    overrides = env.get("overrides") or {}
    if not isinstance(overrides, dict):
        raise cli_io.UsageError(f"--set env.overrides: expected a mapping, got {overrides!r}")
    return env["scenario"], {**overrides, **({"backend": env["backend"]} if "backend" in env else {})}


def build_policy(name: str, env):
    from jsbsim_env.baselines.policies import ScriptedPolicy, ZeroPolicy
    from majppo.episode import RandomPolicy

    if name == "scripted":
        return ScriptedPolicy(env)
    if name == "random":  # the one of majppo replay and tools/plots.py: an episode's draws follow its seed
        return RandomPolicy(env)
    if name == "zero":
        return ZeroPolicy(env)
    raise ValueError(f"unknown policy {name!r}; choose from {POLICIES}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", choices=POLICIES, default="scripted")
    ap.add_argument("--episodes", type=cli_io.positive_int, default=10)
    ap.add_argument(
        "--seed", type=cli_io.nonnegative_int, default=0, help="first episode seed (episodes use seed, seed+1, ...)"
    )
    ap.add_argument("--backend", choices=["jsbsim", "ode", "ode_numba"], help="override the scenario's backend")
    ap.add_argument(
        "--scenario", help="scenario YAML or a shipped scenario's name, e.g. tracking (default: the paper's)"
    )
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an env key, as majppo's --set: env.overrides.KEY=VALUE, env.scenario=NAME, env.backend=NAME",
    )
    ap.add_argument(
        "--json",
        metavar="FILE|-",
        help="write per-episode values and the summary to FILE (- for stdout; the table then goes to stderr)",
    )
    args = ap.parse_args(argv)

    from jsbsim_env.task.formation_env import FormationEnv
    from jsbsim_env.task.scenario import ScenarioError, load_scenario
    from majppo.evaluate import evaluate, format_table, write_json

    try:
        cli_io.check_json_dest(args.json)
        try:
            load_scenario(args.scenario)
        except ScenarioError as exc:
            raise cli_io.UsageError(f"--scenario {args.scenario}: {exc}") from None
        scenario, overrides = parse_sets(args.set, args.scenario)
        if args.backend:
            overrides["backend"] = args.backend

        def factory():
            return FormationEnv(config=scenario, **overrides)

        try:
            env = factory()  # the policy reads the scenario constants and spaces from it, nothing else
        except ValueError as exc:  # ScenarioError included: the scenario file loaded, so an override is wrong
            raise cli_io.UsageError(f"--set {' '.join(args.set)}: {exc}") from None
        try:
            policy = build_policy(args.policy, env)
        except ValueError as exc:  # e.g. the scripted policy on an observation it cannot read
            env.close()
            raise cli_io.UsageError(f"--policy {args.policy}: {exc}") from None
    except cli_io.UsageError as exc:
        return cli_io.fail(exc)
    backend = env.scenario.backend
    env.close()
    seeds = list(range(args.seed, args.seed + args.episodes))
    t0 = time.perf_counter()
    rows = evaluate(policy, factory, seeds)
    wall = time.perf_counter() - t0
    print(
        format_table(
            rows,
            title=f"{args.policy} policy, {backend} backend, {scenario or 'paper scenario'}"
            f"{' ' + ' '.join(args.set) if args.set else ''}, {len(seeds)} episodes, "
            f"seeds {seeds[0]}..{seeds[-1]} ({wall:.1f} s)",
        ),
        file=cli_io.report_stream(args.json),
    )
    if args.json:
        write_json(
            rows,
            args.json,
            policy=args.policy,
            backend=backend,
            scenario=scenario,
            overrides=overrides,
            seeds=seeds,
            wall_seconds=wall,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
