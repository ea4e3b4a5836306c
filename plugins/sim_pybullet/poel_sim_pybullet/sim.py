"""The PyBullet backend of the :class:`poel_core.simulator.Simulator` protocol.

One DIRECT (headless) client per instance, so several simulators can live
in one process. ``reset`` restores a snapshot taken right after building
(contacts and solver caches included), which makes episodes bit-for-bit
repeatable; ground truth is cached between physics steps because the
environment reads it several times per step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from poel_task_tabletop import kinematics
from poel_task_tabletop.scene import DEFAULT_SCENE, Scene

from poel_core.errors import ConfigError
from poel_core.records import CameraParams, Frame
from poel_core.state import ObjectPose, SimState

from . import gripper
from ._pybullet import p
from .build import ROBOT_SDF, build_scene, yaw_quat
from .camera import CameraMatrices, camera_matrices
from .lowpoly import lowpoly_robot_sdf

ARM_FORCE = 300.0  # N m, the iiwa's joint effort in the SDF
ARM_POSITION_GAIN = 0.3
ARM_VELOCITY_GAIN = 1.0
VISUALS = ("lowpoly", "full")
FAR = 50.0  # m: where reset parks the cubes for a moment, out of reach of every other body


def _robot_sdf(visual: str) -> str:
    if visual == "lowpoly":
        try:
            return str(lowpoly_robot_sdf())
        except OSError:  # no writable cache: render the original meshes, only slower
            pass
    return ROBOT_SDF


class PyBulletSim:
    """The POEL tabletop in PyBullet.

    Options: ``solver_iterations`` (PyBullet's default is 50; fewer is faster
    but lets grasped cubes slip); ``visual`` ``"lowpoly"`` (default: the
    arm's visual meshes simplified for fast small frames, see
    :mod:`.lowpoly`) or ``"full"`` (the original meshes, for large renders).
    """

    def __init__(self, scene: Scene = DEFAULT_SCENE, solver_iterations: int = 50, visual: str = "lowpoly") -> None:
        if visual not in VISUALS:
            raise ConfigError(f"unknown visual {visual!r}", f"choose one of: {', '.join(VISUALS)}")
        self.scene = scene
        self._client = p.connect(p.DIRECT)
        if self._client < 0:
            raise ConfigError("could not start a PyBullet physics client", "check the pybullet installation")
        c = self._client
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        p.setTimeStep(1.0 / scene.physics_hz, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations), deterministicOverlappingPairs=1,
                                    physicsClientId=c)
        self.bodies = build_scene(scene, c, _robot_sdf(visual))
        self._robot = self.bodies.robot
        self._arm = list(range(scene.robot.joint_count))
        self._objects = {**self.bodies.cubes, **self.bodies.boxes}
        self._names = [o.name for o in scene.objects]  # segmentation id i -> self._names[i]
        self._seg_lut = self._segmentation_lut()
        self._cameras: dict[tuple[int, int], CameraMatrices] = {}
        self._state: SimState | None = None
        self._teleport(np.array(scene.robot.home, dtype=float), scene.robot.gripper_open)
        for name, body in self.bodies.cubes.items():
            cube = scene.cube(name)
            p.resetBasePositionAndOrientation(body, cube.position, yaw_quat(cube.yaw), physicsClientId=c)
        self._snapshot = p.saveState(physicsClientId=c)

    # ------------------------------------------------------------------ protocol
    def reset(self, seed: int | None = None) -> SimState:
        """Home pose, objects at their scene poses; ``seed`` is unused (the start is fixed).

        The same actions after any reset give the same episode, whatever ran
        before: the contacts of the previous episode are forgotten first.
        """
        self._forget_contacts()
        p.restoreState(self._snapshot, physicsClientId=self._client)
        self.control(np.array(self.scene.robot.home, dtype=float), self.scene.robot.gripper_open)
        self._state = None
        return self.get_state()

    def get_state(self) -> SimState:
        if self._state is None:
            self._state = self._read_state()
        return self._state.copy()

    def set_state(self, state: SimState) -> None:
        """Teleport joints, gripper and every object in ``state``; motors then hold that pose."""
        joints = np.asarray(state.joints, dtype=float)
        self._teleport(joints, float(state.gripper))
        for name, pose in state.objects.items():
            if name in self.bodies.cubes:
                self.set_object_pose(name, pose.position, pose.quat)
        self.control(joints, float(state.gripper))
        self._state = None

    def set_object_pose(self, name: str, position: Sequence[float], quat: Sequence[float]) -> None:
        if name not in self.bodies.cubes:
            raise ConfigError(f"no movable object {name!r}", f"choose one of: {', '.join(self.bodies.cubes)}")
        body = self.bodies.cubes[name]
        c = self._client
        p.resetBasePositionAndOrientation(body, [float(x) for x in position], [float(x) for x in quat],
                                          physicsClientId=c)
        p.resetBaseVelocity(body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)
        self._state = None

    def control(self, joint_targets: np.ndarray, gripper_closure: float) -> None:
        c = self._client
        n = len(self._arm)
        p.setJointMotorControlArray(
            self._robot, self._arm, p.POSITION_CONTROL, targetPositions=[float(x) for x in joint_targets],
            forces=[ARM_FORCE] * n, positionGains=[ARM_POSITION_GAIN] * n, velocityGains=[ARM_VELOCITY_GAIN] * n,
            physicsClientId=c,
        )
        joints, targets, forces = gripper.targets(gripper_closure)
        p.setJointMotorControlArray(self._robot, joints, p.POSITION_CONTROL, targetPositions=targets, forces=forces,
                                    physicsClientId=c)

    def step(self, n: int = 1) -> None:
        c = self._client
        for _ in range(int(n)):
            p.stepSimulation(physicsClientId=c)
        self._state = None

    def camera(self, width: int | None = None, height: int | None = None) -> CameraParams:
        return self._camera(width, height).params

    def render(
        self, width: int | None = None, height: int | None = None, depth: bool = False, segmentation: bool = False
    ) -> Frame:
        """RGB (H, W, 3) uint8, optional depth (H, W) metres and segmentation (H, W) scene ids."""
        cam = self._camera(width, height)
        w, h = cam.params.width, cam.params.height
        flags = 0 if segmentation else p.ER_NO_SEGMENTATION_MASK
        _, _, rgba, zbuf, seg = p.getCameraImage(
            w, h, cam.view, cam.projection, renderer=p.ER_TINY_RENDERER, flags=flags, shadow=0,
            physicsClientId=self._client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()  # (H, W, 3)
        frame = Frame(rgb, cam.params)
        if depth:
            frame.depth = cam.depth_metres(np.asarray(zbuf, dtype=np.float64).reshape(h, w))  # (H, W)
        if segmentation:
            raw = np.asarray(seg, dtype=np.int64).reshape(h, w)  # body uid per pixel, -1 background
            frame.segmentation = self._seg_lut[np.clip(raw, -1, len(self._seg_lut) - 2) + 1]  # (H, W) int32
            frame.seg_ids = dict(enumerate(self._names))
        return frame

    def close(self) -> None:
        if self._client is not None and p.isConnected(self._client):
            p.disconnect(self._client)
        self._client = None

    def __del__(self) -> None:  # a forgotten close() must not leak a physics server
        try:
            self.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ helpers
    @property
    def client(self) -> int:
        """The PyBullet client id (for tools that need raw access)."""
        return self._client

    def _camera(self, width: int | None, height: int | None) -> CameraMatrices:
        spec = self.scene.camera
        key = (int(width or spec.width), int(height or spec.height))
        if key not in self._cameras:
            self._cameras[key] = camera_matrices(spec, *key)
        return self._cameras[key]

    def _segmentation_lut(self) -> np.ndarray:
        """Lookup (max uid + 2,) int32: PyBullet body uid + 1 -> scene object index, -1 for the rest."""
        uids = [*self._objects.values(), self.bodies.table, self._robot]
        lut = np.full(max(uids) + 2, -1, dtype=np.int32)
        for index, name in enumerate(self._names):
            lut[self._objects[name] + 1] = index
        return lut

    def _forget_contacts(self) -> None:
        """Drop Bullet's cached contact manifolds, which ``restoreState`` keeps.

        Why: the solver warm-starts from the contact points it cached in the
        previous step, and restoring a snapshot restores bodies, not that
        cache. An episode that ended with the gripper on a cube then starts
        the next one with stale contacts, and the same scripted push ends up
        to 1.4 cm apart from one reset to the next. Moving every cube out of
        reach of everything and running collision detection once empties the
        cache; the snapshot then puts the bodies back.
        """
        c = self._client
        for i, body in enumerate(self.bodies.cubes.values()):
            p.resetBasePositionAndOrientation(body, (FAR + i, FAR, FAR), (0.0, 0.0, 0.0, 1.0), physicsClientId=c)
        for j in range(p.getNumJoints(self._robot, physicsClientId=c)):
            p.resetJointState(self._robot, j, 0.0, 0.0, physicsClientId=c)  # the arm upright, touching nothing
        p.performCollisionDetection(physicsClientId=c)

    def _teleport(self, joints: np.ndarray, closure: float) -> None:
        c, r = self._client, self._robot
        for j, q in zip(self._arm, joints, strict=True):
            p.resetJointState(r, j, float(q), 0.0, physicsClientId=c)
        idx, targets, _ = gripper.targets(closure)
        for j, q in zip(idx, targets, strict=True):
            p.resetJointState(r, j, q, 0.0, physicsClientId=c)
        self._state = None

    def _read_state(self) -> SimState:
        c, r = self._client, self._robot
        states = p.getJointStates(r, [*self._arm, gripper.LEFT, gripper.RIGHT], physicsClientId=c)
        q = np.array([s[0] for s in states])
        joints = q[: len(self._arm)]  # (7,)
        closure = gripper.angle_to_closure(q[-2], q[-1])
        ee, _ = kinematics.forward(joints)
        objects = {}
        for name, body in self.bodies.cubes.items():
            pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=c)
            objects[name] = ObjectPose(np.array(pos), np.array(quat))
        for box in self.scene.boxes:  # static: their scene pose is their pose
            objects[box.name] = ObjectPose(np.array(box.position, dtype=float), np.array([0.0, 0.0, 0.0, 1.0]))
        return SimState(joints, closure, ee, objects)
