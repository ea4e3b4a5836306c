"""LEXA's recurrent state-space model: a LayerNorm GRU (deter) and a Gaussian stochastic state.

A state is a dict of ``mean``, ``std``, ``stoch`` (..., S) and ``deter``
(..., D); ``feat = [stoch, deter]`` (..., S + D) is what every head reads.
The prior comes from the GRU alone (used in imagination), the posterior
also sees the observation embedding.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from .nets import ELU, elu

State = dict[str, torch.Tensor]

#: False: the plain reference (per-step input projections, masks applied at every step, three-op GRU blend).
FAST = True


class LayerNormGRUCell(nn.Module):
    """The GRU of DreamerV2: one fused linear, LayerNorm, update gate biased towards keeping."""

    def __init__(self, inp: int, size: int) -> None:
        super().__init__()
        self.linear = nn.Linear(inp + size, 3 * size, bias=False)
        self.norm = nn.LayerNorm(3 * size)
        self.size = size

    def forward(self, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        parts = self.norm(self.linear(torch.cat([x, h], -1)))
        reset, cand, update = parts.chunk(3, -1)
        reset = torch.sigmoid(reset)
        cand = torch.tanh(reset * cand)
        update = torch.sigmoid(update - 1)
        if FAST:
            # h + u (c - h): one kernel for the same blend; under bf16 autocast the gates come out in bf16
            # while h is fp32, and lerp (unlike the reference's arithmetic) does not promote
            return torch.lerp(h, cand.to(h.dtype), update.to(h.dtype))
        return update * cand + (1 - update) * h


def _gaussian(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    mean, std = x.chunk(2, -1)
    return mean, 2 * torch.sigmoid(std / 2) + 0.1


class RSSM(nn.Module):
    """Prior p(s_t | h_t), posterior q(s_t | h_t, e_t), GRU h_t = f(h_{t-1}, s_{t-1}, a_{t-1})."""

    def __init__(self, action_dim: int, embed_dim: int, stoch: int = 50, deter: int = 200, hidden: int = 200) -> None:
        super().__init__()
        self.stoch, self.deter = stoch, deter
        self.img_in = nn.Linear(stoch + action_dim, hidden)
        self.cell = LayerNormGRUCell(hidden, deter)
        self.img_out = nn.Sequential(nn.Linear(deter, hidden), ELU(), nn.Linear(hidden, 2 * stoch))
        self.obs_out = nn.Sequential(nn.Linear(deter + embed_dim, hidden), ELU(), nn.Linear(hidden, 2 * stoch))

    @property
    def feat_dim(self) -> int:
        return self.stoch + self.deter

    def initial(self, n: int, device: torch.device | str) -> State:
        z = torch.zeros(n, self.stoch, device=device)
        return {"mean": z, "std": z + 1.0, "stoch": z, "deter": torch.zeros(n, self.deter, device=device)}

    @staticmethod
    def feat(state: State) -> torch.Tensor:
        return torch.cat([state["stoch"], state["deter"]], -1)

    def img_step(self, prev: State, action: torch.Tensor, sample: bool = True,
                 noise: torch.Tensor | None = None) -> State:
        """Prior of the next state from the previous state and action: (N, ...) -> (N, ...).

        ``noise`` (N, S): the standard normal draw of the sample, when the caller drew it beforehand.
        """
        x = elu(self.img_in(torch.cat([prev["stoch"], action], -1)))
        deter = self.cell(x, prev["deter"])
        mean, std = _gaussian(self.img_out(deter))
        if not sample:
            stoch = mean
        else:
            stoch = mean + std * (torch.randn_like(std) if noise is None else noise)
        return {"mean": mean, "std": std, "stoch": stoch, "deter": deter}

    def obs_step(self, prev: State, action: torch.Tensor, embed: torch.Tensor,
                 sample: bool = True) -> tuple[State, State]:
        """(posterior, prior) of the next state given the observation embedding (N, E)."""
        prior = self.img_step(prev, action, sample)
        mean, std = _gaussian(self.obs_out(torch.cat([prior["deter"], embed], -1)))
        stoch = mean + std * torch.randn_like(std) if sample else mean
        return {"mean": mean, "std": std, "stoch": stoch, "deter": prior["deter"]}, prior

    def observe(self, embed: torch.Tensor, action: torch.Tensor, is_first: torch.Tensor,
                state: State | None = None) -> tuple[State, State]:
        """Filter a (B, T) sequence; returns stacked posterior and prior states (B, T, ...).

        ``action[:, t]`` led to observation t; at ``is_first`` the state and
        action are reset to zero, so windows may start anywhere.
        """
        b, t = embed.shape[:2]
        state = state or self.initial(b, embed.device)
        if FAST:
            return self._observe_fast(embed, action, is_first, state)
        posts, priors = [], []
        for i in range(t):
            keep = (1.0 - is_first[:, i].float()).unsqueeze(-1)  # (B, 1)
            state = {k: v * keep for k, v in state.items()}
            post, prior = self.obs_step(state, action[:, i] * keep, embed[:, i])
            posts.append(post)
            priors.append(prior)
            state = post
        stack = lambda xs: {k: torch.stack([x[k] for x in xs], 1) for k in xs[0]}  # noqa: E731
        return stack(posts), stack(priors)

    def _observe_fast(self, embed: torch.Tensor, action: torch.Tensor, is_first: torch.Tensor,
                      state: State) -> tuple[State, State]:
        """``observe`` with the sequence-wide work taken out of the loop; the same numbers.

        The embedding's share of the posterior layer, ``W_e e_t + b`` (B, T, H), and the
        action's share of the prior input, ``W_a a_t + b`` (B, T, H), are computed for
        all T at once (the first layers are linear in the concatenated input), and the
        reset masks are applied only at steps where some window starts an episode
        (one check for the batch; replay windows start episodes only at t = 0).
        The prior's head, ``img_out`` (B, T, D) -> (B, T, 2S), feeds nothing inside the
        loop (the next step starts from the posterior), so it runs once on the stacked
        deterministic states after the loop; its standard normals are still drawn at
        their step, before the posterior's, so both paths consume the same numbers.
        """
        t = embed.shape[1]
        s, d = self.stoch, self.deter
        keep = 1.0 - is_first.float()  # (B, T)
        reset_at = set(torch.nonzero(is_first.any(0)).flatten().tolist())
        action = action * keep.unsqueeze(-1)
        w_in, w_post = self.img_in.weight, self.obs_out[0].weight
        act_part = F.linear(action, w_in[:, s:], self.img_in.bias)  # (B, T, H)
        emb_part = F.linear(embed, w_post[:, d:], self.obs_out[0].bias)  # (B, T, H)
        w_in_s, w_post_d = w_in[:, :s], w_post[:, :d]
        posts, prior_noise = [], []
        for i in range(t):
            if i in reset_at:
                k = keep[:, i].unsqueeze(-1)  # (B, 1)
                state = {key: v * k for key, v in state.items()}
            x = elu(torch.addmm(act_part[:, i], state["stoch"], w_in_s.t()))
            deter = self.cell(x, state["deter"])
            h = elu(torch.addmm(emb_part[:, i], deter, w_post_d.t()))
            mean, std = _gaussian(self.obs_out[2](h))
            prior_noise.append(torch.randn_like(std))  # the prior's draw comes first, as in obs_step
            post = {"mean": mean, "std": std, "stoch": mean + std * torch.randn_like(std), "deter": deter}
            posts.append(post)
            state = post
        post = {k: torch.stack([x[k] for x in posts], 1) for k in posts[0]}  # (B, T, ...)
        mean, std = _gaussian(self.img_out(post["deter"]))  # (B, T, S) each
        prior = {"mean": mean, "std": std, "stoch": mean + std * torch.stack(prior_noise, 1), "deter": post["deter"]}
        return post, prior

    @staticmethod
    def kl(post: State, prior: State, balance: float = 0.8, free: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
        """KL balancing: balance * KL(sg(post) || prior) + (1 - balance) * KL(post || sg(prior)), free nats each.

        Returns (loss, mean KL value).
        """

        def kl(mq, sq, mp, sp):  # KL(N(mq, sq) || N(mp, sp)), summed over the stochastic dims
            return (torch.log(sp / sq) + (sq.pow(2) + (mq - mp).pow(2)) / (2 * sp.pow(2)) - 0.5).sum(-1)

        pm, ps = post["mean"], post["std"]
        qm, qs = prior["mean"], prior["std"]
        value = kl(pm, ps, qm, qs)
        lhs = kl(pm.detach(), ps.detach(), qm, qs).mean()
        rhs = kl(pm, ps, qm.detach(), qs.detach()).mean()
        loss = balance * torch.clamp(lhs, min=free) + (1 - balance) * torch.clamp(rhs, min=free)
        return loss, value.mean()
