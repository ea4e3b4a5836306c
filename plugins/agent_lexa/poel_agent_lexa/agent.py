"""The LEXA agent: world model + reward terms + explorer + achiever + distance net, one update per batch.

Each update, on one (B, T) replay batch: the world model step; each learned
reward term's step on the detached posterior (and the replay's ground
truth); the explorer in imagination on the weighted sum of the terms; the
achiever in imagination towards goals drawn from the same batch; the
distance net on the achiever's imagined rollouts.
"""

from __future__ import annotations

from collections.abc import Mapping
from contextlib import nullcontext
from typing import Any

import numpy as np
import torch
from torch import nn

from poel_core.agent import EnvSpec, EpisodePlan
from poel_core.errors import ConfigError
from poel_core.reward import RewardContext
from poel_core.statetree import to_numpy, to_torch

from .achiever import GOAL_REWARDS, Distance, goal_weights, observation_reward
from .behavior import ActorCritic, Learner, draw_noise, train_jointly
from .memory import keep_freed_memory
from .reward_scale import TermScales
from .rssm import RSSM, State
from .world_model import WorldModel

OBS_KEYS = {"pixels": ("image",), "state": ("proprio", "objects")}


def cpu_has_native_bf16(cpuinfo: str | None = None) -> bool:
    """True where the CPU computes bf16 in hardware (AVX512-BF16 or AMX), not by emulation.

    ``torch.ops.mkldnn._is_mkldnn_bf16_supported()`` is also true on plain
    AVX-512 (avx512bw) CPUs, where oneDNN emulates bf16 and a bf16 update is
    slower than fp32 (measured: 32.0 s against 12.3 s for the paper preset).
    On Linux the CPU flags decide; elsewhere oneDNN's own answer is used.
    """
    if cpuinfo is None:
        try:
            with open("/proc/cpuinfo") as f:
                cpuinfo = f.read()
        except OSError:
            return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    flags = {w for line in cpuinfo.splitlines() if line.startswith("flags") for w in line.split(":", 1)[-1].split()}
    return bool(flags & {"avx512_bf16", "amx_bf16"})


def resolve_precision(name: str, device: torch.device) -> str:
    """``fp32``, ``bf16`` or ``auto``: bf16 autocast where the hardware computes bf16 natively, else fp32.

    On a CPU without AVX512-BF16/AMX, bf16 is emulated and slower than fp32;
    LEXA itself trained in mixed precision on GPUs.
    """
    if name in ("fp32", "bf16"):
        return name
    if name != "auto":
        raise ConfigError(f"agent.precision {name!r} is not valid", "choose one of: auto, fp32, bf16")
    if device.type == "cuda":
        return "bf16" if torch.cuda.is_bf16_supported() else "fp32"
    return "bf16" if device.type == "cpu" and cpu_has_native_bf16() else "fp32"


def _check_rates(cfg: Mapping[str, Any], prefix: str = "agent") -> None:
    """Every learning rate (``lr``, ``*_lr``) of the agent section is a positive number."""
    for key, value in cfg.items():
        name = f"{prefix}.{key}"
        if isinstance(value, Mapping):
            _check_rates(value, name)
        elif (key == "lr" or key.endswith("_lr")) and not (isinstance(value, (int, float)) and value > 0):
            raise ConfigError(f"{name} must be a positive learning rate, got {value!r}", f"set {name}=3e-4, say")


