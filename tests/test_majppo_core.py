"""Hand-computed checks of GAE, the PPO loss, the joint value, and the recurrent networks."""

import numpy as np
import pytest
import torch

from majppo.algos import MultiAgentPPO, joint_values, ppo_policy_loss, value_loss
from majppo.buffer import compute_gae, pad_episodes
from majppo.networks import Actor, Critic, chunked_forward
from majppo.policy import EnvSpec
from majppo.rollout import EnvFactory, EpisodeSpec, InlineBackend
from majppo_helpers import toy_config


def test_gae_truncation_vs_termination_by_hand():
    gamma, lam = 0.9, 0.5
    r = torch.tensor([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 2.0, 9.0]], dtype=torch.float64)
    v = torch.tensor([[0.5, 1.0, 1.5], [0.5, 1.0, 1.5], [0.5, 1.0, 7.0]], dtype=torch.float64)
    boot = torch.tensor([2.0, 2.0, 4.0], dtype=torch.float64)
    term = torch.tensor([False, True, False])
    lengths = torch.tensor([3, 3, 2])
    adv, ret = compute_gae(r, v, boot, term, lengths, gamma, lam)
    # truncated: last delta bootstraps V(final obs) = 2: 3 + .9*2 - 1.5 = 3.3, then 2.35 + .45*3.3, ...
    expected = torch.tensor(
        [
            [3.12575, 3.835, 3.3],
            [2.76125, 3.025, 1.5],  # terminated: 3 - 1.5, no bootstrap
            [3.47, 4.6, 0.0],
        ],
        dtype=torch.float64,
    )  # length 2, bootstrap 4, padding 0
    assert torch.allclose(adv, expected, atol=1e-12)
    assert torch.allclose(ret, (expected + v) * torch.tensor([[1, 1, 1], [1, 1, 1], [1, 1, 0]]), atol=1e-12)


def test_gae_over_leading_dims_gives_each_sequence_its_own_numbers_bit_for_bit():
    g = torch.Generator().manual_seed(0)
    n, H, E, T = 3, 2, 5, 12
    r, v = (torch.randn(n, H, E, T, generator=g, dtype=torch.float64) for _ in range(2))
    boot = torch.randn(n, H, E, generator=g, dtype=torch.float64)
    term = torch.rand(n, H, E, generator=g) < 0.5
    lengths = torch.tensor([12, 7, 1, 10, 12])
    adv, ret = compute_gae(r, v, boot, term, lengths, 0.99, 0.95)
    for i in range(n):
        for h in range(H):
            a1, r1 = compute_gae(r[i, h], v[i, h], boot[i, h], term[i, h], lengths, 0.99, 0.95)
            assert torch.equal(adv[i, h], a1) and torch.equal(ret[i, h], r1)


def test_termination_is_per_agent_in_the_batch_and_in_gae():
    from majppo.rollout import Episode

    def episode(terminated):
        T = 3
        return Episode(
            0,
            0,
            [np.zeros((T, 2), np.float32)] * 2,
            [np.zeros((T, 1), np.float32)] * 2,
            np.ones((T, 2), np.float32),
            [np.zeros(2, np.float32)] * 2,
            None,
            np.array(terminated),
            {},
        )

    batch = pad_episodes([episode([True, False]), episode([False, False])], chunk_len=3)
    assert batch.terminated.tolist() == [[True, False], [False, False]]
    values, boot, L = torch.zeros(2, 3, dtype=torch.float64), torch.full((2,), 10.0, dtype=torch.float64), batch.lengths
    adv = [
        compute_gae(batch.rewards[..., i].double(), values, boot, batch.terminated[:, i], L, 1.0, 1.0)[0]
        for i in (0, 1)
    ]
    assert adv[0][0, 0] == 3.0 and adv[1][0, 0] == 13.0  # agent 0 terminated, agent 1 bootstraps its value


