"""``recon_parts``: the reconstruction loss split by the state vector's groups, in nats and metres."""

import torch
from poel_agent_lexa.recon_parts import recon_parts
from poel_agent_lexa.world_model import OBJECT_WIDTH, PROPRIO, WorldModel
from poel_trainer.run import resolve_config


def _batch(b: int = 4, t: int = 6) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    is_first = torch.zeros(b, t, dtype=torch.bool)
    is_first[:, 0] = True
    return {"proprio": torch.rand(b, t, PROPRIO, generator=g),
            "objects": torch.rand(b, t, 3, OBJECT_WIDTH, generator=g),
            "action": torch.rand(b, t, 5, generator=g) * 2 - 1, "is_first": is_first}


def _model(**model: float) -> WorldModel:
    torch.manual_seed(0)
    return WorldModel("state", PROPRIO + 3 * OBJECT_WIDTH, 5, resolve_config("lexa", "cpu")["agent"]["model"] | model)


def test_the_parts_add_up_to_the_loss_the_model_trains_on():
    wm, batch = _model(), _batch()
    torch.manual_seed(1)
    parts = recon_parts(wm, batch)
    torch.manual_seed(1)  # the same posterior sample
    with torch.no_grad():
        _, _, _, metrics = wm.loss(batch)
    total = parts["arm_nats"] + parts["cube_position_nats"] + parts["cube_orientation_nats"]
    assert abs(total - float(metrics["wm/recon"])) < 1e-3 * float(metrics["wm/recon"])


def test_a_smaller_orientation_scale_shrinks_the_orientation_nats_and_errors_stay_in_metres():
    batch = _batch()
    torch.manual_seed(1)
    at10 = recon_parts(_model(), batch)
    torch.manual_seed(1)
    at1 = recon_parts(_model(orientation_scale=1.0), batch)
    assert at1["cube_orientation_nats"] < at10["cube_orientation_nats"] / 10
    # an untrained decoder's output is near 0 in either space, so the raw error grows with 1 / scale
    assert at1["cube_orientation_error"] > at10["cube_orientation_error"]
    assert set(at1) == {f"{g}_{k}" for g in ("arm", "cube_position", "cube_orientation") for k in ("nats", "error")}
