"""Training-level behaviour on the toy env: xi = 1 is MAIPPO, determinism, resume, worker failures,
learning, MAPPO."""

import time

import numpy as np
import pytest
import torch

from majppo.algos import MultiAgentPPO
from majppo.policy import ActorBundle, EnvSpec
from majppo.rollout import EpisodeSpec, InlineBackend, ProcessBackend, WorkerError, worker_shares
from majppo.toy import ToyFormationEnv
from majppo.trainer import Trainer
from majppo_helpers import read_rows, toy_config


def _params(learner):
    return [p.detach().clone() for m in (learner.bundle.actors, *learner.critics) for p in m.parameters()]


def _one_update(cfg, episodes=None):
    torch.manual_seed(cfg.train.seed)
    spec = EnvSpec.from_env(ToyFormationEnv())
    learner = MultiAgentPPO(cfg, spec)
    if episodes is None:
        with InlineBackend(cfg) as b:
            episodes = b.collect(learner.bundle.get_weights(), [EpisodeSpec(k, k) for k in range(6)])
    learner.update(episodes)
    return learner, episodes


@pytest.mark.parametrize("mode", ["mean", "ema"])
def test_xi_one_reproduces_maippo_exactly(mode):
    ref, eps = _one_update(toy_config("algo.name=maippo"))
    same, _ = _one_update(toy_config("algo.name=majppo", "algo.xi=1.0", f"algo.joint_mode={mode}"), eps)
    other, _ = _one_update(toy_config("algo.name=majppo", "algo.xi=0.9", f"algo.joint_mode={mode}"), eps)
    a, b, c = _params(ref), _params(same), _params(other)
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(torch.equal(x, z) for x, z in zip(a, c, strict=True))  # the test can fail: xi < 1 changes the update


# the mission configuration's learner: one shared feed-forward actor and critic, learned std, KL limit
SHARED_MLP = ["model.arch=mlp", "algo.share_params=true", "model.learn_std=true", "ppo.target_kl=0.05"]


@pytest.mark.parametrize(
    "learner", [[], SHARED_MLP, [*SHARED_MLP, "ppo.value_streams=[terminal]"]], ids=["lstm", "shared-mlp", "streams"]
)
def test_two_iteration_run_is_deterministic_and_independent_of_workers(tmp_path, learner):
    runs = []
    for name, extra in [
        ("a", ["train.rollout=process", "train.workers=2"]),
        ("b", ["train.rollout=process", "train.workers=2"]),
        ("c", ["train.rollout=inline"]),
        ("d", ["train.rollout=process", "train.workers=3"]),
    ]:
        tr = Trainer(
            toy_config("train.iterations=2", "train.seed=7", *learner, *extra), tmp_path / name, progress=False
        )
        tr.train()
        tr.close()
        runs.append(read_rows(tmp_path / name / "metrics.csv"))
    assert len(runs[0]) == 2 and "E_d" in runs[0][0] and "collision_rate" in runs[0][0]
    assert runs[0] == runs[1] == runs[2] == runs[3]
    other = Trainer(toy_config("train.iterations=2", "train.seed=8"), tmp_path / "e", progress=False)
    other.train()
    assert read_rows(tmp_path / "e" / "metrics.csv") != runs[0]  # a different seed is a different run


@pytest.mark.parametrize(
    "episodes, workers, sizes",
    [(32, 2, [16, 16]), (32, 3, [11, 11, 10]), (32, 16, [2] * 16), (7, 16, [1] * 7 + [0] * 9)],
)
def test_every_worker_gets_a_contiguous_even_share(episodes, workers, sizes):
    shares = worker_shares(episodes, workers)
    assert [len(s) for s in shares] == sizes
    assert sum(shares, []) == list(range(episodes))  # contiguous, in order, every episode once


