"""The MuJoCo backend of the :class:`poel_core.simulator.Simulator` protocol.

The model is compiled from MJCF generated out of the scene data
(:mod:`.mjcf`). Joint and gripper commands go to position actuators; state
is read from ``qpos`` and the end-effector site. Rendering uses MuJoCo's
offscreen renderer on the fixed scene camera, one renderer per image size,
with segmentation mapped from geoms to scene-object indices.
"""

from __future__ import annotations

import atexit
import weakref
from collections.abc import Sequence

from . import gl

gl.select()  # MUJOCO_GL must be set before mujoco is first imported
gl.load_llvm_users_first()  # before mujoco loads OSMesa (at import) or EGL's Mesa (at the first context)

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from poel_task_tabletop.scene import DEFAULT_SCENE, Scene  # noqa: E402

from poel_core.errors import ConfigError, PoelError  # noqa: E402
from poel_core.records import CameraParams, Frame  # noqa: E402
from poel_core.state import ObjectPose, SimState  # noqa: E402

from .camera import camera_params  # noqa: E402
from .mjcf import GRIPPER, MAX_RENDER_SIZE, build_mjcf, scene_geom_names  # noqa: E402

_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
_LIVE: weakref.WeakSet[MujocoSimulator] = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    """Free GL contexts while the interpreter still works (OSMesa's free fails during teardown)."""
    for sim in list(_LIVE):
        sim.close()


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.array([wxyz[1], wxyz[2], wxyz[3], wxyz[0]], dtype=float)


def _wxyz(xyzw: Sequence[float]) -> np.ndarray:
    q = np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]], dtype=float)
    return q / np.linalg.norm(q)


