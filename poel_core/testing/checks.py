"""Plain check functions: each raises AssertionError naming the rule a backend breaks.

A simulator is checked against its own ``sim.scene``; interpreters and reward
terms get fixed inputs (the paper's objects), so their purposes have right answers.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import numpy as np

from ..interpreter import validate
from ..records import Detection, Frame, Interpretation, SceneObject
from ..reward import RewardContext
from ..state import SimState

# ------------------------------------------------------------------ interpreter
#: The objects the interpreter checks ask about: the paper's five (cubes, then boxes), sizes in metres.
REFERENCE_OBJECTS = (
    SceneObject("red_cube", "red", "cube", (0.05, 0.05, 0.05)),
    SceneObject("green_cube", "green", "cube", (0.05, 0.05, 0.05)),
    SceneObject("blue_cube", "blue", "cube", (0.05, 0.05, 0.05)),
    SceneObject("left_box", "brown", "box", (0.16, 0.16, 0.05)),
    SceneObject("right_box", "grey", "box", (0.16, 0.16, 0.05)),
)
#: The paper's purposes with the objects each is about (checked for ``exact`` interpreters).
EXACT_PURPOSES: dict[str, tuple[str, ...]] = {
    "learn to manipulate blue objects": ("blue_cube",),
    "Learn to lift the RED cube!": ("red_cube",),
    "play with everything except the green one": ("red_cube", "blue_cube", "left_box", "right_box"),
}
PURPOSES = (*EXACT_PURPOSES, "push the blocks into the containers", "learn to juggle flaming torches")
#: Purposes about several objects, or about all but some, with the set of objects each is about.
MULTI_OBJECT_PURPOSES: dict[str, tuple[str, ...]] = {
    "learn to stack the green cube on the blue one": ("green_cube", "blue_cube"),
    "use the red and blue cubes": ("red_cube", "blue_cube"),
    "anything but the red cube": ("green_cube", "blue_cube", "left_box", "right_box"),
    "put the red cube into the left box": ("red_cube", "left_box"),
    "play with all the cubes except the green one": ("red_cube", "blue_cube"),
}
UNFAMILIAR_SCENE = (
    SceneObject("yellow_ball", "yellow", "ball", (0.06, 0.06, 0.06)),
    SceneObject("purple_cup", "purple", "cup", (0.07, 0.07, 0.09)),
)


def interpreter_answers(interpreter: Any, purpose: str, objects=REFERENCE_OBJECTS) -> Interpretation:
    """Run once and check the answer's form (type, names, matched flag, rationale)."""
    result = interpreter.interpret(purpose, list(objects))
    assert isinstance(result, Interpretation), f"interpret() returned {type(result).__name__}, not Interpretation"
    problems = validate(result, list(objects))
    assert not problems, f"answer to {purpose!r} is malformed: {'; '.join(problems)}"
    assert result.purpose == purpose, "the interpretation must echo the purpose text"
    return result


def check_interpreter(interpreter: Any, capabilities: Collection[str] = ()) -> None:
    """Every purpose gets a well-formed answer; with ``exact``, the answers are right."""
    for purpose in (*PURPOSES, *MULTI_OBJECT_PURPOSES):
        interpreter_answers(interpreter, purpose)
    interpreter_answers(interpreter, "learn to play with the yellow ball", UNFAMILIAR_SCENE)
    if "exact" in capabilities:
        check_interpreter_exact(interpreter)


def check_interpreter_exact(interpreter: Any) -> None:
    """The paper's purposes and the multi-object ones, answered exactly (for interpreters that claim ``exact``)."""
    for purpose, names in {**EXACT_PURPOSES, **MULTI_OBJECT_PURPOSES}.items():
        got = interpreter_answers(interpreter, purpose)
        assert got.matched and set(got.relevant) == set(names), f"{purpose!r}: expected {names}, got {got.relevant}"
    none = interpreter_answers(interpreter, "learn to juggle flaming torches")
    assert not none.matched, "a purpose about no scene object must give matched=False"
    ball = interpreter_answers(interpreter, "learn to play with the yellow ball", UNFAMILIAR_SCENE)
    assert ball.relevant == ("yellow_ball",), f"unfamiliar scene: expected yellow_ball, got {ball.relevant}"


# ------------------------------------------------------------------ simulator
def check_simulator(sim: Any, capabilities: Collection[str] = ()) -> None:
    """Reset, state, control, stepping and rendering behave as the Simulator protocol says."""
    state = sim.reset(seed=0)
    assert isinstance(state, SimState), "reset() must return a SimState"
    check_reset_matches_scene(sim)
    check_render(sim, capabilities)
    check_control_moves_arm(sim)
    if "set_state" in capabilities:
        check_set_state_roundtrip(sim)


