"""Config overrides: typed values and unknown-key errors with a fix."""

from __future__ import annotations

import pytest

from poel_core.config import apply_overrides, flatten
from poel_core.errors import ConfigError

BASE = {"train": {"steps": 100, "lr": 3e-4, "bf16": False}, "env": {"sim": "pybullet", "objects": ["a"]}}


def test_overrides_are_typed():
    out = apply_overrides(BASE, ["train.steps=5", "train.lr=0.001", "train.bf16=true", "env.sim=mujoco",
                                 "env.objects=a,b"])
    assert out["train"] == {"steps": 5, "lr": 0.001, "bf16": True}
    assert out["env"] == {"sim": "mujoco", "objects": ["a", "b"]}
    assert BASE["train"]["steps"] == 100  # the input is not mutated


def test_unknown_key_suggests_closest():
    with pytest.raises(ConfigError) as err:
        apply_overrides(BASE, ["train.step=5"])
    assert "unknown config key 'train.step'" in str(err.value) and "train.steps" in err.value.hint


@pytest.mark.parametrize("item,match", [("train.steps=abc", "expects a number"),
                                        ("train.bf16=maybe", "expects true/false"),
                                        ("train.steps", "not key=value")])
def test_bad_values(item, match):
    with pytest.raises(ConfigError, match=match):
        apply_overrides(BASE, [item])


def test_flatten():
    assert flatten(BASE)["train.lr"] == 3e-4
