"""The LEXA presets as data: ``paper`` (LEXA's numbers, pixels), ``cpu`` (state, small), ``smoke``.

Every key can be overridden with ``--set agent.model.deter=256`` etc.; the
explorer's reward is ``agent.explorer.rewards`` (term name -> weight), each
term built by name from the ``reward`` plugins with
``agent.explorer.reward_options.<name>``.
"""

from __future__ import annotations

from typing import Any

from poel_trainer.run.config import base_config, merge

# return_norm: none (the actor maximises the lambda-returns as they are) | percentile (divided by the running
# 95th - 5th percentile spread, at least return_norm_limit, as DreamerV3; see behavior.ReturnScale)
_AC = {"norm": False, "horizon": 15, "gamma": 0.99, "lambda": 0.95, "entropy": 1e-4, "slow_every": 100, "clip": 100.0,
       "actor_units": 400, "actor_layers": 4, "actor_lr": 8e-5, "value_units": 400, "value_layers": 3,
       "value_lr": 8e-5, "return_norm": "none", "return_norm_decay": 0.99, "return_norm_limit": 1.0}

PAPER_AGENT: dict[str, Any] = {
    "threads": 2,
    "fast": True,  # fused optimizers, explorer and achiever in one rollout; false: the plain reference path
    "precision": "auto",  # auto (bf16 where the hardware has it) | fp32 | bf16 (autocast)
    "keep_freed_memory": True,  # on CPU, glibc reuses freed blocks instead of unmapping them (memory.py)
    "achieve_every": 2,  # every 2nd training episode is an achiever episode
    "imag_starts": 0,  # imagine from this many posterior states of the batch (0: all B x T, as LEXA)
    "model": {"stoch": 50, "deter": 200, "hidden": 200, "cnn_depth": 32, "embed": 1024, "units": 400, "layers": 4,
              "embed_units": 400, "embed_layers": 3, "kl_balance": 0.8, "kl_free": 1.0, "kl_scale": 1.0,
              "state_scale": 10.0, "object_scale": 10.0,  # object_scale: the cubes' positions (world_model.py)
              "orientation_scale": 10.0,  # the cubes' quaternions (world_model.py)
              "prior_recon": 0.0,  # weight of the decoder's loss on the one-step prior (world_model.py)
              "lr": 3e-4, "eps": 1e-5, "clip": 100.0},
    # reward_scale: none (the weighted sum of the terms as they are) | std (each term divided by a running
    # estimate of its standard deviation, at least reward_scale_floor; see reward_scale.py)
    "explorer": _AC | {"rewards": {"disagreement": 1.0}, "reward_scale": "none", "reward_scale_decay": 0.99,
                       "reward_scale_floor": 0.1,
                       "reward_options": {"disagreement": {"heads": 10, "units": 400, "layers": 4, "lr": 3e-4}}},
    # reward: temporal (-D(embed_hat, goal)) | cosine | max_cosine (embeddings) | observation (state mode)
    # object_weight (observation reward only): each cube's position weighs this many times the rest (achiever.py)
    "achiever": _AC | {"reward": "temporal", "object_weight": 1.0,
                       "distance": {"units": 128, "layers": 4, "lr": 8e-5, "pairs": 256, "negatives": 0.1,
                                    "clip": 100.0}},
}


def _small(units: int, stoch: int, heads: int, threads: int, lr: float, starts: int, reward: str,
           gamma: float = 0.99) -> dict[str, Any]:
    """A state-mode model for 2 shared CPU cores: 2-layer MLPs of ``units``, fewer heads and starts.

    The cpu preset's achiever uses the observation reward: in ``state`` mode the decoded state is a
    fixed, meaningful space, so -|decoded - goal| is dense from the first update and keeps its scale
    while the world model trains. The temporal distance says "far" (1) for every goal more than a
    horizon away until the achiever already reaches nearby goals, which takes longer than an hour
    here; the embedding cosine is blind along the goal's direction and the achiever trained on it
    drifts (a 0.25 rad elbow offset on every goal after an hour, measured on the 1-hour run).

    ``starts``: the cpu preset imagines from 64 random posterior states of each 32 x 24 batch. The
    explorer's and the achiever's rollouts are about three quarters of an update, and half of them
    (64 against 128 starts) made the whole loop 1.3x faster with no loss of learning in a
    100,000-step LEXA run (docs/results/bench-agent.md, "64 imagination starts").

    ``gamma``: the cpu preset discounts at 0.95, not LEXA's 0.99. Its episodes are 50 steps, and
    with rewards of -2.5 to -6 per step the 0.99 fixed point of a value is -250 to -600: the
    values stayed constant over states for 40,000 steps while their level crept there, then the
    achiever's turned steep and every method's success collapsed at 50,000-70,000 steps (15 of
    16 runs); at 0.95 none of four runs did (docs/results.md, "The shared collapse").
    """
    ac = {"norm": True, "actor_units": units, "actor_layers": 2, "value_units": units, "value_layers": 2,
          "actor_lr": lr, "value_lr": lr, "gamma": gamma}
    return {
        "precision": "fp32",  # small MLPs on states: bf16 would add rounding and save little
        "threads": threads,  # one thread: a loaded 2-core machine loses more to thread contention than it gains
        "imag_starts": starts,
        "model": {"stoch": stoch, "deter": units, "hidden": units, "embed": units, "units": units, "layers": 2,
                  "embed_units": units, "embed_layers": 2},
        "explorer": ac | {"reward_options": {"disagreement": {"heads": heads, "units": units, "layers": 2}}},
        "achiever": ac | {"reward": reward, "distance": {"units": 64, "layers": 2, "pairs": 256, "lr": lr}},
    }


def _preset(name: str, agent: dict[str, Any]) -> dict[str, Any]:
    cfg = base_config(name)
    cfg["agent"] = agent
    return cfg


PRESETS: dict[str, dict[str, Any]] = {
    "paper": _preset("paper", PAPER_AGENT),
    "cpu": _preset("cpu", merge(PAPER_AGENT, _small(64, 16, 5, threads=1, lr=3e-4, starts=64, reward="observation",
                                                    gamma=0.95))),
    "smoke": _preset("smoke", merge(PAPER_AGENT, _small(32, 16, 3, threads=1, lr=3e-4, starts=0, reward="temporal"))),
}
