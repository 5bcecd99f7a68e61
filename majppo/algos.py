"""MAIPPO, MAJPPO and MAPPO: one PPO learner, three ways of producing the values in GAE.

- maippo: agent i has its own actor and critic V^i(O^i); GAE of agent i uses V^i and r^i.
- majppo: GAE of agent i uses the joint value V_joint^i (``joint_values``, eqs. 8-9); each critic
  still regresses its own return target (computed with its own V^i). xi = 1 is MAIPPO exactly.
- mappo : one centralised critic on env.state() with one value head per agent (per-agent rewards
  are allowed).
``algo.share_params``: one actor for all agents (and, for maippo/majppo, one critic), the agent's
one-hot id appended to its observation; the values V^i stay per agent, so the joint value is unchanged.
``ppo.value_streams``: each critic has one head for the rest of the reward and one per named
component, each regressing its own return with its own normalisation; V^i is their sum, so GAE (and
the joint value) see one value as before.

Update schedule (per iteration): old log-probs, values and the LSTM states at every chunk start are
recomputed in one pass with the pre-update networks; then ``ppo.epochs`` passes over the chunks in
random minibatches, every actor and critic with its own Adam optimiser; with ``ppo.target_kl`` the
epochs stop after the first one whose mean approx-KL exceeds it. The learning rates follow
``lr_scale``: constant, then with ``ppo.lr_decay`` falling linearly over the last iterations (a
stable-then-decay schedule: a run trained longer with a decay is its constant-rate run continued).
"""

from __future__ import annotations

import numpy as np
import torch

from .buffer import PaddedBatch, compute_gae, masked_mean, pad_episodes, to_chunks
from .config import Config
from .networks import Critic, chunked_forward
from .normalize import Identity, RunningMeanStd
from .policy import ActorBundle, EnvSpec, make_normalizer

# ----------------------------------------------------------------------------- joint value


def joint_values(V: torch.Tensor, xi: float, mode: str = "mean") -> torch.Tensor:
    """Joint state values of MAJPPO. V: (N, ...) per-agent values at the same time steps.

    mode "mean": V_joint^i = xi V^i + (1 - xi) mean_{j != i} V^j.
    mode "ema" : the recursion V_joint <- xi V + (1 - xi) V_joint folded over the agents in a fixed
                 order that ends with agent i: start from the first other agent (ascending index),
                 fold in the remaining other agents in ascending order, fold in V^i last.
                 E.g. N = 3, i = 0: J = V^1; J = xi V^2 + (1 - xi) J; V_joint^0 = xi V^0 + (1 - xi) J.
    Both give xi V^i + (1 - xi) V^j for two agents, and exactly V^i for xi = 1 or N = 1.
    """
    N = V.shape[0]
    if N == 1:
        return V.clone()
    if mode == "mean":
        others = (V.sum(0, keepdim=True) - V) / (N - 1)
        return xi * V + (1 - xi) * others
    if mode == "ema":
        out = []
        for i in range(N):
            others = [j for j in range(N) if j != i]
            J = V[others[0]]
            for j in others[1:]:
                J = xi * V[j] + (1 - xi) * J
            out.append(xi * V[i] + (1 - xi) * J)
        return torch.stack(out)
    raise ValueError(f"unknown joint_mode {mode!r}")


# ----------------------------------------------------------------------------- losses


def ppo_policy_loss(logp: torch.Tensor, old_logp: torch.Tensor, adv: torch.Tensor, clip: float, mask: torch.Tensor):
    """Clipped surrogate (eq. 1), negated for minimisation; also approx-KL and clip fraction."""
    log_ratio = logp - old_logp
    ratio = log_ratio.exp()
    surrogate = torch.min(ratio * adv, ratio.clamp(1 - clip, 1 + clip) * adv)
    loss = -masked_mean(surrogate, mask)
    with torch.no_grad():
        approx_kl = masked_mean((ratio - 1) - log_ratio, mask)  # unbiased low-variance estimator
        clip_frac = masked_mean(((ratio - 1).abs() > clip).float(), mask)
    return loss, approx_kl, clip_frac


