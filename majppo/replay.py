"""``majppo replay``: episodes of a trained or hand-written policy recorded to a rerun .rrd file.

``replay_setup`` turns the command's arguments (a run, a policy name, a configuration and overrides)
into an env factory and a policy; tools/plots.py uses it for its episode figure. ``replay`` builds
the env with ``render_mode="rerun"``, plays the episodes (majppo.episode.play_episode) and reports
them. The hand-written policies belong to the env package: they are named by import path and
resolved when asked for, so majppo has no import of jsbsim_env.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import cli_io

REPLAY_APP_ID = "majppo_formation"  # the rerun application id of jsbsim_env.recording (blueprints are per app)
# Hand-written policies of the formation env, one implementation each (tools/fly.py uses the same):
# "zero" is zero pitch and bank at the trim throttle of V_target, as in docs/environments.md's table.
SCRIPTED_POLICY = "jsbsim_env.baselines.policies:ScriptedPolicy"
ZERO_POLICY = "jsbsim_env.baselines.policies:ZeroPolicy"
FORMATION_ENV = "jsbsim_env:FormationEnv"  # the env they fly
POLICIES = ("trained", "scripted", "zero", "random")


def replay_setup(run=None, policy=None, checkpoint=None, config=None, sets=(), backend=None, trust=False):
    """(EnvFactory, policy name, make_policy(env) -> callable with reset()) for ``majppo replay`` and
    tools/plots.py. Raises cli_io.UsageError (naming the argument), ConfigError (naming the key) or
    ImportError with a readable message (FactoryNotAllowed: an env.factory nobody allowed). ``trust``
    reads the checkpoint with plain pickle (majppo.checkpoint)."""
    from .config import Config, apply_overrides, config_from_dict
    from .episode import RandomPolicy
    from .rollout import EnvFactory, resolve_factory
    from .run import Run

    policy = policy or ("trained" if run else None)
    if policy is None:
        raise cli_io.UsageError("--policy: give --run RUN_DIR or --policy {scripted,zero,random}")
    if policy == "trained" and not run:
        raise cli_io.UsageError("--policy trained needs --run RUN_DIR")
    trained = None
    if run:
        if policy == "trained":
            trained = Run(run).policy(checkpoint, trust=trust)
            data = trained.cfg.to_dict()
        else:
            data = Run(run).config_dict()
    elif config:
        data = cli_io.read_yaml("--config", cli_io.config_path(config))
    else:
        data = Config().to_dict()
    cls = None
    if policy in ("scripted", "zero"):
        path = SCRIPTED_POLICY if policy == "scripted" else ZERO_POLICY
        try:
            cls = resolve_factory(path)
        except ImportError as e:
            raise ImportError(f"--policy {policy} needs {path} ({e}); use --policy random") from None
    cfg = config_from_dict(apply_overrides(data, list(sets)))
    if cls is not None and cfg.env.factory == FORMATION_ENV:
        # a learner's scenario, with the sensor and actions the hand-written policy flies (--set wins)
        env_data = data.setdefault("env", {})
        env_data["overrides"] = {**(env_data.get("overrides") or {}), **cls.ENV_OVERRIDES}
        cfg = config_from_dict(apply_overrides(data, list(sets)))
    factory = EnvFactory.from_config(cfg.env, backend=backend)

    def make_policy(env):
        if policy == "trained":
            trained.reset()
            return trained
        if cls is not None:
            return cls(env)
        return RandomPolicy(env)

    return factory, policy, make_policy


def replay(
    run=None,
    policy=None,
    checkpoint=None,
    config=None,
    sets=(),
    backend=None,
    episodes: int = 1,
    seed: int = 1_000_000_000,
    rrd=None,
    spawn: bool = False,
    trust: bool = False,
) -> int:
    """Record ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) to ``rrd`` (default:
    RUN/replay.rrd, or ./replay.rrd without a run), and to a rerun viewer started for it with
    ``spawn``; prints one line per episode. Returns the exit status (2: an error, printed)."""
    import torch

    from .config import ConfigError
    from .episode import play_episode
    from .rollout import resolve_factory

    torch.set_num_threads(1)
    try:
        factory, policy_name, make_policy = replay_setup(run, policy, checkpoint, config, sets, backend, trust)
    except (ConfigError, ImportError) as e:
        return cli_io.fail(e)
    rrd = Path(rrd) if rrd else (Path(run) / "replay.rrd" if run else Path("replay.rrd"))
    rrd.parent.mkdir(parents=True, exist_ok=True)
    recording, stream = str(rrd), None
    if spawn:
        import rerun as rr

        stream = rr.RecordingStream(REPLAY_APP_ID)
        rr.spawn(connect=False, recording=stream)  # starts a viewer listening on the default port
        stream.set_sinks(rr.FileSink(str(rrd)), rr.GrpcSink("rerun+http://127.0.0.1:9876/proxy"))  # file + viewer
        recording = stream
    try:
        env = resolve_factory(factory.factory)(
            config=factory.scenario,
            backend=factory.backend,
            render_mode="rerun",
            recording=recording,
            **factory.overrides,
        )
    except (TypeError, ValueError) as e:
        print(f"error: env.factory {factory.factory!r} cannot record (render_mode='rerun'): {e}", file=sys.stderr)
        return 2
    recorder = getattr(env, "recorder", None)
    try:
        pol = make_policy(env)
    except (ImportError, ValueError) as e:  # ValueError: a policy that cannot fly this env (it says why)
        env.close()
        print(f"error: {e}", file=sys.stderr)
        return 2
    label = f"{Path(run).name} " if run else ""
    if recorder is not None:
        recorder.rec.send_recording_name(f"replay {label}{policy_name}, seeds {seed}..{seed + episodes - 1}")
    try:
        for k in range(episodes):
            if recorder is not None:
                recorder.episode_info = {"seed": seed + k, "policy": policy_name}
            ep = play_episode(env, pol, seed + k)
            em = ep.metrics
            extra = "".join(f" {m}={em[m]:.4g}" for m in ("E_d", "E_h", "E_v", "collision", "success") if m in em)
            print(f"episode {k} seed {seed + k}: {ep.length} steps, return {ep.total_return:.4g}, {ep.end}{extra}")
    finally:
        env.close()
        if stream is not None:
            stream.flush()
            stream.disconnect()
    print(f"wrote {rrd} ({episodes} episode{'s' if episodes > 1 else ''}, policy {policy_name})")
    print(f"open it with: rerun {rrd}")
    return 0