@pytest.mark.parametrize("learner", [[], SHARED_MLP], ids=["lstm", "shared-mlp"])
def test_an_episodes_data_do_not_depend_on_the_episodes_beside_it(learner):
    from majppo.rollout import run_episodes
    from majppo.vector import ParallelVecEnv

    cfg = toy_config(*learner)
    envs = ParallelVecEnv([ToyFormationEnv(episode_len=20) for _ in range(8)])
    spec = EnvSpec.from_vector(envs)
    torch.manual_seed(0)
    bundle = ActorBundle(cfg, spec)
    specs = [EpisodeSpec(k, 100 + k) for k in range(8)]

    def run(part, width=cfg.train.inference_batch):
        return run_episodes(envs, [specs[k] for k in part], bundle, spec, inference_batch=width)

    whole = run(range(8))  # inference_batch 4: two blocks of four
    for part in ([5], [2, 3], [1, 6, 7], [0, 4]):  # alone, half a block, across blocks
        for k, ep in zip(part, run(part), strict=True):
            assert all(np.array_equal(a, b) for a, b in zip(ep.actions, whole[k].actions, strict=True))
            assert np.array_equal(ep.rewards, whole[k].rewards)
    # unpadded batches (null) are not: the test can fail
    loose = [ep.actions for ep in run(range(8), None)], [ep.actions for k in range(8) for ep in run([k], None)]
    assert any(not np.array_equal(a, b) for x, y in zip(*loose, strict=True) for a, b in zip(x, y, strict=True))


@pytest.mark.parametrize(
    "learner", [[], SHARED_MLP, [*SHARED_MLP, "ppo.value_streams=[terminal]"]], ids=["lstm", "shared-mlp", "streams"]
)
def test_resume_gives_the_same_run(tmp_path, learner):
    extra = ["train.iterations=4", "train.checkpoint_every=2", "train.eval_episodes=2", "algo.name=majppo", *learner]
    full = Trainer(toy_config(*extra), tmp_path / "full", progress=False)
    full.train()
    part = Trainer(toy_config(*extra), tmp_path / "part", progress=False)
    assert part.train(stop_after=3)["iteration"] == 3  # checkpoint at 2 (periodic) and 3 (stop)
    part.close()
    # an interruption after a row was written but before its checkpoint: fake the torn state
    (tmp_path / "part/checkpoints/last.pt").write_bytes((tmp_path / "part/checkpoints/iter_000002.pt").read_bytes())
    with open(tmp_path / "part/metrics.csv", "a") as f:
        f.write("3,999,1.0,garbage\n")
    resumed = Trainer(toy_config(*extra), tmp_path / "part", resume=True, progress=False)
    assert resumed.iteration == 2
    resumed.train()
    assert read_rows(tmp_path / "part/metrics.csv") == read_rows(tmp_path / "full/metrics.csv")
    assert read_rows(tmp_path / "part/eval.csv") == read_rows(tmp_path / "full/eval.csv")
    assert [r["iteration"] for r in read_rows(tmp_path / "full/eval.csv")] == [
        "0",
        "2",
        "4",
    ]  # initial policy, checkpoints
    assert all(torch.equal(x, y) for x, y in zip(_params(full.learner), _params(resumed.learner), strict=True))
    with pytest.raises(FileExistsError):
        Trainer(toy_config(*extra), tmp_path / "full", progress=False)


def test_a_run_keeps_the_scenario_it_was_trained_in(tmp_path):
    from jsbsim_env import FormationEnv
    from majppo.config import load_config
    from majppo.rollout import EnvFactory
    from majppo.trainer import load_run_config
    from majppo_helpers import ROOT

    scenario = tmp_path / "scenario.yaml"
    scenario.write_text((ROOT / "configs/scenario/mission.yaml").read_text())
    small = ["train.iterations=1", "train.episodes_per_iteration=2", "train.rollout=inline", "ppo.minibatch_size=50"]
    cfg = load_config(ROOT / "configs/train/mission.yaml", small + [f"env.scenario={scenario}"])
    trained_in = FormationEnv(str(scenario), **cfg.env.overrides).scenario
    run = Trainer(cfg, tmp_path / "run", progress=False)
    run.train()
    run.close()
    scenario.write_text("num_obstacles: 2\n")  # the file edited after the run
    stored = load_run_config(tmp_path / "run")
    assert isinstance(stored.env.scenario, dict)
    assert EnvFactory.from_config(stored.env)().scenario == trained_in
    Trainer(stored, tmp_path / "run", resume=True, progress=False).close()  # rewrites config.yaml
    assert load_run_config(tmp_path / "run").env.scenario == stored.env.scenario


