"""``agent.model.object_scale`` and ``orientation_scale``: the cubes' positions and quaternions scaled on their own."""

import pytest
import torch
from poel_agent_lexa.world_model import OBJECT_WIDTH, PROPRIO, WorldModel
from poel_trainer.run import resolve_config

from poel_core.errors import ConfigError


def _model(object_scale: float, **extra: float) -> WorldModel:
    cfg = resolve_config("lexa", "cpu")["agent"]["model"] | {"object_scale": object_scale} | extra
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


def test_orientation_scale_scales_only_the_quaternions():
    wm = _model(10.0, orientation_scale=1.0, state_scale=30.0)
    obs = {"proprio": torch.full((2, PROPRIO), 0.5), "objects": torch.rand(2, 3, OBJECT_WIDTH)}
    target = wm.target(obs)  # (2, 29)
    assert torch.allclose(target[:, :PROPRIO], obs["proprio"] * 30.0)
    cubes = target[:, PROPRIO:].reshape(2, 3, OBJECT_WIDTH)
    assert torch.allclose(cubes[..., :3], obs["objects"][..., :3] * 10.0)
    assert torch.allclose(cubes[..., 3:], obs["objects"][..., 3:] * 1.0)
    assert torch.allclose(wm.to_state(target)[:, PROPRIO:].reshape(2, 3, OBJECT_WIDTH), obs["objects"])


def test_the_default_object_scale_is_the_state_scale_and_old_checkpoints_load():
    old_cfg = {k: v for k, v in resolve_config("lexa", "cpu")["agent"]["model"].items()
               if k not in ("object_scale", "orientation_scale")}
    old = WorldModel("state", PROPRIO + 3 * OBJECT_WIDTH, 5, old_cfg)
    assert torch.all(old.scale == old.state_scale)
    new = _model(30.0)
    new.load_state_dict(old.state_dict())  # the scale is config, not a saved tensor
    assert "scale" not in old.state_dict()
    with pytest.raises(KeyError):
        WorldModel("state", PROPRIO, 5, {k: v for k, v in old_cfg.items() if k != "state_scale"})


@pytest.mark.parametrize("key", ["state_scale", "object_scale", "orientation_scale"])
def test_a_scale_that_is_not_positive_is_refused_with_the_key_named(key):
    with pytest.raises(ConfigError, match=f"agent.model.{key} must be positive"):
        cfg = resolve_config("lexa", "cpu")["agent"]["model"] | {key: 0.0}
        WorldModel("state", PROPRIO + 3 * OBJECT_WIDTH, 5, cfg)