class MujocoSimulator:
    """The POEL tabletop in MuJoCo; one model and data per instance."""

    def __init__(self, scene: Scene = DEFAULT_SCENE) -> None:
        self.scene = scene
        self.xml = build_mjcf(scene)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        n = scene.robot.joint_count
        self._arm_q = np.array([m.jnt_qposadr[m.joint(f"joint{i + 1}").id] for i in range(n)])
        self._arm_v = np.array([m.jnt_dofadr[m.joint(f"joint{i + 1}").id] for i in range(n)])
        self._arm_u = np.array([m.actuator(f"joint{i + 1}").id for i in range(n)])
        fingers = [m.joint(f"finger_{s}").id for s in ("left", "right")]
        self._finger_q = np.array([m.jnt_qposadr[j] for j in fingers])
        self._finger_v = np.array([m.jnt_dofadr[j] for j in fingers])
        self._finger_u = np.array([m.actuator(f"finger_{s}").id for s in ("left", "right")])
        self._cube_q = {c.name: int(m.jnt_qposadr[m.joint(c.name).id]) for c in scene.cubes}
        self._cube_v = {c.name: int(m.jnt_dofadr[m.joint(c.name).id]) for c in scene.cubes}
        self._ee_site = m.site("ee").id
        self._lo = np.array([lim[0] for lim in scene.robot.joint_limits])
        self._hi = np.array([lim[1] for lim in scene.robot.joint_limits])
        self._names = [o.name for o in scene.objects]  # segmentation id i -> self._names[i]
        self._seg_lut = np.full(m.ngeom + 1, -1, dtype=np.int32)  # geom id + 1 -> scene object index
        for index, name in enumerate(self._names):
            for geom in scene_geom_names(scene)[name]:
                self._seg_lut[m.geom(geom).id + 1] = index
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        _LIVE.add(self)
        self.reset()

    # ------------------------------------------------------------------ protocol
    def reset(self, seed: int | None = None) -> SimState:
        """Home pose, gripper open, cubes at their scene poses; ``seed`` is unused (the start is fixed)."""
        mujoco.mj_resetData(self.model, self.data)
        robot = self.scene.robot
        home = np.array(robot.home, dtype=float)
        self._write_robot(home, robot.gripper_open)
        for cube in self.scene.cubes:
            yaw = cube.yaw
            self._write_object(cube.name, cube.position, (0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)))
        self.control(home, robot.gripper_open)
        mujoco.mj_forward(self.model, self.data)
        return self.get_state()

    def get_state(self) -> SimState:
        d = self.data
        joints = np.array(d.qpos[self._arm_q], dtype=float)  # (7,)
        closure = float(np.clip(np.mean(d.qpos[self._finger_q]) / GRIPPER.travel, 0.0, 1.0))
        objects = {}
        for cube in self.scene.cubes:
            a = self._cube_q[cube.name]
            objects[cube.name] = ObjectPose(np.array(d.qpos[a : a + 3], dtype=float), _xyzw(d.qpos[a + 3 : a + 7]))
        for box in self.scene.boxes:  # static: their scene pose is their pose
            objects[box.name] = ObjectPose(np.array(box.position, dtype=float), _IDENTITY.copy())
        return SimState(joints, closure, np.array(d.site_xpos[self._ee_site], dtype=float), objects)

    def set_state(self, state: SimState) -> None:
        """Teleport joints, gripper and cubes (velocities zeroed); the actuators then hold that pose."""
        joints = np.asarray(state.joints, dtype=float)
        self._write_robot(joints, float(state.gripper))
        for name, pose in state.objects.items():
            if name in self._cube_q:
                self._write_object(name, pose.position, pose.quat)
            elif name not in self._names:
                raise ConfigError(f"no object {name!r} in the scene", f"objects: {', '.join(self._names)}")
        self.control(joints, float(state.gripper))
        mujoco.mj_forward(self.model, self.data)

    def set_object_pose(self, name: str, position: Sequence[float], quat: Sequence[float]) -> None:
        if name not in self._cube_q:
            raise ConfigError(f"no movable object {name!r}", f"choose one of: {', '.join(self._cube_q)}")
        self._write_object(name, position, quat)
        mujoco.mj_forward(self.model, self.data)

    def control(self, joint_targets: np.ndarray, gripper: float) -> None:
        ctrl = self.data.ctrl
        ctrl[self._arm_u] = np.clip(np.asarray(joint_targets, dtype=float), self._lo, self._hi)
        ctrl[self._finger_u] = float(np.clip(gripper, 0.0, 1.0)) * GRIPPER.travel

    def step(self, n: int = 1) -> None:
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=int(n))
            mujoco.mj_kinematics(self.model, self.data)  # site and body poses of the new qpos

    def camera(self, width: int | None = None, height: int | None = None) -> CameraParams:
        return camera_params(self.scene.camera, width, height)

    def render(
        self, width: int | None = None, height: int | None = None, depth: bool = False, segmentation: bool = False
    ) -> Frame:
        """RGB (H, W, 3) uint8, optional depth (H, W) metres along the camera z and segmentation (H, W)."""
        params = self.camera(width, height)
        renderer = self._renderer(params.width, params.height)
        renderer.update_scene(self.data, camera="scene")
        frame = Frame(renderer.render().copy(), params)  # (H, W, 3)
        if depth:
            renderer.enable_depth_rendering()
            frame.depth = renderer.render().astype(np.float32)  # (H, W)
            renderer.disable_depth_rendering()
        if segmentation:
            renderer.enable_segmentation_rendering()
            raw = renderer.render()  # (H, W, 2): object id, object type; -1 for background
            renderer.disable_segmentation_rendering()
            geom = np.where(raw[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), raw[..., 0], -1)
            frame.segmentation = self._seg_lut[geom + 1]  # (H, W) int32
            frame.seg_ids = dict(enumerate(self._names))
        return frame

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    # ------------------------------------------------------------------ helpers
    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            if max(width, height) > MAX_RENDER_SIZE:
                raise ConfigError(
                    f"image size {width}x{height} is larger than MuJoCo's offscreen buffer",
                    f"render at most {MAX_RENDER_SIZE}x{MAX_RENDER_SIZE}",
                )
            problem = gl.unusable()
            if problem is not None:
                raise problem
            try:
                self._renderers[key] = mujoco.Renderer(self.model, height=height, width=width)
            except PoelError:
                raise
            except Exception as exc:  # no GL context: EGL/OSMesa missing or broken
                raise gl.require(exc) from exc
        return self._renderers[key]

    def _write_robot(self, joints: np.ndarray, closure: float) -> None:
        d = self.data
        d.qpos[self._arm_q] = joints
        d.qvel[self._arm_v] = 0.0
        d.qpos[self._finger_q] = float(np.clip(closure, 0.0, 1.0)) * GRIPPER.travel
        d.qvel[self._finger_v] = 0.0

    def _write_object(self, name: str, position: Sequence[float], quat: Sequence[float]) -> None:
        a, v = self._cube_q[name], self._cube_v[name]
        self.data.qpos[a : a + 3] = np.asarray(position, dtype=float)
        self.data.qpos[a + 3 : a + 7] = _wxyz(quat)
        self.data.qvel[v : v + 6] = 0.0

    def __del__(self) -> None:  # renderers hold GL contexts
        try:
            self.close()
        except Exception:
            pass
