"""LEXA on small fixed batches: losses fall, the distance orders time gaps, checkpoints are exact, runs complete."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch
from poel_agent_lexa.achiever import GOAL_REWARDS, Distance, goal_weights, observation_reward
from poel_agent_lexa.agent import LexaAgent
from poel_trainer.run import checkpoint as ckpt
from poel_trainer.run.config import resolve_config

from poel_core.agent import EnvSpec
from poel_core.errors import ConfigError
from poel_core.reward import RewardContext

POEL = [sys.executable, "-m", "poel_core"]
NAMES = ("red_cube", "green_cube", "blue_cube")
STATE = EnvSpec("state", {"proprio": ((8,), "float32"), "objects": ((3, 7), "float32")}, 5, 20, NAMES)
PIXELS = EnvSpec("pixels", {"image": ((64, 64, 3), "uint8"), "proprio": ((8,), "float32")}, 5, 20, NAMES)


def state_batch(b: int = 4, t: int = 10, seed: int = 0) -> dict[str, torch.Tensor]:
    """A smooth, learnable (B, T) batch: joints drift with the actions, cubes stay."""
    g = torch.Generator().manual_seed(seed)
    action = torch.rand(b, t, 5, generator=g) * 2 - 1
    action[:, 0] = 0
    joints = torch.cumsum(0.1 * action[..., :4], 1)
    proprio = torch.cat([joints, (action[..., 4:] + 1) / 2, torch.tanh(joints[..., :3])], -1)  # (B, T, 8)
    objects = torch.tensor([[0.68, 0, 0.025, 0, 0, 0, 1.0], [0.5, 0.15, 0.025, 0, 0, 0, 1], [0.5, -0.15, 0.025,
                                                                                          0, 0, 0, 1]])
    first = torch.zeros(b, t, dtype=torch.bool)
    first[:, 0] = True
    return {"proprio": proprio, "objects": objects.expand(b, t, 3, 7).clone(), "action": action, "is_first": first,
            "ee_position": proprio[..., 5:8], "object_positions": objects[:, :3].expand(b, t, 3, 3).clone(),
            "initial_heights": torch.full((b, t, 3), 0.025)}


def smoke_agent(spec: EnvSpec = STATE, seed: int = 0, *overrides: str) -> LexaAgent:
    return LexaAgent(spec, resolve_config("lexa", "smoke", list(overrides)), seed=seed)


def test_each_loss_falls_when_one_batch_is_overfitted():
    agent = smoke_agent(STATE, 0, "agent.model.lr=1e-3", "agent.explorer.reward_options.disagreement.lr=1e-3",
                        "agent.achiever.distance.lr=1e-3")
    batch = state_batch()
    ctx = RewardContext(object_names=NAMES)
    first = agent.update_on(batch, ctx)
    history = [agent.update_on(batch, ctx) for _ in range(60)]
    last = {k: np.mean([h[k] for h in history[-5:]]) for k in first}
    for key in ("wm/recon", "wm/embed", "distance/loss"):
        assert last[key] < 0.7 * first[key], f"{key}: {first[key]:.4f} -> {last[key]:.4f}"
    assert all(np.isfinite(v) for h in history for v in h.values())
    # the ensemble's target is the posterior, which moves while the world model learns: fit it on a fixed one
    with torch.no_grad():
        _, post, _, _ = agent.wm.loss(batch)
    real = dict(batch) | {"features": torch.cat([post["stoch"], post["deter"]], -1), "stoch": post["stoch"]}
    term = agent.terms["disagreement"]
    losses = [term.train_step(real, ctx)["disagreement/loss"] for _ in range(80)]
    assert np.mean(losses[-5:]) < 0.75 * losses[0], (losses[0], losses[-5:])


def test_distance_net_orders_pairs_by_time_gap():
    torch.manual_seed(0)
    horizon, n = 15, 64
    t = torch.arange(horizon + 1).float()[:, None, None]  # (H + 1, 1, 1)
    direction = torch.nn.functional.normalize(torch.randn(1, n, 8), dim=-1)
    embeds = torch.randn(1, n, 8) + 0.3 * t * direction  # straight lines, one per rollout: (H + 1, N, 8)
    dist = Distance(8, {"units": 64, "layers": 2, "lr": 3e-3, "pairs": 256, "negatives": 0.1, "clip": 100.0})
    for _ in range(400):
        dist.train_step(embeds)
    test_dir = torch.nn.functional.normalize(torch.randn(1, 8, 8), dim=-1)
    test = torch.randn(1, 8, 8) + 0.3 * t * test_dir  # unseen rollouts
    with torch.no_grad():
        pred = dist(test[0].expand(horizon + 1, 8, 8), test).mean(1).numpy()  # D(e_0, e_j), j = 0..H
    ranks = np.argsort(np.argsort(pred))
    spearman = np.corrcoef(ranks, np.arange(horizon + 1))[0, 1]
    assert spearman > 0.9, (spearman, pred.round(2))
    assert pred[-1] - pred[0] > 0.4


def test_checkpoint_round_trip_is_exact(tmp_path):
    a = smoke_agent(STATE, 0)
    batch = state_batch()
    ctx = RewardContext(object_names=NAMES)
    for _ in range(2):
        a.update_on(batch, ctx)
    path = ckpt.save(tmp_path, 2, {"agent": a.state_dict()})
    _, loaded = ckpt.load(path)
    b = smoke_agent(STATE, 99)  # other seed: other weights until loaded
    b.load_state_dict(loaded["agent"])
    for (name, pa), pb in zip(a.wm.state_dict().items(), b.wm.state_dict().values(), strict=True):
        assert torch.equal(pa, pb), name
    mb = b.update_on(batch, ctx)  # b restored the torch RNG; a restores it too, then both take one update
    a.load_state_dict(loaded["agent"])
    ma = a.update_on(batch, ctx)
    assert ma == mb
    for pa, pb in zip(a.achiever.parameters(), b.achiever.parameters(), strict=True):
        assert torch.equal(pa, pb)


def test_pixels_update_and_acting():
    agent = smoke_agent(PIXELS, 0, "agent.model.cnn_depth=4")
    b, t = 2, 5
    batch = state_batch(b, t)
    batch["image"] = torch.randint(0, 255, (b, t, 64, 64, 3), dtype=torch.uint8)
    out = agent.update_on(batch, RewardContext(object_names=NAMES))
    assert np.isfinite(out["wm/recon"]) and out["wm/recon"] > 0
    obs = {"image": np.zeros((64, 64, 3), np.uint8), "proprio": np.zeros(8, np.float32)}
    action, state = agent.act(obs, None, "eval", goal={"image": np.full((64, 64, 3), 9, np.uint8)})
    assert action.shape == (5,) and np.all(np.abs(action) <= 1)
    action2, _ = agent.act(obs, state, "achieve", goal=None)
    assert action2.shape == (5,)


def test_eval_actions_are_the_mode():
    agent = smoke_agent(STATE, 0)
    obs = {"proprio": np.zeros(8, np.float32), "objects": np.zeros((3, 7), np.float32)}
    goal = {"proprio": np.ones(8, np.float32), "objects": np.zeros((3, 7), np.float32)}
    torch.manual_seed(1)
    a1, _ = agent.act(obs, None, "eval", goal)
    torch.manual_seed(1)
    a2, _ = agent.act(obs, None, "eval", goal)
    np.testing.assert_array_equal(a1, a2)


def test_unknown_config_key_is_an_error_naming_it():
    with pytest.raises(ConfigError, match="'agent.model.detr'") as err:
        resolve_config("lexa", "smoke", ["agent.model.detr=64"])
    assert "agent.model.deter" in err.value.hint


def test_presets_are_data_with_the_lexa_numbers():
    paper = resolve_config("lexa", "paper")
    m, ex, ach = paper["agent"]["model"], paper["agent"]["explorer"], paper["agent"]["achiever"]
    assert (m["deter"], m["stoch"], m["hidden"], m["kl_balance"], m["kl_free"]) == (200, 50, 200, 0.8, 1.0)
    assert ex["reward_options"]["disagreement"]["heads"] == 10 and ex["rewards"] == {"disagreement": 1.0}
    assert (ach["horizon"], ach["gamma"], ach["lambda"], ach["actor_lr"]) == (15, 0.99, 0.95, 8e-5)
    assert ach["distance"]["negatives"] == 0.1 and paper["replay"]["batch"] == 45
    assert paper["env"]["obs_mode"] == "pixels" and resolve_config("lexa", "cpu")["env"]["obs_mode"] == "state"
    cpu = resolve_config("lexa", "cpu")["agent"]
    assert (cpu["explorer"]["gamma"], cpu["achiever"]["gamma"]) == (0.95, 0.95)  # 50-step episodes (presets.py)
    assert resolve_config("lexa", "smoke")["agent"]["achiever"]["gamma"] == 0.99


@pytest.mark.parametrize("sim", ["pybullet", "mujoco"])
def test_smoke_run_completes(sim, tmp_path):
    rd = tmp_path / sim
    out = subprocess.run([*POEL, "run", "--sim", sim, "--agent", "lexa", "--config", "smoke", "--logdir", str(rd),
                          "--json", "--no-progress"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout[out.stdout.index("{"):])
    assert len(result["goals"]) == 24
    rows = [json.loads(line) for line in (rd / "metrics.jsonl").read_text().splitlines()]
    losses = [r["wm/loss"] for r in rows if "wm/loss" in r]
    assert losses and all(np.isfinite(losses))
    assert ckpt.load_latest(rd / "checkpoints")[1] == 60


def test_learning_curve_command_writes_png_and_json(tmp_path):
    from poel_trainer.run import RunOptions, run

    for name, steps in (("a", 60), ("b", 40)):
        run(RunOptions(sim="pybullet", agent="random", preset="smoke", steps=steps, logdir=str(tmp_path / name),
                       progress=False, overrides=["run.eval_every=20"] if name == "a" else []))
    out = subprocess.run([*POEL, "bench", "curve", str(tmp_path / "a"), "--baseline", str(tmp_path / "b"), "-o",
                          str(tmp_path / "curve"), "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    payload = json.loads((tmp_path / "curve.json").read_text())
    assert (tmp_path / "curve.png").stat().st_size > 10_000
    assert [r["step"] for r in payload["run"]["evals"]] == [40, 60]  # evals start after the prefill
    assert "--config smoke" in payload["run"]["command"] and "run.eval_every=20" in payload["run"]["command"]
    assert set(payload["margin_over_baseline"]) == {"posture", "reaching", "pushing", "pick_place"}


@pytest.mark.parametrize("reward", sorted(GOAL_REWARDS))
def test_each_embedding_goal_reward_trains_the_achiever(reward):
    agent = smoke_agent(STATE, 0, f"agent.achiever.reward={reward}")
    before = [p.detach().clone() for p in agent.achiever.actor.parameters()]
    out = agent.update_on(state_batch(), RewardContext(object_names=NAMES))
    assert np.isfinite(out["achiever/reward"]) and out["achiever/reward"] <= 1.0
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.achiever.actor.parameters(), strict=True))


def test_observation_reward_is_a_negative_distance():
    """The observation reward scores a decoded state by its distance to the goal's decoder target."""
    agent = smoke_agent(STATE, 0, "agent.achiever.reward=observation")
    for _ in range(3):
        out = agent.update_on(state_batch(), RewardContext(object_names=NAMES))
        assert np.isfinite(out["achiever/reward"]) and out["achiever/reward"] <= 0.0