def test_fresh_start_after_a_run_that_left_no_checkpoint(tmp_path):
    """A run that died before its first checkpoint cannot be resumed; started again in the same
    directory it starts clean (and says so) instead of appending to the dead run's rows."""
    extra = ["train.iterations=2", "train.checkpoint_every=2", "train.eval_episodes=2"]
    ref = Trainer(toy_config(*extra), tmp_path / "ref", progress=False)
    ref.train()
    ref.close()
    run = tmp_path / "run"
    dead = Trainer(toy_config(*extra), run, progress=False)
    dead.train(stop_after=1)
    dead.close()
    for f in (run / "checkpoints").iterdir():  # as if it had been killed before writing them
        f.unlink()
    assert len(read_rows(run / "metrics.csv")) == 1
    again = Trainer(toy_config(*extra), run, progress=False)
    again.train()
    again.close()
    assert read_rows(run / "metrics.csv") == read_rows(tmp_path / "ref/metrics.csv")
    assert read_rows(run / "eval.csv") == read_rows(tmp_path / "ref/eval.csv")
    assert "starting clean" in (run / "events.log").read_text()
    assert len(list((run / "tb").glob("events.out.tfevents.*"))) == 1


def _weights(cfg):
    return ActorBundle(cfg, EnvSpec.from_env(ToyFormationEnv())).get_weights()


@pytest.mark.parametrize(
    "mode, expect", [("raise", "injected failure in step"), ("exit", "died unexpectedly with exit code 3")]
)
def test_worker_failure_raises_clearly(mode, expect):
    cfg = toy_config(f"env.overrides={{fail_mode: {mode}, fail_at_step: 3}}")
    backend = ProcessBackend(cfg, 2)
    t0 = time.monotonic()
    with pytest.raises(WorkerError, match=expect):
        backend.collect(_weights(cfg), [EpisodeSpec(k, k) for k in range(4)])
    assert time.monotonic() - t0 < 300  # liveness bound (no hang), not a speed claim
    assert not backend.procs  # all workers were shut down


def test_hanging_worker_times_out():
    cfg = toy_config("env.overrides={fail_mode: hang, fail_at_step: 2}", "train.worker_timeout=2")
    backend = ProcessBackend(cfg, 1)
    t0 = time.monotonic()
    with pytest.raises(WorkerError, match="did not answer within 2 s"):
        backend.collect(_weights(cfg), [EpisodeSpec(0, 0)])
    assert time.monotonic() - t0 < 300  # liveness bound (no hang), not a speed claim


def test_worker_failure_stops_training(tmp_path):
    cfg = toy_config("env.overrides={fail_mode: exit, fail_at_step: 5}", "train.rollout=process", "train.iterations=2")
    tr = Trainer(cfg, tmp_path / "r", progress=False)
    with pytest.raises(WorkerError, match=r"rollout worker \d \(pid \d+\) died unexpectedly with exit code 3"):
        tr.train()


def test_bad_factory_fails_before_the_run(tmp_path):
    with pytest.raises(ImportError, match="no attribute 'Nope'"):
        Trainer(toy_config("env.factory=majppo.toy:Nope"), tmp_path / "r", progress=False)
    with pytest.raises(RuntimeError, match="fail_on_init"):
        Trainer(toy_config("env.overrides={fail_on_init: true}"), tmp_path / "r2", progress=False)


def test_spawn_workers_match_inline():
    cfg = toy_config("train.mp_context=spawn")
    w = _weights(cfg)
    specs = [EpisodeSpec(k, 50 + k) for k in range(5)]
    with ProcessBackend(cfg, 2, mp_context="spawn") as b:
        got = b.collect(w, specs)
    with InlineBackend(cfg) as b:
        ref = b.collect(w, specs)
    assert [e.index for e in got] == list(range(5))
    for x, y in zip(got, ref, strict=True):
        assert np.array_equal(x.rewards, y.rewards) and all(
            np.array_equal(p, q) for p, q in zip(x.actions, y.actions, strict=True)
        )


def test_keep_checkpoints(tmp_path):
    tr = Trainer(toy_config("train.iterations=4", "train.keep_checkpoints=2"), tmp_path / "r", progress=False)
    tr.train()
    names = sorted(p.name for p in (tmp_path / "r/checkpoints").iterdir())
    assert names == ["iter_000003.pt", "iter_000004.pt", "last.pt"]