class LexaAgent:
    """The ``lexa`` agent (see :class:`poel_core.agent.Agent`)."""

    progress_keys = ("wm/loss", "explorer/reward", "achiever/return")

    def __init__(self, spec: EnvSpec, config: Mapping[str, Any], device: str = "cpu", seed: int = 0) -> None:
        cfg = config["agent"]
        _check_rates(cfg)
        self.cfg, self.spec = cfg, spec
        self.batch, self.length = config["replay"]["batch"], config["replay"]["length"]
        self.moving = float(config["replay"].get("moving", 0.0))  # windows around a cube's move (replay.py)
        if device.startswith("cuda") and not torch.cuda.is_available():
            raise ConfigError("--device cuda asked for, but torch sees no CUDA device", "use --device cpu")
        self.device = torch.device(device)
        if self.device.type == "cpu":
            torch.set_num_threads(int(cfg["threads"]))
            if cfg.get("keep_freed_memory", True):
                keep_freed_memory()
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed + 104729)
        self.obs_keys = OBS_KEYS[spec.obs_mode]
        obs_dim = 0 if spec.obs_mode == "pixels" else 8 + 7 * len(spec.object_names)
        a = spec.action_dim
        m = cfg["model"]
        # fast: fused optimizers, the explorer and achiever imagined in one rollout with one backward pass;
        # False is the plain reference path (same maths, one module and one parameter at a time)
        self.fast = bool(cfg.get("fast", True))
        self.wm = WorldModel(spec.obs_mode, obs_dim, a, m).to(self.device)
        self.wm_opt = torch.optim.Adam(self.wm.parameters(), lr=m["lr"], eps=m["eps"])  # set_fast(): fused or not
        feat = self.wm.rssm.feat_dim
        self.terms = self._make_terms(cfg["explorer"], feat, m["stoch"], a)
        self.weights = dict(cfg["explorer"]["rewards"])
        self.scales = TermScales.from_config(cfg["explorer"])  # the terms on a common scale, or as they are
        self.explorer = ActorCritic(feat, 0, a, cfg["explorer"], "explorer").to(self.device)
        self.goal_reward = cfg["achiever"]["reward"]
        if self.goal_reward not in ("temporal", "observation", *GOAL_REWARDS):
            raise ConfigError(f"agent.achiever.reward {self.goal_reward!r} is not valid",
                              f"choose one of: temporal, observation, {', '.join(GOAL_REWARDS)}")
        if self.goal_reward == "observation" and spec.obs_mode != "state":
            raise ConfigError("agent.achiever.reward 'observation' compares state vectors; this run sees pixels",
                              "use temporal or cosine with env.obs_mode=pixels")
        object_weight = float(cfg["achiever"].get("object_weight", 1.0))
        if not object_weight > 0:
            raise ConfigError(f"agent.achiever.object_weight must be positive, got {object_weight!r}",
                              "set agent.achiever.object_weight=1 to weigh the cubes as the rest of the state")
        if object_weight != 1.0 and self.goal_reward != "observation":
            raise ConfigError(f"agent.achiever.object_weight weighs the observation reward; this run's achiever "
                              f"reward is {self.goal_reward!r}",
                              "set agent.achiever.reward=observation, or drop agent.achiever.object_weight")
        weight = goal_weights(obs_dim, object_weight) if obs_dim else None
        self.goal_weight = None if weight is None else weight.to(self.device)  # (D,) or None
        self.achiever = ActorCritic(feat, self.wm.embed_dim, a, cfg["achiever"], "achiever").to(self.device)
        self.distance = Distance(self.wm.embed_dim, cfg["achiever"]["distance"]).to(self.device)
        self.precision = resolve_precision(cfg["precision"], self.device)
        self.updates = 0
        self.set_fast(self.fast)

    def set_fast(self, fast: bool) -> None:
        """Choose the fast path or the plain reference path (``agent.fast``); both compute the same losses.

        The layer-level switches (``behavior.FREEZE``, ``behavior.RETURNS_AS_PRODUCT``,
        ``nets.CHANNELS_LAST``, ``nets.DECONV_AS_MATMUL``, ``nets.EXP_ELU``, ``rssm.FAST``) are module
        flags, so the choice holds for every LEXA agent of the process. The
        reward terms' ``nn.ELU`` layers become the agent's switchable ELU.
        """
        from . import behavior, nets, rssm

        self.fast = bool(fast)
        behavior.FREEZE = behavior.RETURNS_AS_PRODUCT = self.fast
        nets.CHANNELS_LAST = nets.DECONV_AS_MATMUL = nets.EXP_ELU = rssm.FAST = self.fast
        optimizers = [self.wm_opt, self.distance.opt]
        optimizers += [o for ac in (self.explorer, self.achiever) for o in (ac.actor_opt, ac.value_opt)]
        for term in self.terms.values():
            for module in (term, getattr(term, "net", None)):
                if isinstance(module, nn.Module):
                    nets.use_exp_elu(module)
            net = getattr(term, "net", None)
            if net is not None and hasattr(net, "naive"):
                net.naive = not self.fast
            if isinstance(getattr(term, "opt", None), torch.optim.Optimizer):
                optimizers.append(term.opt)
        fused_ok = self.device.type in ("cpu", "cuda")
        for opt in optimizers:
            for group in opt.param_groups:
                group["fused"] = self.fast and fused_ok or None
                group["foreach"] = None

    # ------------------------------------------------------------------ construction
    def _make_terms(self, cfg: Mapping[str, Any], feat: int, stoch: int, action: int) -> dict[str, Any]:
        from poel_core.registry import get_registry

        registry = get_registry()
        terms = {}
        for name in cfg["rewards"]:
            options = dict(cfg["reward_options"].get(name, {}))
            terms[name] = registry.create("reward", name, feature_dim=feat, stoch_dim=stoch, action_dim=action,
                                          device=str(self.device), **options)
        if not terms:
            raise ConfigError("agent.explorer.rewards is empty", "give the explorer at least one reward term")
        return terms

    def _autocast(self):
        if self.precision == "bf16":
            return torch.autocast(self.device.type, dtype=torch.bfloat16)
        return nullcontext()

    # ------------------------------------------------------------------ acting
    def _obs(self, obs: Mapping[str, np.ndarray], lead: int = 1) -> dict[str, torch.Tensor]:
        out = {}
        for k in self.obs_keys:
            v = torch.as_tensor(np.asarray(obs[k]), device=self.device)
            out[k] = v if v.dtype == torch.uint8 else v.float()
        return out

    def _goal_vector(self, goal: Mapping[str, np.ndarray]) -> torch.Tensor:
        """The achiever's goal input (1, E): the goal observation's embedding."""
        return self.wm.embed({k: v.unsqueeze(0) for k, v in self._obs(goal).items()})

    def plan_episode(self, episode: int, replay: Any, rng: np.random.Generator) -> EpisodePlan:
        every = int(self.cfg["achieve_every"])
        if every > 0 and episode % every == every - 1 and replay.num_episodes:
            frame = replay.sample_frames(1, rng, self.obs_keys)
            return EpisodePlan("achieve", {k: v[0] for k, v in frame.items()})
        return EpisodePlan("explore")

    @torch.no_grad()
    def act(self, obs: Mapping[str, np.ndarray], state: Any, mode: str,
            goal: Mapping[str, np.ndarray] | None = None) -> tuple[np.ndarray, Any]:
        rssm = self.wm.rssm
        if state is None:
            latent = rssm.initial(1, self.device)
            prev = torch.zeros(1, self.spec.action_dim, device=self.device)
            goal_vec = self._goal_vector(goal) if mode != "explore" and goal is not None else None
        else:
            latent, prev, goal_vec = state
        embed = self.wm.embed({k: v.unsqueeze(0) for k, v in self._obs(obs).items()})
        latent, _ = rssm.obs_step(latent, prev, embed)
        feat = RSSM.feat(latent)
        if mode == "explore" or goal_vec is None:
            action = self.explorer.policy(feat, None, sample=True)
        else:
            action = self.achiever.policy(feat, goal_vec, sample=mode != "eval")
        return action[0].cpu().numpy().astype(np.float32), (latent, action, goal_vec)

    # ------------------------------------------------------------------ learning
    def _batch(self, replay: Any) -> dict[str, torch.Tensor]:
        data = replay.sample(self.batch, self.length, self.rng, moving=self.moving) if self.moving else \
            replay.sample(self.batch, self.length, self.rng)  # any replay with sample(batch, length, rng)
        out = {}
        for k, v in data.items():
            t = torch.as_tensor(np.ascontiguousarray(v), device=self.device)
            out[k] = t if t.dtype in (torch.uint8, torch.bool) else t.float()
        return out

    def _goal_targets(self, batch: Mapping[str, torch.Tensor], pick: torch.Tensor | None,
                      perm: torch.Tensor) -> torch.Tensor:
        """The goal frames' decoder targets (N, D), in the order of the goal embeddings."""
        target = self.wm.target(batch)
        flat = target.reshape(-1, target.shape[-1])  # (B T, D)
        return (flat if pick is None else flat[pick])[perm]

    def update(self, replay: Any, context: RewardContext | None = None) -> dict[str, float]:
        return self.update_on(self._batch(replay), context or RewardContext())

    def train_model(self, batch: Mapping[str, torch.Tensor]) -> tuple[dict[str, float], State, torch.Tensor]:
        """One world-model step on a (B, T) batch: its metrics, the posterior and the embeddings (detached).

        The first part of every update; ``poel model-fit`` calls it alone to
        train a model on a finished run's data.
        """
        with self._autocast():
            wm_loss, post, embed, metrics = self.wm.loss(batch)
        self.wm_opt.zero_grad(set_to_none=True)
        wm_loss.backward()
        clip = self.cfg["model"]["clip"]
        metrics["wm/grad_norm"] = nn.utils.clip_grad_norm_(self.wm.parameters(), clip, foreach=self.fast or None)
        self.wm_opt.step()
        out = dict(zip(metrics, torch.stack([v.float() for v in metrics.values()]).tolist(), strict=True))
        return out, {k: v.detach().float() for k, v in post.items()}, embed.detach().float()

    def update_on(self, batch: Mapping[str, torch.Tensor], context: RewardContext) -> dict[str, float]:
        """One full update on a (B, T) batch of tensors."""
        m = self.cfg["model"]
        out, post, embed = self.train_model(batch)
        real = dict(batch) | {"features": RSSM.feat(post), "stoch": post["stoch"]}
        for term in self.terms.values():
            if getattr(term, "learned", False):
                out |= term.train_step(real, context)
        start: State = {k: v.reshape(-1, v.shape[-1]) for k, v in post.items()}  # (N = B T, ...)
        starts = int(self.cfg["imag_starts"])
        if 0 < starts < self.batch * self.length:  # a random subset of the posterior states
            pick = torch.as_tensor(self.rng.choice(self.batch * self.length, starts, replace=False), device=self.device)
            start = {k: v[pick] for k, v in start.items()}
            embed = embed.reshape(-1, embed.shape[-1])[pick]
        else:
            pick = None
        term_modules = tuple(t for t in self.terms.values() if isinstance(t, nn.Module))

        def explore_reward(traj: dict[str, torch.Tensor]) -> torch.Tensor:
            imagined = {"features": traj["feat"][1:], "action": traj["action"]}
            values = self.scales.apply({name: self.terms[name](imagined, context) for name in self.weights})
            return sum(w * values[name] for name, w in self.weights.items())

        flat_embed = embed.reshape(-1, embed.shape[-1])
        perm = torch.as_tensor(self.rng.permutation(flat_embed.shape[0]), device=self.device)
        goal = flat_embed[perm]  # (N, E): embeddings of other frames of the batch
        goal_obs = self._goal_targets(batch, pick, perm) if self.goal_reward == "observation" else None

        def goal_reward(traj: dict[str, torch.Tensor]) -> torch.Tensor:
            if goal_obs is not None:
                return observation_reward(self.wm.decoder(traj["feat"][1:]), goal_obs,  # decoded (H, N, D)
                                          self.goal_weight)
            embed_hat = self.wm.embed_head(traj["feat"][1:])  # (H, N, E)
            if self.goal_reward != "temporal":
                return GOAL_REWARDS[self.goal_reward](embed_hat, goal)
            # the distance regresses [0, 1]; clamping keeps the actor from chasing its extrapolation
            return -self.distance(embed_hat, goal.expand_as(embed_hat)).clamp(0.0, 1.0)

        n = start["deter"].shape[0]
        # every sample of both rollouts drawn here, explorer first: both paths consume the same numbers
        noises = [draw_noise(ac.horizon, n, self.spec.action_dim, m["stoch"], self.device)
                  for ac in (self.explorer, self.achiever)]
        explorer = Learner(self.explorer, explore_reward, None, term_modules, noises[0])
        achiever = Learner(self.achiever, goal_reward, goal,
                           (self.wm.embed_head, self.wm.decoder, self.distance), noises[1])
        with self._autocast():
            if self.fast and self.explorer.horizon == self.achiever.horizon:
                (ex, _), (ach, traj) = train_jointly(self.wm.rssm, start, [explorer, achiever])
            else:
                ex, _ = self.explorer.train_step(self.wm.rssm, start, explore_reward,
                                                 frozen_modules=term_modules, noise=noises[0])
                ach, traj = self.achiever.train_step(self.wm.rssm, start, goal_reward, goal,
                                                     frozen_modules=achiever.frozen_modules, noise=noises[1])
        out |= {f"explorer/{k}": v for k, v in ex.items()}
        out |= {f"explorer/{k}": v for k, v in self.scales.metrics().items()}
        out |= {f"achiever/{k}": v for k, v in ach.items()}
        if self.goal_reward == "temporal":
            with torch.no_grad():
                embeds = self.wm.embed_head(traj["feat"]).float()  # (H + 1, N, E)
            out |= self.distance.train_step(embeds)
        self.updates += 1
        return out

    # ------------------------------------------------------------------ checkpoints
    def _modules(self) -> dict[str, Any]:
        return {"wm": self.wm, "wm_opt": self.wm_opt, "explorer": self.explorer, "achiever": self.achiever,
                "distance": self.distance,
                "explorer_opt": [self.explorer.actor_opt, self.explorer.value_opt],
                "achiever_opt": [self.achiever.actor_opt, self.achiever.value_opt], "distance_opt": self.distance.opt}

    def state_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, obj in self._modules().items():
            if isinstance(obj, list):
                out[name] = [to_numpy(o.state_dict()) for o in obj]
            else:
                out[name] = to_numpy(obj.state_dict())
        out["terms"] = {n: t.checkpoint() for n, t in self.terms.items() if getattr(t, "learned", False)}
        out["reward_scale"] = self.scales.state_dict()
        out["return_scale"] = {name: getattr(self, name).return_scale.spread for name in ("explorer", "achiever")}
        out["counters"] = {"updates": self.updates, "explorer": self.explorer.updates,
                           "achiever": self.achiever.updates}
        out["rng"] = self.rng.bit_generator.state
        out["torch_rng"] = torch.get_rng_state().numpy().copy()
        return out

    def network_state(self) -> dict[str, Any]:
        """The networks alone (no optimiser moments, counters or RNG): what acting and evaluating need.

        A third of a checkpoint's size, so a trained agent can ship in a package (``poel export-agent``).
        """
        out: dict[str, Any] = {name: to_numpy(getattr(self, name).state_dict())
                               for name in ("wm", "explorer", "achiever", "distance")}
        out["terms"] = {n: to_numpy(t.state_dict()) for n, t in self.terms.items() if isinstance(t, nn.Module)}
        return out

    def load_network_state(self, state: Mapping[str, Any]) -> None:
        """Inverse of :meth:`network_state`; a missing or misshapen tensor raises (the config must match)."""
        for name in ("wm", "explorer", "achiever", "distance"):
            getattr(self, name).load_state_dict(to_torch(state[name], str(self.device)))
        for n, t in self.terms.items():
            if isinstance(t, nn.Module):
                t.load_state_dict(to_torch(state["terms"][n], str(self.device)))

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        for name, obj in self._modules().items():
            if isinstance(obj, list):
                for o, s in zip(obj, state[name], strict=True):
                    o.load_state_dict(to_torch(s, "cpu"))
            elif isinstance(obj, torch.optim.Optimizer):
                obj.load_state_dict(to_torch(state[name], "cpu"))
            else:
                obj.load_state_dict(to_torch(state[name], str(self.device)))
        for n, t in self.terms.items():
            if getattr(t, "learned", False):
                t.restore(state["terms"][n])
        if "reward_scale" in state:  # absent from checkpoints written before the option existed
            self.scales.load_state_dict(state["reward_scale"])
        for name, spread in state.get("return_scale", {}).items():  # absent before return_norm existed
            getattr(self, name).return_scale.spread = None if spread is None else float(spread)
        c = state["counters"]
        self.updates, self.explorer.updates, self.achiever.updates = c["updates"], c["explorer"], c["achiever"]
        self.rng.bit_generator.state = dict(state["rng"])
        torch.set_rng_state(torch.from_numpy(np.array(state["torch_rng"], dtype=np.uint8)))