def check_reset_matches_scene(sim: Any, tol: float = 0.005) -> None:
    """After ``reset`` every cube is at its scene position and the joints are home."""
    state = sim.reset(seed=0)
    for cube in sim.scene.cubes:
        err = np.linalg.norm(state.position(cube.name) - np.array(cube.position))
        assert err <= tol, f"{cube.name} is {err:.4f} m from its scene position after reset"
    home = np.array(sim.scene.robot.home)
    assert np.allclose(state.joints, home, atol=0.02), f"joints after reset {state.joints} are not home {home}"
    assert state.ee_position.shape == (3,)


def check_render(sim: Any, capabilities: Collection[str] = ()) -> None:
    cam = sim.scene.camera
    frame = sim.render(depth="depth" in capabilities, segmentation="segmentation" in capabilities)
    assert isinstance(frame, Frame), "render() must return a Frame"
    assert frame.rgb.shape == (cam.height, cam.width, 3) and frame.rgb.dtype == np.uint8, (
        f"rgb must be ({cam.height}, {cam.width}, 3) uint8, got {frame.rgb.shape} {frame.rgb.dtype}")
    assert frame.rgb.std() > 5, "the rendered image is blank"
    if "depth" in capabilities:
        assert frame.depth is not None and frame.depth.shape == (cam.height, cam.width)
        assert np.all(frame.depth > 0), "depth must be positive metres"
    if "segmentation" in capabilities:
        assert frame.segmentation is not None
        for cube in sim.scene.cubes:
            assert frame.mask(cube.name).any(), f"{cube.name} is not visible in the segmentation"
            uv = frame.camera.project(np.array([cube.position]))[0]
            ys, xs = np.nonzero(frame.mask(cube.name))
            assert abs(xs.mean() - uv[0]) < 3 and abs(ys.mean() - uv[1]) < 3, (
                f"{cube.name}: segmentation centroid ({xs.mean():.1f}, {ys.mean():.1f}) "
                f"disagrees with the camera projection ({uv[0]:.1f}, {uv[1]:.1f})")


def check_control_moves_arm(sim: Any) -> None:
    state = sim.reset(seed=0)
    target = np.array(state.joints, dtype=float)
    target[0] += 0.3
    sim.control(target, 0.0)
    sim.step(sim.scene.substeps * 10)
    moved = sim.get_state().joints[0] - state.joints[0]
    assert abs(moved - 0.3) < 0.05, f"joint 0 moved {moved:.3f} rad toward a +0.3 rad target in 1 s"


def check_set_state_roundtrip(sim: Any) -> None:
    state = sim.reset(seed=0)
    new = state.copy()
    new.joints = np.array(sim.scene.robot.home) + np.array([0.2, 0.1, 0, -0.1, 0, 0.1, 0])
    name = sim.scene.cubes[0].name
    new.objects[name].position = new.objects[name].position + np.array([0.05, 0.02, 0.0])
    sim.set_state(new)
    got = sim.get_state()
    assert np.allclose(got.joints, new.joints, atol=1e-3), "set_state did not set the joints"
    assert np.allclose(got.position(name), new.position(name), atol=1e-3), "set_state did not move the object"


# ------------------------------------------------------------------ detector
def check_detector(detector: Any, sim: Any, capabilities: Collection[str] = ()) -> None:
    """Detections on the default scene: right types, boxes in the image, every cube found."""
    sim.reset(seed=0)
    frame = sim.render(depth=True)
    dets = detector.detect(frame, simulator=sim)
    assert isinstance(dets, list) and all(isinstance(d, Detection) for d in dets), "detect() must return Detections"
    h, w = frame.rgb.shape[:2]
    for d in dets:
        x0, y0, x1, y1 = d.box
        assert 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h, f"box {d.box} of {d.label} is outside the image"
        assert 0.0 <= d.score <= 1.0, f"score {d.score} of {d.label} is not in [0, 1]"
    labels = {d.label for d in dets}
    for cube in sim.scene.cubes:
        assert cube.name in labels, f"{cube.name} was not detected in the default scene"
    if "3d" in capabilities:
        for d in dets:
            if d.label in {c.name for c in sim.scene.cubes}:
                err = np.linalg.norm(np.array(d.position) - sim.get_state().position(d.label))
                assert err < 0.05, f"3D position of {d.label} is {err:.3f} m off"


# ------------------------------------------------------------------ reward
#: The sizes the kit builds a reward term for: ``create("reward", name, **REWARD_DIMS)``.
REWARD_DIMS = {"feature_dim": 16, "stoch_dim": 8, "action_dim": 5}
#: Cube name -> resting centre (m) of the reward checks' batches (the paper's three cubes).
REFERENCE_CUBES = {"red_cube": (0.68, 0.0, 0.025), "green_cube": (0.50, 0.15, 0.025),
                   "blue_cube": (0.50, -0.15, 0.025)}