def test_learns_on_toy_env(tmp_path):
    cfg = toy_config(
        "train.iterations=12",
        "train.episodes_per_iteration=16",
        "ppo.epochs=5",
        "ppo.minibatch_size=160",
        "model.lstm_hidden=64",
        "model.fc_hidden=64",
    )
    tr = Trainer(cfg, tmp_path / "r", progress=False)
    tr.train()
    ret = [float(r["return"]) for r in read_rows(tmp_path / "r/metrics.csv")]
    E_x = [float(r["E_x"]) for r in read_rows(tmp_path / "r/metrics.csv")]
    # initial policy: about -28 (agents barely move); the target line is ~4 units away
    assert np.mean(ret[-3:]) > ret[0] + 4, ret
    assert np.mean(E_x[-3:]) < 0.85 * E_x[0], E_x


def test_shared_parameters_mean_one_actor_and_one_critic_with_per_agent_values():
    cfg = toy_config("algo.name=majppo", *SHARED_MLP)
    learner, eps = _one_update(cfg)
    assert len(learner.bundle.actors) == 1 and len(learner.critics) == 1
    separate, _ = _one_update(toy_config("algo.name=majppo", "model.arch=mlp"), eps)
    assert len(separate.bundle.actors) == len(separate.critics) == 3
    # the one-hot id makes the shared critic's values differ between agents on the same observation
    x = eps[0].obs[0][:4]
    v = [
        learner.critics[0](learner.critic_input(i, x)[None], learner.critics[0].trunk.initial_state(1))[0]
        for i in range(3)
    ]
    assert not torch.allclose(v[0], v[1])


def test_target_kl_stops_the_epochs():
    _, eps = _one_update(toy_config())
    out = MultiAgentPPO(toy_config("ppo.epochs=8", "ppo.target_kl=1e-9"), EnvSpec.from_env(ToyFormationEnv())).update(
        eps
    )
    assert out["epochs"] == 1
    out = MultiAgentPPO(toy_config("ppo.epochs=8"), EnvSpec.from_env(ToyFormationEnv())).update(eps)
    assert out["epochs"] == 8


def test_robust_advantages_take_the_bulks_scale_and_bound_the_outliers():
    from majppo.algos import robust_advantages

    adv = torch.tensor([[1.0, 2.0, 3.0, 4.0, -100.0, 7.0]])
    mask = torch.tensor([[1.0, 1.0, 1.0, 1.0, 1.0, 0.0]])  # the last step is padding
    z = robust_advantages(adv, mask, clip=5.0)
    # of the 5 valid values: median 2, |deviations| 1 0 1 2 102, their median (the MAD) 1
    expected = torch.tensor([[-1.0, 0.0, 1.0, 2.0, -5.0 * 1.4826, 0.0]]) / 1.4826
    assert torch.allclose(z, expected, atol=1e-6)
    _, eps = _one_update(toy_config())
    outs = [
        MultiAgentPPO(toy_config(*sets), EnvSpec.from_env(ToyFormationEnv())).update(eps)
        for sets in ([], ["ppo.adv_clip=3.0"])
    ]
    assert outs[0]["policy_loss"] != outs[1]["policy_loss"]  # the option reaches the update


def test_lr_decay_falls_linearly_over_the_last_iterations_and_reaches_the_optimisers():
    from majppo.algos import lr_scale

    cfg = toy_config("train.iterations=10", "ppo.lr_decay=0.3")
    assert [lr_scale(cfg, it) for it in range(1, 11)] == pytest.approx([1] * 7 + [0.75, 0.5, 0.25])
    assert {lr_scale(toy_config("train.iterations=10"), it) for it in range(1, 11)} == {1.0}
    _, eps = _one_update(cfg)
    learner = MultiAgentPPO(cfg, EnvSpec.from_env(ToyFormationEnv()))
    before = [p.detach().clone() for p in learner.bundle.actors.parameters()]
    learner.set_lr_scale(0.0)  # a rate of zero: Adam's step moves nothing
    learner.update(eps)
    assert all(torch.equal(a, b) for a, b in zip(before, learner.bundle.actors.parameters(), strict=True))
    learner.set_lr_scale(0.5)
    assert {g["lr"] for o in learner.actor_opts + learner.critic_opts for g in o.param_groups} == {cfg.ppo.lr * 0.5}


