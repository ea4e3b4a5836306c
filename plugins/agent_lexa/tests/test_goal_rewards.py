"""The embedding goal rewards: where cosine is blind and max-cosine is not."""

from __future__ import annotations

import pytest
import torch
from poel_agent_lexa.achiever import cosine_reward, max_cosine_reward


def test_max_cosine_is_one_only_at_the_goal_and_sees_scale():
    torch.manual_seed(0)
    goal = torch.randn(5, 8)  # (N, E)
    scaled = (goal * torch.tensor([0.5, 0.8, 1.0, 1.3, 2.0])[:, None]).unsqueeze(0)  # (1, N, E)
    cos, maxcos = cosine_reward(scaled, goal), max_cosine_reward(scaled, goal)
    assert torch.allclose(cos, torch.ones_like(cos), atol=1e-6)  # plain cosine: every scale is "at the goal"
    expected = torch.tensor([0.5, 0.8, 1.0, 1 / 1.3, 0.5])  # min(s, 1/s)
    assert torch.allclose(maxcos[0], expected, atol=1e-5)
    other = torch.randn(3, 5, 8)  # (H, N, E)
    assert (max_cosine_reward(other, goal) <= cosine_reward(other, goal).abs() + 1e-6).all()
    assert (max_cosine_reward(other, goal) < 1).all()


def test_max_cosine_orders_states_that_cosine_ties():
    goal = torch.tensor([[1.0, 1.0]])
    near, far = torch.tensor([[[1.1, 1.1]]]), torch.tensor([[[3.0, 3.0]]])
    assert cosine_reward(near, goal).item() == pytest.approx(cosine_reward(far, goal).item())
    assert max_cosine_reward(near, goal).item() > max_cosine_reward(far, goal).item()