def test_object_weight_weighs_only_the_cubes_positions():
    """Weight 3 on each cube's position (3 of its 7 numbers), 1 on the arm and the orientations."""
    assert goal_weights(29, 1.0) is None
    w = goal_weights(29, 3.0)
    assert w.shape == (29,) and torch.equal(w[:8], torch.ones(8))
    for base in (8, 15, 22):
        assert torch.equal(w[base:base + 3], torch.full((3,), 3.0)) and torch.equal(w[base + 3:base + 7], torch.ones(4))
    goal = torch.zeros(2, 29)
    cube_off, arm_off = goal.clone(), goal.clone()
    cube_off[:, 22] = 1.0  # the blue cube 1 unit off the goal
    arm_off[:, 0] = 1.0  # a joint 1 unit off
    d_cube, d_arm = observation_reward(cube_off[None], goal, w), observation_reward(arm_off[None], goal, w)
    assert torch.allclose(d_cube, 3.0 * d_arm)  # the same error costs three times as much on a cube
    assert torch.allclose(observation_reward(cube_off[None], goal), d_arm)  # and the same without weights


def test_object_weight_changes_the_achievers_reward():
    plain = smoke_agent(STATE, 0, "agent.achiever.reward=observation")
    a = plain.update_on(state_batch(), RewardContext(object_names=NAMES))  # before the next agent reseeds torch
    weighted = smoke_agent(STATE, 0, "agent.achiever.reward=observation", "agent.achiever.object_weight=3")
    b = weighted.update_on(state_batch(), RewardContext(object_names=NAMES))
    assert plain.goal_weight is None and weighted.goal_weight[8] == 3.0
    assert a["wm/loss"] == pytest.approx(b["wm/loss"])  # the same model step: the weight is the achiever's alone
    assert b["achiever/reward"] < a["achiever/reward"] <= 0.0  # cubes' errors now cost more


