"""``agent.model.prior_recon``: the decoder's loss on the one-step prior, added to the world model's loss."""

import pytest
import torch
from poel_agent_lexa.rssm import RSSM
from poel_agent_lexa.world_model import OBJECT_WIDTH, PROPRIO, WorldModel
from poel_trainer.run import resolve_config

from poel_core.errors import ConfigError


def _model(prior_recon: float) -> WorldModel:
    torch.manual_seed(0)
    cfg = resolve_config("lexa", "cpu")["agent"]["model"] | {"prior_recon": prior_recon}
    return WorldModel("state", PROPRIO + 3 * OBJECT_WIDTH, 5, cfg)


def _batch(b: int = 3, t: int = 6) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(1)
    is_first = torch.zeros(b, t, dtype=torch.bool)
    is_first[:, 0] = True
    is_first[1, 3] = True  # an episode starts inside a window
    return {"proprio": torch.rand(b, t, PROPRIO, generator=g),
            "objects": torch.rand(b, t, 3, OBJECT_WIDTH, generator=g),
            "action": torch.rand(b, t, 5, generator=g) * 2 - 1, "is_first": is_first}


def test_the_default_is_lexas_loss_and_a_weight_adds_the_priors_decoder_loss():
    batch = _batch()
    base, weighted = _model(0.0), _model(2.0)
    weighted.load_state_dict(base.state_dict())
    torch.manual_seed(5)
    loss0, _, _, m0 = base.loss(batch)
    torch.manual_seed(5)  # the same posterior and prior draws
    loss2, _, _, m2 = weighted.loss(batch)
    assert "wm/prior_recon" not in m0
    assert m2["wm/prior_recon"] > 0
    assert loss2.item() == pytest.approx(loss0.item() + 2.0 * m2["wm/prior_recon"].item(), rel=1e-5)
    assert m2["wm/loss"].item() == pytest.approx(loss2.item())


def test_the_prior_loss_is_the_decoders_error_on_the_prior_over_steps_with_a_past():
    wm, batch = _model(1.0), _batch()
    with torch.no_grad():
        _, prior = wm.rssm.observe(wm.embed(batch), batch["action"], batch["is_first"])
        target = wm.target(batch)  # (B, T, 29)
        got = wm.prior_loss(prior, target, batch["is_first"])
        per_step = 0.5 * (wm.decoder(RSSM.feat(prior)) - target).pow(2).sum(-1)  # (B, T)
        expected = per_step[~batch["is_first"]].mean()
        changed = target.clone()
        changed[batch["is_first"]] += 100.0  # an episode's first step: the prior knows nothing there
        assert wm.prior_loss(prior, changed, batch["is_first"]) == pytest.approx(got.item())
    assert got.item() == pytest.approx(expected.item(), rel=1e-5)


def test_the_prior_loss_trains_the_transition_that_imagination_runs_on():
    """With the weight, the prior's own head (used only by imagination and the KL) gets the decoder's gradient."""
    batch = _batch()
    grads = {}
    for w in (0.0, 1.0):
        wm = _model(w)
        torch.manual_seed(5)
        wm.loss(batch)[0].backward()
        grads[w] = torch.cat([p.grad.flatten() for p in wm.rssm.img_out.parameters()])
    assert not torch.allclose(grads[0.0], grads[1.0])


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_a_negative_weight_is_refused_with_the_key_named(bad):
    with pytest.raises(ConfigError, match="agent.model.prior_recon must be 0 or more"):
        _model(bad)