def test_feed_forward_actor_step_equals_its_sequence_pass():
    from majppo.networks import Actor

    torch.manual_seed(0)
    actor = Actor(5, np.array([-1.0, 0.0]), np.array([1.0, 1.0]), fc_hidden=16, arch="mlp", out_gain=1.0)
    x = torch.randn(3, 7, 5)
    seq, _ = actor(x, actor.trunk.initial_state(3))
    steps = torch.stack([actor.step(x[:, t], actor.trunk.initial_state(3))[0] for t in range(7)], 1)
    torch.testing.assert_close(seq, steps)
    assert actor.trunk.initial_state(3)[0].shape == (3, 0)


@pytest.mark.parametrize(
    "extra",
    [
        ["algo.name=mappo"],
        ["algo.name=mappo", "algo.share_params=true"],
        ["algo.name=maippo", *SHARED_MLP],
        ["algo.name=mappo", *SHARED_MLP],
        ["algo.name=majppo", "model.arch=mlp", "model.learn_std=true"],
        ["algo.name=maippo", "model.learn_std=true"],
        ["algo.name=majppo", "algo.joint_mode=ema", "env.overrides={n_agents: 2}"],
        ["algo.name=mappo", "ppo.value_streams=[terminal, formation]"],
        ["algo.name=maippo", "ppo.value_streams=[terminal]"],
    ],
)
def test_algorithms_run(tmp_path, extra):
    tr = Trainer(toy_config("train.iterations=2", *extra), tmp_path / "r", progress=False)
    out = tr.train()
    row = out["last_row"]
    assert out["iteration"] == 2 and np.isfinite(row["policy_loss"]) and np.isfinite(row["value_loss"])
    assert row["approx_kl"] > 0


STREAMS = ["ppo.value_streams=[terminal]"]


def test_value_streams_learn_each_reward_share_with_its_own_head():
    # close starts: some episodes end in a collision (terminal cost), others run to the time limit
    cfg = toy_config(
        "algo.name=majppo", *SHARED_MLP, *STREAMS, "ppo.lam=1.0", "env.overrides={init_spacing: 0.4, min_sep: 0.3}"
    )
    learner, eps = _one_update(cfg)
    assert learner.critics[0].v_out.out_features == 2  # the rest of the reward, then the terminal cost
    assert learner.value_norms[0].mean.shape == (2,)
    ended = [ep for ep in eps if ep.terminated.any()]
    assert ended and len(ended) < len(eps)
    for ep in eps:  # the recorded component: the terminal cost, on a collision's step only
        assert ep.reward_parts.shape == (ep.length, 3, 1)
        assert (ep.reward_parts[:-1] == 0).all() and (ep.reward_parts[-1, :, 0] < 0).all() == ep.terminated.all()
    fresh = MultiAgentPPO(cfg, EnvSpec.from_env(ToyFormationEnv(init_spacing=0.4, min_sep=0.3)))
    from majppo.buffer import pad_episodes

    d = fresh.prepare(pad_episodes(eps, cfg.ppo.chunk_len))
    # GAE is linear in the rewards and the values: the heads' returns add up to the whole return
    assert torch.allclose(d["head_ret"].sum(-1), d["ret"], atol=1e-9)
    gamma = cfg.ppo.gamma
    for e, ep in enumerate(ended):  # with lambda 1 a terminated episode's targets are its discounted sums
        e = eps.index(ep)
        for h, r in enumerate([ep.rewards - ep.reward_parts[..., 0], ep.reward_parts[..., 0]]):
            disc = np.zeros_like(r, dtype=np.float64)
            acc = np.zeros(r.shape[1])
            for t in reversed(range(ep.length)):
                acc = r[t] + gamma * acc
                disc[t] = acc
            got = d["head_ret"][:, e, : ep.length, h].numpy().T
            assert np.allclose(got, disc, atol=1e-5)
    other, _ = _one_update(toy_config("algo.name=majppo", *SHARED_MLP, "ppo.lam=1.0"), eps)
    assert not torch.equal(other.critics[0].fc1.weight, learner.critics[0].fc1.weight)  # the option reaches the critic


def test_a_value_stream_the_env_does_not_report_is_named():
    cfg = toy_config("ppo.value_streams=[terminal, drag]")
    with pytest.raises(KeyError, match="have no 'drag' \\(it has: target, formation, terminal\\)"):
        _one_update(cfg)