@pytest.mark.parametrize(("overrides", "match"), [
    (("agent.achiever.reward=observation", "agent.achiever.object_weight=0"), "must be positive"),
    (("agent.achiever.reward=temporal", "agent.achiever.object_weight=3"), "reward=observation"),
])
def test_object_weight_refuses_what_it_cannot_mean(overrides, match):
    with pytest.raises(ConfigError, match=match):
        smoke_agent(STATE, 0, *overrides)


def test_observation_reward_refuses_pixels():
    with pytest.raises(ConfigError, match="obs_mode=pixels"):
        smoke_agent(PIXELS, 0, "agent.achiever.reward=observation")


def test_unknown_goal_reward_names_the_choices():
    with pytest.raises(ConfigError, match="temporal, observation, cosine, max_cosine"):
        smoke_agent(STATE, 0, "agent.achiever.reward=euclid")


def test_reward_scale_std_reaches_the_explorer_and_survives_a_checkpoint(tmp_path):
    agent = smoke_agent(STATE, 0, "agent.explorer.reward_scale=std")
    ctx = RewardContext(object_names=NAMES)
    out = agent.update_on(state_batch(), ctx)
    scale = out["explorer/scale/disagreement"]
    assert np.isfinite(scale) and scale >= 0.1
    path = ckpt.save(tmp_path, 1, {"agent": agent.state_dict()})
    other = smoke_agent(STATE, 1, "agent.explorer.reward_scale=std")
    other.load_state_dict(ckpt.load(path)[1]["agent"])
    assert other.scales.std == agent.scales.std
    plain = smoke_agent(STATE, 0).update_on(state_batch(), ctx)
    assert not any(k.startswith("explorer/scale/") for k in plain)
