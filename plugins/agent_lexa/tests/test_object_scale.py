"""``agent.model.object_scale``: the cubes' positions scaled on their own, quaternions and arm unchanged."""

import pytest
import torch
from poel_agent_lexa.world_model import OBJECT_WIDTH, PROPRIO, WorldModel
from poel_trainer.run import resolve_config


def _model(object_scale: float) -> WorldModel:
    cfg = resolve_config("lexa", "cpu")["agent"]["model"] | {"object_scale": object_scale}
    return WorldModel("state", PROPRIO + 3 * OBJECT_WIDTH, 5, cfg)


def test_object_scale_scales_only_the_cube_positions_and_to_state_inverts_it():
    wm = _model(30.0)
    obs = {"proprio": torch.full((2, PROPRIO), 0.5), "objects": torch.rand(2, 3, OBJECT_WIDTH)}
    target = wm.target(obs)  # (2, 29)
    assert torch.allclose(target[:, :PROPRIO], obs["proprio"] * wm.state_scale)
    cubes = target[:, PROPRIO:].reshape(2, 3, OBJECT_WIDTH)
    assert torch.allclose(cubes[..., :3], obs["objects"][..., :3] * 30.0)
    assert torch.allclose(cubes[..., 3:], obs["objects"][..., 3:] * wm.state_scale)
    assert torch.allclose(wm.to_state(target)[:, PROPRIO:].reshape(2, 3, OBJECT_WIDTH), obs["objects"])


def test_the_default_object_scale_is_the_state_scale_and_old_checkpoints_load():
    old_cfg = {k: v for k, v in resolve_config("lexa", "cpu")["agent"]["model"].items() if k != "object_scale"}
    old = WorldModel("state", PROPRIO + 3 * OBJECT_WIDTH, 5, old_cfg)
    assert torch.all(old.scale == old.state_scale)
    new = _model(30.0)
    new.load_state_dict(old.state_dict())  # the scale is config, not a saved tensor
    assert "scale" not in old.state_dict()
    with pytest.raises(KeyError):
        WorldModel("state", PROPRIO, 5, {k: v for k, v in old_cfg.items() if k != "state_scale"})