def reward_context() -> RewardContext:
    return RewardContext(relevant=("blue_cube",), object_names=tuple(REFERENCE_CUBES),
                         initial_heights={name: p[2] for name, p in REFERENCE_CUBES.items()})


def reward_batch(lead: tuple[int, ...] = (8,), seed: int = 0) -> dict[str, np.ndarray]:
    """A batch with leading shape ``lead``: world-model fields (features 16, stoch 8, action 5) and the replay's
    ground truth (ee_position 3, object_positions (3, 3), initial_heights 3, initial_positions, is_first)."""
    rng = np.random.default_rng(seed)
    cubes = np.array(list(REFERENCE_CUBES.values()))  # (3, 3)
    objects = np.broadcast_to(cubes, (*lead, 3, 3)) + rng.normal(0, 0.01, (*lead, 3, 3))
    first = np.zeros(lead, dtype=bool)
    if len(lead) == 2:
        first[:, 0] = True
    return {
        "features": rng.normal(size=(*lead, REWARD_DIMS["feature_dim"])).astype(np.float32),
        "stoch": rng.normal(size=(*lead, REWARD_DIMS["stoch_dim"])).astype(np.float32),
        "action": rng.uniform(-1, 1, size=(*lead, REWARD_DIMS["action_dim"])).astype(np.float32),
        "ee_position": rng.uniform([0.3, -0.3, 0.0], [0.7, 0.3, 0.4], size=(*lead, 3)).astype(np.float32),
        "object_positions": objects.astype(np.float32),
        "initial_heights": np.broadcast_to(cubes[:, 2], (*lead, 3)).astype(np.float32).copy(),
        "initial_positions": np.broadcast_to(cubes, (*lead, 3, 3)).astype(np.float32).copy(),
        "is_first": first,
    }


def _as_numpy(r: Any) -> np.ndarray:
    if hasattr(r, "detach"):
        r = r.detach().cpu().numpy()
    return np.asarray(r)


def check_reward(term: Any, capabilities: Collection[str] = ()) -> None:
    """Form of a reward term: one finite reward per transition, for (B,) and (T, B) numpy batches."""
    assert isinstance(getattr(term, "name", None), str), "a reward term needs a 'name' string"
    assert isinstance(getattr(term, "needs", None), frozenset), "a reward term needs 'needs' (a frozenset)"
    assert isinstance(getattr(term, "learned", None), bool), "a reward term needs 'learned' (a bool)"
    ctx = reward_context()
    for lead in ((8,), (2, 8)):
        r = _as_numpy(term(reward_batch(lead), ctx))
        assert r.shape == lead, f"reward for a {lead} batch must have shape {lead}, got {r.shape}"
        assert np.all(np.isfinite(r)), "reward has NaN or inf"
        if "binary" in capabilities:
            assert set(np.unique(r)) <= {0.0, 1.0}, f"a binary term returned {np.unique(r)}"


def check_reward_torch(term: Any, capabilities: Collection[str] = ()) -> None:
    """On torch tensors (imagination: (H, N)) the reward is a tensor; ``differentiable`` terms pass gradients."""
    import torch

    batch = {k: torch.as_tensor(v) for k, v in reward_batch((3, 4)).items()}
    batch["features"] = batch["features"].clone().requires_grad_(True)
    r = term(batch, reward_context())
    assert isinstance(r, torch.Tensor), f"a torch batch must give a torch reward, got {type(r).__name__}"
    assert tuple(r.shape) == (3, 4), f"reward for a (3, 4) batch must have shape (3, 4), got {tuple(r.shape)}"
    if "differentiable" in capabilities:
        r.sum().backward()
        grad = batch["features"].grad
        assert grad is not None and bool(grad.abs().sum() > 0), "no gradient reaches the features"


def check_reward_training(term: Any) -> None:
    """A learned term trains on a (B, T) batch (finite ``<name>/...`` metrics) and restores exactly."""
    ctx = reward_context()
    batch = reward_batch((4, 6))
    probe = reward_batch((8,), seed=1)
    saved = term.checkpoint()
    before = _as_numpy(term(probe, ctx)).copy()
    metrics = term.train_step(batch, ctx)
    assert metrics and all(k.startswith(term.name + "/") for k in metrics), (
        f"train_step metrics must be named '{term.name}/...', got {sorted(metrics)}")
    assert all(np.isfinite(float(v)) for v in metrics.values()), f"non-finite training metrics {metrics}"
    for _ in range(3):
        term.train_step(batch, ctx)
    assert not np.allclose(_as_numpy(term(probe, ctx)), before), "training did not change the reward"
    term.restore(saved)
    np.testing.assert_array_equal(_as_numpy(term(probe, ctx)), before, "restore() is not exact")
