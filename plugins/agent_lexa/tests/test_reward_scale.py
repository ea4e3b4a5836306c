"""The explorer's terms on a common scale: each over its running standard deviation, never over less than the floor."""

from __future__ import annotations

import pytest
import torch
from poel_agent_lexa.reward_scale import TermScales

from poel_core.errors import ConfigError


def terms(seed: int = 0) -> dict[str, torch.Tensor]:
    """A wide log-std term and a sparse 0/1 term, (H, N) = (15, 200)."""
    g = torch.Generator().manual_seed(seed)
    wide = -3.0 + 1.5 * torch.randn(15, 200, generator=g)
    sparse = (torch.rand(15, 200, generator=g) < 0.1).float()
    return {"disagreement": wide, "purpose_proximity": sparse}


def test_none_leaves_the_terms_as_they_are():
    scales = TermScales(["disagreement", "purpose_proximity"], "none")
    values = terms()
    out = scales.apply(values)
    assert all(torch.equal(out[k], values[k]) for k in values)
    assert scales.metrics() == {}


def test_std_puts_every_term_at_unit_spread():
    scales = TermScales(["disagreement", "purpose_proximity"], "std", floor=1e-3)
    out = scales.apply(terms())
    for name, value in out.items():
        assert value.std().item() == pytest.approx(1.0, rel=1e-5), name
    m = scales.metrics()
    assert m["scale/disagreement"] == pytest.approx(1.5, rel=0.05)
    assert m["scale/purpose_proximity"] == pytest.approx(0.3, rel=0.1)


def test_the_scale_is_a_moving_average_over_updates():
    scales = TermScales(["disagreement", "purpose_proximity"], "std", decay=0.9, floor=1e-3)
    first = terms(0)
    scales.apply(first)
    doubled = {k: 2 * v for k, v in terms(1).items()}
    scales.apply(doubled)
    expect = 0.9 * first["disagreement"].std().item() + 0.1 * doubled["disagreement"].std().item()
    assert scales.std["disagreement"] == pytest.approx(expect, rel=1e-5)


def test_a_barely_firing_term_is_amplified_at_most_one_over_the_floor():
    scales = TermScales(["purpose_proximity"], "std", floor=0.1)
    once = torch.zeros(15, 200)
    once[3, 7] = 1.0  # one firing in 3,000 states: std 0.018
    out = scales.apply({"purpose_proximity": once})
    assert out["purpose_proximity"].max().item() == pytest.approx(10.0)
    never = scales.apply({"purpose_proximity": torch.zeros(15, 200)})
    assert never["purpose_proximity"].abs().max().item() == 0.0


def test_the_gradient_keeps_its_direction():
    scales = TermScales(["disagreement"], "std")
    x = torch.randn(15, 200, requires_grad=True)
    scales.apply({"disagreement": 3.0 * x})["disagreement"].sum().backward()
    grad = x.grad
    assert torch.allclose(grad, torch.full_like(grad, grad[0, 0].item()))
    assert grad[0, 0].item() > 0


def test_state_round_trip():
    a = TermScales(["disagreement", "purpose_proximity"], "std")
    a.apply(terms())
    b = TermScales(["disagreement", "purpose_proximity"], "std")
    b.load_state_dict(a.state_dict())
    assert b.std == a.std
    x, y = a.apply(terms(2)), b.apply(terms(2))
    assert all(torch.equal(x[k], y[k]) for k in x)


@pytest.mark.parametrize(("mode", "decay", "floor", "word"), [("percentile", 0.99, 0.1, "reward_scale "),
                                                                ("std", 1.0, 0.1, "reward_scale_decay"),
                                                                ("std", 0.99, 0.0, "reward_scale_floor")])
def test_bad_settings_name_the_key(mode, decay, floor, word):
    with pytest.raises(ConfigError, match=word):
        TermScales(["disagreement"], mode, decay, floor)
