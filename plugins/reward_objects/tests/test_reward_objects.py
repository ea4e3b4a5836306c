"""The object reward terms: labels at thresholds, heads that learn them, purpose columns, checkpoints."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from poel_reward_objects.change import EnvChange
from poel_reward_objects.purpose import PurposeHead
from poel_task_tabletop import thresholds as T
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.reward import RewardContext
from poel_core.testing import RewardConformance
from poel_core.testing.checks import REWARD_DIMS

NAMES = tuple(c.name for c in DEFAULT_SCENE.cubes)  # red, green, blue
START = np.array([c.position for c in DEFAULT_SCENE.cubes])  # (3, 3)


def batch(n: int = 128, t: int = 2, seed: int = 0, lift: bool = False) -> dict[str, np.ndarray]:
    """(B, T) states whose features are the positions themselves (a perfect world model)."""
    rng = np.random.default_rng(seed)
    objects = np.broadcast_to(START, (n, t, 3, 3)).copy()
    if lift:
        objects[..., 2] += rng.uniform(0.0, 0.1, size=(n, t, 3))
    objects[..., :2] += rng.normal(0, 0.03, size=(n, t, 3, 2))
    which = rng.integers(0, 3, size=(n, t))
    ee = objects[np.arange(n)[:, None], np.arange(t)[None], which] + rng.normal(0, 0.12, size=(n, t, 3))
    features = np.concatenate([ee, objects.reshape(n, t, 9)], -1).astype(np.float32)  # (B, T, 12)
    return {
        "features": features,
        "ee_position": ee.astype(np.float32),
        "object_positions": objects.astype(np.float32),
        "initial_heights": np.broadcast_to(START[:, 2], (n, t, 3)).astype(np.float32),
        "initial_positions": np.broadcast_to(START, (n, t, 3, 3)).astype(np.float32),
    }


def ctx(*relevant: str) -> RewardContext:
    return RewardContext(relevant=relevant, object_names=NAMES)


def train(term, data, steps=400):
    for _ in range(steps):
        term.train_step(data, ctx("blue_cube"))
    return term


def test_targets_use_the_core_thresholds():
    head = PurposeHead("purpose_proximity", feature_dim=12)
    data = batch(4, 1)
    data["ee_position"][0, 0] = data["object_positions"][0, 0, 2] + np.array([T.PROXIMITY_RADIUS - 1e-4, 0, 0])
    data["ee_position"][1, 0] = data["object_positions"][1, 0, 2] + np.array([T.PROXIMITY_RADIUS + 1e-4, 0, 0])
    y = head.targets(data)
    assert y[0, 0, 2] and not y[1, 0, 2]
    lift = PurposeHead("purpose_lifting", feature_dim=12)
    data["object_positions"][2, 0, 1, 2] = START[1, 2] + T.LIFT_HEIGHT + 1e-4
    data["object_positions"][3, 0, 1, 2] = START[1, 2] + T.LIFT_HEIGHT - 1e-4
    y = lift.targets(data)
    assert y[2, 0, 1] and not y[3, 0, 1]


@pytest.mark.parametrize("name,lift", [("purpose_proximity", False), ("purpose_lifting", True)])
def test_head_learns_its_label(name, lift):
    torch.manual_seed(0)
    head = train(PurposeHead(name, feature_dim=12, units=64, lr=3e-3), batch(lift=lift), steps=200)
    test = batch(512, 1, seed=1, lift=lift)
    y = head.targets(test)  # (512, 1, 3)
    got = np.asarray(head({"features": test["features"]}, ctx("blue_cube")))  # (512, 1)
    accuracy = (got == y[..., 2]).mean()
    assert accuracy > 0.9, f"{name} head accuracy {accuracy:.2f} on held-out states"


def test_reward_only_counts_relevant_objects():
    torch.manual_seed(0)
    head = train(PurposeHead("purpose_proximity", feature_dim=12, units=64, lr=3e-3), batch(), steps=200)
    test = batch(512, 1, seed=2)
    y = head.targets(test)[:, 0]  # (512, 3)
    only_red = y[:, 0] & ~y[:, 2]
    assert only_red.sum() > 10
    blue = np.asarray(head({"features": test["features"]}, ctx("blue_cube")))[:, 0]
    red = np.asarray(head({"features": test["features"]}, ctx("red_cube")))[:, 0]
    assert blue[only_red].mean() < 0.2 and red[only_red].mean() > 0.8
    none = np.asarray(head({"features": test["features"]}, ctx()))
    assert not none.any(), "with no purpose the term must give nothing"


def test_imagination_shape_and_binary():
    head = PurposeHead("purpose_lifting", feature_dim=12)
    r = head({"features": torch.zeros(15, 7, 12)}, ctx("blue_cube", "green_cube"))
    assert r.shape == (15, 7) and set(r.unique().tolist()) <= {0.0, 1.0}


def test_env_change_learns_displacement_and_is_differentiable():
    torch.manual_seed(0)
    term = EnvChange(feature_dim=12, units=64, lr=3e-3)
    data = batch(lift=True)
    for _ in range(200):
        term.train_step(data, ctx())
    test = batch(256, 1, seed=3, lift=True)
    truth = term.targets(test).sum(-1)[:, 0]
    feats = torch.tensor(test["features"], requires_grad=True)
    pred = term({"features": feats}, ctx())
    pred.sum().backward()
    assert feats.grad is not None and feats.grad.abs().sum() > 0
    err = np.abs(pred.detach().numpy()[:, 0] - np.minimum(truth, term.cap))
    assert np.median(err) < 0.03, f"median displacement error {np.median(err):.3f} m"


def test_env_change_needs_initial_positions():
    term = EnvChange(feature_dim=12)
    data = batch(4, 2)
    del data["initial_positions"]
    with pytest.raises(KeyError, match="initial_positions"):
        term.train_step(data, ctx())


@pytest.mark.parametrize("make", [lambda: PurposeHead("purpose_proximity", feature_dim=12),
                                  lambda: EnvChange(feature_dim=12)])
def test_checkpoint_roundtrip_exact(make):
    torch.manual_seed(0)
    a = make()
    train(a, batch(32, 2), steps=3)
    b = make()
    b.restore(a.checkpoint())
    x = torch.randn(5, 12)
    assert torch.equal(a.forward(x), b.forward(x))
    data = batch(32, 2, seed=9)
    a.train_step(data, ctx("blue_cube"))
    b.train_step(data, ctx("blue_cube"))
    assert torch.allclose(a.forward(x), b.forward(x), atol=1e-6), "optimiser state must round-trip too"


def test_unknown_head_name():
    with pytest.raises(ValueError, match="unknown purpose head"):
        PurposeHead("purpose_spinning", feature_dim=12)


class TestProximityConformance(RewardConformance):
    capabilities = {"binary", "learned", "torch"}

    @pytest.fixture
    def reward_term(self):
        return PurposeHead("purpose_proximity", lr=1e-2, **REWARD_DIMS)


class TestLiftingConformance(RewardConformance):
    capabilities = {"binary", "learned", "torch"}

    @pytest.fixture
    def reward_term(self):
        return PurposeHead("purpose_lifting", lr=1e-2, **REWARD_DIMS)


class TestEnvChangeConformance(RewardConformance):
    capabilities = {"learned", "torch", "differentiable"}

    @pytest.fixture
    def reward_term(self):
        return EnvChange(**REWARD_DIMS)


def test_train_step_logs_each_objects_label_rate():
    data = batch(64, 2)
    data["ee_position"][:] = data["object_positions"][:, :, 1]  # the gripper on the green cube everywhere
    stats = PurposeHead("purpose_proximity", feature_dim=12).train_step(data, ctx("blue_cube"))
    assert stats["purpose_proximity/positive_rate/green_cube"] == 1.0
    rates = [stats[f"purpose_proximity/positive_rate/{n}"] for n in NAMES]
    assert stats["purpose_proximity/positive_rate"] == pytest.approx(np.mean(rates), abs=1e-6)
    assert "purpose_proximity/positive_rate/red_cube" not in PurposeHead("purpose_proximity", feature_dim=12) \
        .train_step(data, RewardContext())  # no object names: no per-object keys