def test_ppo_clipped_loss_by_hand():
    old = torch.zeros(3)
    logp = torch.log(torch.tensor([1.5, 0.5, 1.1]))
    adv = torch.tensor([1.0, 1.0, -2.0])
    loss, kl, clip_frac = ppo_policy_loss(logp, old, adv, 0.2, torch.ones(3))
    # min(1.5*1, 1.2*1) = 1.2 ; min(0.5, 0.8) = 0.5 ; min(1.1*-2, 1.1*-2) = -2.2
    assert loss.item() == pytest.approx(-(1.2 + 0.5 - 2.2) / 3)
    assert clip_frac.item() == pytest.approx(2 / 3)
    r = torch.tensor([1.5, 0.5, 1.1])
    assert kl.item() == pytest.approx(((r - 1) - r.log()).mean().item())
    loss_m, _, _ = ppo_policy_loss(logp, old, adv, 0.2, torch.tensor([1.0, 1.0, 0.0]))
    assert loss_m.item() == pytest.approx(-(1.2 + 0.5) / 2)
    assert value_loss(torch.tensor([1.0, 3.0]), torch.tensor([0.0, 0.0]), torch.tensor([1.0, 0.0])).item() == 0.5


def test_joint_value_both_modes_by_hand():
    V = torch.tensor([1.0, 2.0, 4.0], dtype=torch.float64)
    mean = joint_values(V, 0.8, "mean")
    assert torch.allclose(
        mean, torch.tensor([0.8 * 1 + 0.2 * 3, 0.8 * 2 + 0.2 * 2.5, 0.8 * 4 + 0.2 * 1.5], dtype=torch.float64)
    )
    ema = joint_values(V, 0.8, "ema")
    # agent 0: J = V1 = 2; J = .8*4 + .2*2 = 3.6; .8*1 + .2*3.6 = 1.52
    # agent 1: 1 -> 3.4 -> 2.28; agent 2: 1 -> 1.8 -> 3.56
    assert torch.allclose(ema, torch.tensor([1.52, 2.28, 3.56], dtype=torch.float64))
    # two agents: both modes are xi V^i + (1 - xi) V^j ; xi = 1 is the identity, bit for bit
    V2 = torch.tensor([[1.0, 5.0], [3.0, -1.0]])
    for mode in ("mean", "ema"):
        assert torch.allclose(joint_values(V2, 0.9, mode), torch.tensor([[1.2, 4.4], [2.8, -0.4]]))
        W = torch.randn(3, 4, 6)
        assert torch.equal(joint_values(W, 1.0, mode), W)


def test_chunked_lstm_equals_unchunked():
    torch.manual_seed(0)
    actor = Actor(5, np.array([-0.5, 0.0]), np.array([0.5, 1.0]), 16, 16)
    critic = Critic(5, 16, 16)
    x = torch.randn(4, 23, 5)
    for net in (actor, critic):
        full, _ = net(x, net.trunk.initial_state(4))
        for L in (1, 7, 10, 23):
            out, (h0, c0) = chunked_forward(net, x, L)
            assert torch.allclose(out, full, atol=1e-6)
            # what training does: restart each chunk from its stored state
            for k, s in enumerate(range(0, 23, L)):
                part, _ = net(x[:, s : s + L], (h0[:, k], c0[:, k]))
                assert torch.allclose(part, full[:, s : s + L], atol=1e-6)


def test_action_mean_respects_box_bounds():
    actor = Actor(3, np.array([-0.5, -0.5, 0.0]), np.array([0.5, 0.5, 1.0]), 8, 8, out_gain=1.0)
    big = torch.tensor([[[-50.0, 50.0, 0.0]]])
    m = actor.squash(big)
    assert torch.allclose(m, torch.tensor([[[-0.5, 0.5, 0.5]]]))  # throttle: 0.5 + 0.5 tanh(0) = sigmoid(0)
    assert torch.allclose(
        actor.squash(torch.tensor([0.0, 0.0, 1.0])), torch.tensor([0.0, 0.0, torch.sigmoid(torch.tensor(2.0)).item()])
    )
    assert torch.allclose(actor.std, torch.full((3,), 0.05**0.5))


