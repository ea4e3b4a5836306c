"""The world model: encoder, RSSM, decoder and the embedding-prediction head, trained together.

``pixels`` mode encodes the 64x64 image with the conv encoder (LEXA);
``state`` mode encodes ``[proprio, objects]`` (8 + 3 x 7 = 29 numbers), times
``state_scale``, with an MLP. The scale is the inverse of the decoder's
standard deviation: with unit std a 0.15 rad joint error costs 0.01 nats,
which the KL's free nats swamp, so the model never becomes precise enough
for 0.2 rad posture goals; at scale 10 the same error costs about 1 nat.
``object_scale`` scales the cubes' positions instead, ``orientation_scale``
their quaternions. A cube moves on a few percent of the steps, so a model can
leave a pushed cube where it was at small cost in reconstruction; a larger
scale makes that cost larger. It also weighs the cubes in the achiever's
``observation`` reward, which is a distance in this scaled space: at scale
10 a pushing goal's cube is 8% of the squared distance from home to the goal
(``poel probe``'s ``goal_reward_parts``).
A cube's orientation serves no goal (success tests read positions), yet at
scale 10 its four quaternion numbers per cube are about three quarters of
the reconstruction loss (a tumbled or turned cube's quaternion is hard to
predict), so the model spends its capacity there and leaves the arm at a
few centimetres; ``orientation_scale`` sets their weight apart.
The decoder reconstructs the encoder's input (Normal, unit std); the
embed head predicts the encoder embedding from stop-gradient features, so
the achiever can compare imagined states with goal embeddings.
``prior_recon`` (default 0: LEXA's loss) adds the decoder's loss on the
one-step prior, the state predicted from the past and the action before the
observation is seen. Why: the prior learns the dynamics only through the KL
towards a posterior that is itself imprecise, and imagination runs on the
prior alone; measured, the prior placed the hand 4 steps ahead no better than
a model that predicts no motion. Decoding the prior asks it for the next
observation directly.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from torch import nn

from poel_core.errors import ConfigError

from .nets import ConvDecoder, ConvEncoder, mlp
from .rssm import RSSM, State

#: The proprioception's length at the front of the state vector (free joints, gripper, end effector).
PROPRIO = 8
#: Numbers per object in the state vector: position (POSITION_WIDTH = 3), then quaternion (4).
OBJECT_WIDTH = 7
POSITION_WIDTH = 3


def state_vector(obs: Mapping[str, torch.Tensor]) -> torch.Tensor:
    """``state`` observations (..., 8) and (..., 3, 7) -> (..., 29)."""
    objects = obs["objects"]
    return torch.cat([obs["proprio"], objects.reshape(*objects.shape[:-2], -1)], -1)


class WorldModel(nn.Module):
    def __init__(self, obs_mode: str, obs_dim: int, action_dim: int, cfg: Mapping[str, Any]) -> None:
        super().__init__()
        self.obs_mode = obs_mode
        if obs_mode == "pixels":
            self.encoder: nn.Module = ConvEncoder(cfg["cnn_depth"])
            embed = self.encoder.out_dim
        else:
            embed = cfg["embed"]
            self.encoder = mlp(obs_dim, embed, cfg["units"], cfg["layers"])
        self.embed_dim = embed
        self.rssm = RSSM(action_dim, embed, cfg["stoch"], cfg["deter"], cfg["hidden"])
        feat = self.rssm.feat_dim
        if obs_mode == "pixels":
            self.decoder: nn.Module = ConvDecoder(feat, cfg["cnn_depth"])
        else:
            self.decoder = mlp(feat, obs_dim, cfg["units"], cfg["layers"])
        self.embed_head = mlp(feat, embed, cfg["embed_units"], cfg["embed_layers"])
        self.kl_balance, self.kl_free, self.kl_scale = cfg["kl_balance"], cfg["kl_free"], cfg["kl_scale"]
        self.prior_recon = float(cfg.get("prior_recon", 0.0))
        if not self.prior_recon >= 0:
            raise ConfigError(f"agent.model.prior_recon must be 0 or more, got {cfg.get('prior_recon')!r}",
                              "set agent.model.prior_recon=0 for LEXA's loss, or a weight such as 1")
        self.state_scale = float(cfg["state_scale"])
        self.object_scale = float(cfg.get("object_scale", self.state_scale))
        self.orientation_scale = float(cfg.get("orientation_scale", self.state_scale))
        for key in ("state_scale", "object_scale", "orientation_scale"):
            if not getattr(self, key) > 0:  # to_state divides by it
                raise ConfigError(f"agent.model.{key} must be positive, got {getattr(self, key)!r}",
                                  f"set agent.model.{key}=1 to weigh those numbers little, say")
        if obs_mode != "pixels":
            s, o, q = self.state_scale, self.object_scale, self.orientation_scale
            per_object = [o] * POSITION_WIDTH + [q] * (OBJECT_WIDTH - POSITION_WIDTH)
            vec = [s] * PROPRIO + per_object * ((obs_dim - PROPRIO) // OBJECT_WIDTH)
            # not persistent: it is config, and checkpoints written before it existed load unchanged
            self.register_buffer("scale", torch.tensor(vec), persistent=False)  # (D,)

    def to_state(self, target: torch.Tensor) -> torch.Tensor:
        """A decoder output or target (..., D) back in the observation's units (m, rad)."""
        return target / self.scale

    def target(self, obs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """What the decoder reconstructs: image in [-0.5, 0.5] (..., 64, 64, 3) or the state vector."""
        if self.obs_mode == "pixels":
            return obs["image"].float() / 255.0 - 0.5
        return state_vector(obs) * self.scale

    def embed(self, obs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """Observation(s) -> embedding (..., E)."""
        if self.obs_mode == "pixels":
            return self.encoder(obs["image"])
        return self.encoder(state_vector(obs) * self.scale)

    def loss(self, batch: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, State, torch.Tensor, dict[str, Any]]:
        """World-model loss on a (B, T) batch; returns (loss, posterior, embeddings, metrics)."""
        embed = self.embed(batch)  # (B, T, E)
        post, prior = self.rssm.observe(embed, batch["action"], batch["is_first"])
        feat = self.rssm.feat(post)  # (B, T, F)
        target = self.target(batch)
        recon = self.decoder(feat)
        dims = tuple(range(2, target.dim()))
        rec_loss = 0.5 * (recon - target).pow(2).sum(dims).mean()  # -log N(x; mu, 1) + const
        emb_loss = 0.5 * (self.embed_head(feat.detach()) - embed.detach()).pow(2).sum(-1).mean()
        kl_loss, kl_value = self.rssm.kl(post, prior, self.kl_balance, self.kl_free)
        loss = rec_loss + self.kl_scale * kl_loss + emb_loss
        metrics = {"wm/recon": rec_loss.detach(), "wm/kl": kl_value.detach(), "wm/embed": emb_loss.detach(),
                   "wm/prior_std": prior["std"].mean().detach()}
        if self.prior_recon > 0:
            prior_loss = self.prior_loss(prior, target, batch["is_first"])
            loss = loss + self.prior_recon * prior_loss
            metrics["wm/prior_recon"] = prior_loss.detach()
        metrics["wm/loss"] = loss.detach()
        return loss, post, embed, metrics

    def prior_loss(self, prior: State, target: torch.Tensor, is_first: torch.Tensor) -> torch.Tensor:
        """The decoder's loss on the one-step prior's features, over the steps that have a past (B, T).

        At an episode's first step the state and action are reset to zero, so
        the prior there knows nothing of the episode: those steps are left out.
        """
        pred = self.decoder(self.rssm.feat(prior))  # (B, T, ...) like target
        per_step = 0.5 * (pred - target).pow(2).sum(tuple(range(2, target.dim())))  # (B, T)
        has_past = 1.0 - is_first.float()  # (B, T)
        return (per_step * has_past).sum() / has_past.sum().clamp(min=1.0)