def value_loss(v: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """0.5 * squared error against the (normalised) return target (eq. 2 with GAE-lambda targets)."""
    return masked_mean(0.5 * (v - target) ** 2, mask)


def normalize_advantages(adv: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    mean = masked_mean(adv, mask)
    std = masked_mean((adv - mean) ** 2, mask).sqrt()
    return (adv - mean) / (std + 1e-8) * mask


def robust_advantages(adv: torch.Tensor, mask: torch.Tensor, clip: float) -> torch.Tensor:
    """Advantages centred on their median, over 1.4826 x their median absolute deviation (the std of
    the bulk, were it normal) and clipped at +-clip: a scale that the rare, very large advantages of
    the episodes that lose a UAV do not set, and a bound on their weight in the gradient."""
    valid = adv[mask.bool()]
    median = valid.median()
    scale = 1.4826 * (valid - median).abs().median()
    return ((adv - median) / (scale + 1e-8)).clamp(-clip, clip) * mask


# ----------------------------------------------------------------------------- learning-rate schedule


def lr_scale(cfg: Config, iteration: int) -> float:
    """The factor on ppo.lr (and critic_lr) in ``iteration`` (1-based) of N = train.iterations: 1, and
    in the last D = round(ppo.lr_decay x N) the line from 1 at iteration N - D to 0 at N + 1."""
    N = cfg.train.iterations
    D = round(cfg.ppo.lr_decay * N)
    return 1.0 if iteration <= N - D else (N + 1 - iteration) / (D + 1)


# ----------------------------------------------------------------------------- learner


class MultiAgentPPO:
    def __init__(self, cfg: Config, spec: EnvSpec):
        self.cfg, self.spec = cfg, spec
        m, p, n = cfg.model, cfg.ppo, spec.n_agents
        self.centralised = cfg.algo.name == "mappo"
        if self.centralised and spec.state_dim is None:
            raise ValueError("algo.name=mappo needs an env with state() and state_space")
        self.bundle = ActorBundle(cfg, spec)
        H = self.heads = 1 + len(p.value_streams)  # the rest of the reward, then each stream
        if self.centralised:
            self.critics = [Critic(spec.state_dim, m.lstm_hidden, m.fc_hidden, n_out=n * H, arch=m.arch)]
            self.critic_norm = make_normalizer(m.obs_norm, spec.state_dim)
        elif self.bundle.share:
            d = spec.obs_dims[0] + self.bundle.id_dim
            self.critics = [Critic(d, m.lstm_hidden, m.fc_hidden, n_out=H, arch=m.arch)]
        else:
            self.critics = [Critic(d, m.lstm_hidden, m.fc_hidden, n_out=H, arch=m.arch) for d in spec.obs_dims]
        # value normalisation: one running mean/var of the return targets per agent (and head)
        self.value_norms = [RunningMeanStd(() if H == 1 else (H,)) if p.value_norm else Identity() for _ in range(n)]
        # L2 regularisation as Adam's coupled weight_decay: grad += l2 * w, i.e. (l2/2)|w|^2 in the loss
        self.actor_opts = [
            torch.optim.Adam(a.parameters(), lr=p.lr, weight_decay=p.l2, eps=1e-5) for a in self.bundle.actors
        ]
        self.critic_opts = [
            torch.optim.Adam(c.parameters(), lr=p.critic_lr or p.lr, weight_decay=p.l2, eps=1e-5) for c in self.critics
        ]
        self.gen = torch.Generator().manual_seed(cfg.train.seed)  # minibatch shuffling

    # -- helpers
    def critic_input(self, i: int, x: torch.Tensor) -> torch.Tensor:
        if self.centralised:
            return self.critic_norm.normalize(x, self.cfg.model.obs_clip)
        return self.bundle.actor_input(i, x)  # the critic of agent i sees what its actor sees

    def critic_of(self, i: int):
        return self.critics[0 if self.centralised or self.bundle.share else i]

    def modules(self) -> dict:
        return {"actors": self.bundle.actors, "critics": torch.nn.ModuleList(self.critics)}

    def state_dict(self) -> dict:
        return {
            "actors": self.bundle.actors.state_dict(),
            "critics": torch.nn.ModuleList(self.critics).state_dict(),
            "actor_opts": [o.state_dict() for o in self.actor_opts],
            "critic_opts": [o.state_dict() for o in self.critic_opts],
            "obs_norms": [nm.state_dict() for nm in self.bundle.obs_norms],
            "critic_norm": self.critic_norm.state_dict() if self.centralised else None,
            "value_norms": [vn.state_dict() for vn in self.value_norms],
            "gen": self.gen.get_state(),
        }

    def load_state_dict(self, d: dict) -> None:
        self.bundle.actors.load_state_dict(d["actors"])
        torch.nn.ModuleList(self.critics).load_state_dict(d["critics"])
        for o, s in zip(self.actor_opts, d["actor_opts"], strict=True):
            o.load_state_dict(s)
        for o, s in zip(self.critic_opts, d["critic_opts"], strict=True):
            o.load_state_dict(s)
        for nm, s in zip(self.bundle.obs_norms, d["obs_norms"], strict=True):
            nm.load_state_dict(s)
        if self.centralised:
            self.critic_norm.load_state_dict(d["critic_norm"])
        for vn, s in zip(self.value_norms, d["value_norms"], strict=True):
            vn.load_state_dict(s)
        self.gen.set_state(d["gen"])

    # -- the iteration's batch: values, advantages, targets, chunk-start states
    @torch.no_grad()
    def prepare(self, batch: PaddedBatch) -> dict:
        cfg, p, n, L = self.cfg, self.cfg.ppo, self.spec.n_agents, self.cfg.ppo.chunk_len
        E, T, nC = batch.mask.shape[0], batch.T, batch.T // L
        lengths = batch.lengths
        # old policy: log-probs of the taken (unclipped) actions and actor states at chunk starts
        actor_in = [self.bundle.actor_input(i, batch.obs[i]) for i in range(n)]
        old_logp, actor_h0 = [], []
        for i, (mean, hc) in enumerate(self._forward_agents(self.bundle.actor_of, actor_in)):
            old_logp.append(self.bundle.actor_of(i).distribution(mean).log_prob(batch.actions[i]).sum(-1))
            actor_h0.append(hc)
        # values of every step and of the final observation (index length), de-normalised, per head
        H = self.heads
        Vh = torch.zeros(n, E, T + 1, H, dtype=torch.float64)
        if self.centralised:
            s = self.critic_input(0, batch.states_ext)
            v, hc = chunked_forward(self.critics[0], s, L)
            critic_in, critic_h0 = [s], [(hc[0][:, :nC], hc[1][:, :nC])]
            v = v.unflatten(-1, (n, H))
            for i in range(n):
                Vh[i] = self.value_norms[i].denormalize(v[..., i, :].double())
        else:
            critic_in, critic_h0 = [self.critic_input(i, batch.obs_ext[i]) for i in range(n)], []
            for i, (v, hc) in enumerate(self._forward_agents(self.critic_of, critic_in)):
                Vh[i] = self.value_norms[i].denormalize(v.double())
                critic_h0.append((hc[0][:, :nC], hc[1][:, :nC]))
        V = Vh.sum(-1)
        bootstrap = V.gather(2, lengths.view(1, E, 1).expand(n, E, 1)).squeeze(-1)  # (n, E)
        values = V[:, :, :T]
        rewards = batch.rewards.double().permute(2, 0, 1)  # (n, E, T)
        terminated = batch.terminated.T  # (n, E)
        # own GAE: the regression target of each critic; the advantage for maippo/mappo
        adv, ret = compute_gae(rewards, values, bootstrap, terminated, lengths, p.gamma, p.lam)
        if cfg.algo.name == "majppo":
            # MAJPPO: the joint value replaces V^i in GAE (for the actors only)
            Vj = joint_values(V, cfg.algo.xi, cfg.algo.joint_mode)
            bj, vj = Vj.gather(2, lengths.view(1, E, 1).expand(n, E, 1)).squeeze(-1), Vj[:, :, :T]
            adv = compute_gae(rewards, vj, bj, terminated, lengths, p.gamma, p.lam)[0]
        mask = batch.mask
        head_ret = self._head_returns(batch, rewards, Vh, ret)  # (n, E, T, H)
        # value normalisation: update the running stats with this batch's targets, then normalise
        targets = []
        for i in range(n):
            self.value_norms[i].update(head_ret[i][mask.bool()].numpy())
            targets.append(self.value_norms[i].normalize(head_ret[i]).float())
        return dict(
            actor_in=actor_in,
            old_logp=old_logp,
            actor_h0=actor_h0,
            adv=adv.float(),
            critic_in=critic_in,
            critic_h0=critic_h0,
            targets=targets,
            mask=mask,
            V=V,
            ret=ret,
            Vh=Vh,
            head_ret=head_ret,
        )

    def _forward_agents(self, net_of, xs: list[torch.Tensor]) -> list:
        """``chunked_forward`` of every agent's input (E, T, D) through ``net_of(i)``: a shared
        network takes all agents in one pass (a matmul's rows are computed apart: the numbers of a
        pass per agent, which keeps earlier runs resuming to the same bits), so its per-call cost
        does not grow with the team."""
        L = self.cfg.ppo.chunk_len
        if not self.bundle.share:
            return [chunked_forward(net_of(i), x, L) for i, x in enumerate(xs)]
        out, (h, c) = chunked_forward(net_of(0), torch.cat(xs), L)
        E = xs[0].shape[0]
        return list(zip(out.split(E), zip(h.split(E), c.split(E), strict=True), strict=True))

    def _head_returns(self, batch: PaddedBatch, rewards: torch.Tensor, Vh: torch.Tensor, ret: torch.Tensor):
        """(n, E, T, H) the return target of every value head: with one head the GAE return of the
        whole reward; else, per head, the GAE return of its share of the reward (the rest, then each
        of ppo.value_streams) computed with its own values."""
        if self.heads == 1:
            return ret.unsqueeze(-1)
        if batch.reward_parts is None:
            raise ValueError("ppo.value_streams: the episodes carry no reward components (Episode.reward_parts)")
        p, (n, E, T1, H), lengths = self.cfg.ppo, Vh.shape, batch.lengths
        parts = batch.reward_parts.double().permute(2, 0, 1, 3)  # (n, E, T, K)
        r = torch.cat([(rewards - parts.sum(-1)).unsqueeze(-1), parts], -1)
        boot = Vh.gather(2, lengths.view(1, E, 1, 1).expand(n, E, 1, H)).squeeze(2)  # (n, E, H)
        # the heads as a leading dim of GAE: (n, H, E, T)
        ret = compute_gae(
            r.permute(0, 3, 1, 2),
            Vh[:, :, : T1 - 1].permute(0, 3, 1, 2),
            boot.permute(0, 2, 1),
            batch.terminated.T[:, None].expand(n, H, E),
            lengths,
            p.gamma,
            p.lam,
        )[1]
        return ret.permute(0, 2, 3, 1)

    def _units(self, batch: PaddedBatch, d: dict):
        """Chunked datasets, one per network: ("actor", k, tensors) and ("critic", k, tensors)."""
        n, L, p = self.spec.n_agents, self.cfg.ppo.chunk_len, self.cfg.ppo

        def ch(x):
            return to_chunks(x, L)

        mask = ch(d["mask"])

        def actor_tensors(i):
            adv = d["adv"][i]
            return dict(
                x=ch(d["actor_in"][i]),
                act=ch(batch.actions[i]),
                old_logp=ch(d["old_logp"][i]),
                adv=ch(adv),
                mask=mask,
                h=d["actor_h0"][i][0].flatten(0, 1),
                c=d["actor_h0"][i][1].flatten(0, 1),
            )

        units = []
        actor_sets = [actor_tensors(i) for i in range(n)]
        if self.bundle.share:  # one dataset over all agents for the shared actor
            actor_sets = [{k: torch.cat([s[k] for s in actor_sets]) for k in actor_sets[0]}]
        for k, s in enumerate(actor_sets):
            if p.adv_norm and p.adv_clip is not None:
                s["adv"] = robust_advantages(s["adv"], s["mask"], p.adv_clip)
            elif p.adv_norm:
                s["adv"] = normalize_advantages(s["adv"], s["mask"])
            units.append(("actor", k, s))
        if self.centralised:
            h, c = d["critic_h0"][0]
            units.append(
                (
                    "critic",
                    0,
                    dict(
                        x=ch(d["critic_in"][0][:, :-1]),
                        target=ch(torch.cat(d["targets"], -1)),  # agent-major, as the heads
                        mask=mask,
                        h=h.flatten(0, 1),
                        c=c.flatten(0, 1),
                    ),
                )
            )
        else:
            critic_sets = []
            for i in range(n):
                h, c = d["critic_h0"][i]
                critic_sets.append(
                    dict(
                        x=ch(d["critic_in"][i][:, :-1]),
                        target=ch(d["targets"][i]),
                        mask=mask,
                        h=h.flatten(0, 1),
                        c=c.flatten(0, 1),
                    )
                )
            if self.bundle.share:  # one dataset over all agents for the shared critic
                critic_sets = [{k: torch.cat([s[k] for s in critic_sets]) for k in critic_sets[0]}]
            units += [("critic", k, s) for k, s in enumerate(critic_sets)]
        # drop chunks that are all padding (episodes shorter than the longest one)
        for _, _, s in units:
            keep = s["mask"].sum(1) > 0
            for key in s:
                s[key] = s[key][keep]
        return units

    def set_lr_scale(self, scale: float) -> None:
        p = self.cfg.ppo
        for opts, lr in ((self.actor_opts, p.lr), (self.critic_opts, p.critic_lr or p.lr)):
            for o in opts:
                for g in o.param_groups:
                    g["lr"] = lr * scale

    def update(self, episodes) -> dict:
        p, L = self.cfg.ppo, self.cfg.ppo.chunk_len
        batch = pad_episodes(episodes, L)
        d = self.prepare(batch)
        units = self._units(batch, d)
        mb_chunks = max(1, round(p.minibatch_size / L))
        stats = {k: [] for k in ("policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac")}
        epochs = 0
        for _ in range(p.epochs):
            epochs += 1
            first_kl = len(stats["approx_kl"])
            for kind, k, s in units:
                C = s["mask"].shape[0]
                perm = torch.randperm(C, generator=self.gen)
                for start in range(0, C, mb_chunks):
                    idx = perm[start : start + mb_chunks]
                    mb = {key: v[idx] for key, v in s.items()}
                    if kind == "actor":
                        self._actor_step(k, mb, stats)
                    else:
                        self._critic_step(k, mb, stats)
            if p.target_kl is not None and np.mean(stats["approx_kl"][first_kl:]) > p.target_kl:
                break
        # observation normalisers learn from this batch after the update (rollouts used the old stats,
        # and the old log-probs above had to match them)
        valid = batch.mask.bool()
        if self.bundle.share:
            self.bundle.obs_norms[0].update(torch.cat([o[valid] for o in batch.obs]).numpy())
        else:
            for i, o in enumerate(batch.obs):
                self.bundle.obs_norms[i].update(o[valid].numpy())
        if self.centralised:
            self.critic_norm.update(batch.states_ext[:, :-1][valid].numpy())
        out = {k: float(np.mean(v)) if v else float("nan") for k, v in stats.items()}
        out["epochs"] = epochs
        out["action_std"] = float(np.mean([a.std.mean().item() for a in self.bundle.actors]))
        out["explained_variance"] = self._explained_variance(d["V"][:, :, : batch.T], d["ret"], batch.mask)
        if self.heads > 1:  # each head's own: the rest of the reward, then each stream
            for h, name in enumerate(["rest", *self.cfg.ppo.value_streams]):
                out[f"explained_variance_{name}"] = self._explained_variance(
                    d["Vh"][:, :, : batch.T, h], d["head_ret"][..., h], batch.mask
                )
        return out

    def _actor_step(self, k: int, mb: dict, stats: dict) -> None:
        p = self.cfg.ppo
        actor = self.bundle.actors[k]
        mean, _ = actor(mb["x"], (mb["h"], mb["c"]))  # recurrent pass from the stored chunk-start state
        dist = actor.distribution(mean)
        logp = dist.log_prob(mb["act"]).sum(-1)
        pg_loss, approx_kl, clip_frac = ppo_policy_loss(logp, mb["old_logp"], mb["adv"], p.clip, mb["mask"])
        entropy = masked_mean(dist.entropy().sum(-1), mb["mask"])  # constant if the std is fixed
        loss = pg_loss - p.entropy_coef * entropy  # entropy bonus (eq. 4)
        opt = self.actor_opts[k]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(actor.parameters(), p.max_grad_norm)  # gradient clipping
        opt.step()
        stats["policy_loss"].append(pg_loss.item())
        stats["entropy"].append(entropy.item())
        stats["approx_kl"].append(approx_kl.item())
        stats["clip_frac"].append(clip_frac.item())

    def _critic_step(self, k: int, mb: dict, stats: dict) -> None:
        p = self.cfg.ppo
        critic = self.critics[k]
        v, _ = critic(mb["x"], (mb["h"], mb["c"]))
        loss = value_loss(v, mb["target"], mb["mask"].unsqueeze(-1).expand_as(v))
        opt = self.critic_opts[k]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(critic.parameters(), p.max_grad_norm)
        opt.step()
        stats["value_loss"].append(loss.item())

    @staticmethod
    def _explained_variance(values: torch.Tensor, returns: torch.Tensor, mask: torch.Tensor) -> float:
        m = mask.bool()
        y, v = returns[:, m].flatten(), values[:, m].flatten()
        var = y.var()
        return float("nan") if var == 0 else float(1 - (y - v).var() / var)