def _toy_batch(cfg, n_eps=4):
    env = EnvFactory.from_config(cfg.env)()
    spec = EnvSpec.from_env(env)
    learner = MultiAgentPPO(cfg, spec)
    with InlineBackend(cfg, record_state=learner.centralised) as b:
        eps = b.collect(learner.bundle.get_weights(), [EpisodeSpec(k, 100 + k) for k in range(n_eps)])
    return learner, eps


@pytest.mark.parametrize("mode", ["mean", "ema"])
def test_majppo_advantage_uses_joint_value_and_own_targets(mode):
    cfg = toy_config(
        "algo.name=majppo",
        "algo.xi=0.7",
        f"algo.joint_mode={mode}",
        "ppo.value_norm=false",
        "env.overrides={episode_len: 13}",
    )
    learner, eps = _toy_batch(cfg)
    batch = pad_episodes(eps, cfg.ppo.chunk_len)
    d = learner.prepare(batch)
    V, T, n = d["V"], batch.T, 3
    # the bootstrap value is the critic's value of the final observation, hidden state carried through
    for i in range(n):
        x = learner.critic_input(i, batch.obs_ext[i][:1, :14])
        with torch.no_grad():
            v, _ = learner.critics[i](x, learner.critics[i].trunk.initial_state(1))
        assert torch.allclose(V[i, 0, :14].float(), v[0, :, 0], atol=1e-6)
        assert torch.allclose(batch.obs_ext[i][0, 13], torch.from_numpy(eps[0].final_obs[i]))
    Vj = joint_values(V, 0.7, mode)
    rew = batch.rewards.double().permute(2, 0, 1)
    L = batch.lengths
    for i in range(n):
        adv_j, _ = compute_gae(rew[i], Vj[i, :, :T], Vj[i, torch.arange(4), L], batch.terminated[:, i], L, 0.995, 0.95)
        _, ret_own = compute_gae(rew[i], V[i, :, :T], V[i, torch.arange(4), L], batch.terminated[:, i], L, 0.995, 0.95)
        assert torch.allclose(d["adv"][i], adv_j.float(), atol=1e-5)
        assert torch.allclose(d["targets"][i][..., 0], ret_own.float(), atol=1e-5)  # own regression target
        assert not torch.allclose(
            adv_j, compute_gae(rew[i], V[i, :, :T], V[i, torch.arange(4), L], batch.terminated[:, i], L, 0.995, 0.95)[0]
        )


def test_fast_rollout_cell_matches_lstm():
    torch.manual_seed(1)
    actor = Actor(6, np.array([-0.5, 0.0]), np.array([0.5, 1.0]), 16, 16, out_gain=1.0)
    x = torch.randn(3, 9, 6)
    full, _ = actor(x, actor.trunk.initial_state(3))
    hc = actor.trunk.initial_state(3)
    for t in range(9):
        m, hc = actor.step(x[:, t], hc)
        assert torch.allclose(m, full[:, t], atol=1e-6)


def test_the_env_pool_flies_a_short_request_in_a_vector_env_of_its_size():
    # waves of train.num_envs episodes in whole inference blocks; a shorter request (an evaluation)
    # in a vector env of its own size, so no sub-episode flies for nobody; the episodes are the same
    cfg = toy_config("train.num_envs=8", "train.inference_batch=4")
    learner, _ = _toy_batch(cfg, n_eps=1)
    w = learner.bundle.get_weights()
    with InlineBackend(cfg) as b:
        short = b.collect(w, [EpisodeSpec(k, 100 + k) for k in range(3)], deterministic=True)
        assert sorted(b.pool.venvs) == [3]
        long = b.collect(w, [EpisodeSpec(k, 100 + k) for k in range(20)], deterministic=True)
        assert sorted(b.pool.venvs) == [3, 4, 8]  # waves of 8, 8 and 4
    assert [e.seed for e in long] == list(range(100, 120))
    for a, c in zip(short, long[:3], strict=True):
        np.testing.assert_array_equal(np.stack(a.rewards), np.stack(c.rewards))
    with InlineBackend(toy_config("train.num_envs=8", "train.inference_batch=null")) as b:
        b.collect(w, [EpisodeSpec(k, 100 + k) for k in range(20)])
        assert sorted(b.pool.venvs) == [4, 8]  # train.num_envs holds without inference blocks too
