"""Ground-truth simulator state, the input of every success and label function."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np


@dataclass
class ObjectPose:
    """Pose of one object: position (3,) in metres and quaternion (4,) as x, y, z, w."""

    position: np.ndarray  # (3,)
    quat: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    def copy(self) -> ObjectPose:
        return ObjectPose(np.array(self.position, dtype=float), np.array(self.quat, dtype=float))


@dataclass
class SimState:
    """Ground truth at one instant: joints (7,) rad, gripper closure (0 open), ee_position (3,), object poses."""

    joints: np.ndarray  # (7,)
    gripper: float
    ee_position: np.ndarray  # (3,)
    objects: dict[str, ObjectPose]

    def position(self, name: str) -> np.ndarray:
        """World position (3,) of an object."""
        try:
            return self.objects[name].position
        except KeyError:
            raise KeyError(f"no object {name!r} in the state; objects: {sorted(self.objects)}") from None

    def copy(self) -> SimState:
        return SimState(np.array(self.joints, dtype=float), float(self.gripper),
                        np.array(self.ee_position, dtype=float), {k: v.copy() for k, v in self.objects.items()})

    def to_dict(self) -> dict:
        """Plain JSON: joints, gripper, ee_position and per-object position and quat as lists of floats."""
        return {"joints": [float(x) for x in self.joints], "gripper": float(self.gripper),
                "ee_position": [float(x) for x in self.ee_position],
                "objects": {k: {"position": [float(x) for x in v.position], "quat": [float(x) for x in v.quat]}
                            for k, v in self.objects.items()}}

    @classmethod
    def from_dict(cls, data: Mapping) -> SimState:
        return cls(np.asarray(data["joints"], dtype=float), float(data["gripper"]),
                   np.asarray(data["ee_position"], dtype=float),
                   {k: ObjectPose(np.asarray(v["position"], dtype=float), np.asarray(v["quat"], dtype=float))
                    for k, v in data["objects"].items()})
