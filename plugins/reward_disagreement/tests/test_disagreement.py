"""The disagreement term: conformance, and novelty is what it rewards."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from poel_core.registry import get_registry
from poel_core.testing import RewardConformance
from poel_core.testing.checks import REWARD_DIMS


def make(**options):
    torch.manual_seed(0)
    return get_registry().create("reward", "disagreement", **REWARD_DIMS, heads=5, units=32, layers=2, **options)


class TestDisagreementConformance(RewardConformance):
    capabilities = {"learned", "differentiable", "torch"}

    @pytest.fixture
    def reward_term(self):
        return make()


def test_disagreement_is_higher_on_states_never_trained_on():
    term = make(lr=3e-3)
    rng = np.random.default_rng(0)
    # trained region: features near +1 with a deterministic next-stoch target
    feat = (1.0 + 0.1 * rng.normal(size=(16, 9, 16))).astype(np.float32)
    stoch = np.tanh(feat[..., :8] * 2.0).astype(np.float32)
    batch = {"features": feat, "stoch": stoch, "action": np.zeros((16, 9, 5), np.float32)}
    for _ in range(300):
        term.train_step(batch, None)
    seen = term({"features": feat[:, :-1].reshape(-1, 16)}, None)
    unseen = term({"features": (-3.0 + 0.1 * rng.normal(size=(128, 16))).astype(np.float32)}, None)
    assert np.median(unseen) > np.median(seen) + 0.5, (np.median(seen), np.median(unseen))


def test_ensemble_loss_falls_on_a_fixed_batch():
    term = make(lr=3e-3)
    rng = np.random.default_rng(1)
    batch = {"features": rng.normal(size=(4, 10, 16)).astype(np.float32),
             "stoch": rng.normal(size=(4, 10, 8)).astype(np.float32)}
    first = term.train_step(batch, None)["disagreement/loss"]
    for _ in range(300):
        last = term.train_step(batch, None)["disagreement/loss"]
    assert last < 0.3 * first, (first, last)


def test_stacked_heads_equal_separate_linear_layers():
    term = make()
    net = term.net
    x = torch.randn(7, 16)
    out = net(x)  # (K, 7, 8)
    for k in range(net.k):
        h = x
        for i, (w, b) in enumerate(zip(net.weights, net.biases, strict=True)):
            h = h @ w[k] + b[k]
            if i < len(net.weights) - 1:
                h = torch.nn.functional.elu(h)
        torch.testing.assert_close(out[k], h)
