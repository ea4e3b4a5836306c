"""Random scenes: cubes visible, apart, above the table; a held cube sits between the fingertips."""

from __future__ import annotations

from collections import Counter

import numpy as np
from poel_detector_yolo.placements import Mix, Sampler, visible
from poel_detector_yolo.synthetic import camera
from poel_task_tabletop import kinematics
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.state import ObjectPose, SimState


def base_state() -> SimState:
    objects = {c.name: ObjectPose(np.array(c.position, dtype=float)) for c in DEFAULT_SCENE.cubes}
    q = np.array(DEFAULT_SCENE.robot.home)
    return SimState(q, 0.0, kinematics.forward(q)[0], objects)


def test_samples_cover_every_situation_and_stay_valid():
    cam = camera(size=160)
    sampler = Sampler(DEFAULT_SCENE, cam)
    seen: Counter[str] = Counter()
    base = base_state()
    for i in range(120):
        state, situations = sampler.sample(base, np.random.default_rng([3, i]))
        seen.update(situations.values())
        assert set(situations) == {c.name for c in DEFAULT_SCENE.cubes}
        positions = {n: state.position(n) for n in situations}
        for name, p in positions.items():
            assert p[2] >= 0.025 - 1e-9, f"{name} below the table: {p}"
            if situations[name] != "held":
                assert visible(cam, p, 0.0), f"{name} ({situations[name]}) is outside the image: {p}"
        if "held" in situations.values():
            held = next(n for n, s in situations.items() if s == "held")
            assert np.allclose(positions[held], kinematics.forward(state.joints)[0])
        names = list(positions)
        for a in range(len(names)):
            for b in range(a + 1, len(names)):
                if "stacked" in (situations[names[a]], situations[names[b]]):
                    continue
                assert np.linalg.norm(positions[names[a]] - positions[names[b]]) > 0.05, (situations, positions)
        lo = np.array([lim[0] for lim in DEFAULT_SCENE.robot.joint_limits])
        hi = np.array([lim[1] for lim in DEFAULT_SCENE.robot.joint_limits])
        assert np.all(state.joints >= lo) and np.all(state.joints <= hi)
    assert set(seen) == {"table", "box", "lifted", "stacked", "tumbled", "held"}, seen
    assert seen["table"] > seen["lifted"]


def test_cubes_in_boxes_are_inside_the_walls():
    sampler = Sampler(DEFAULT_SCENE, camera(), Mix(table=0, box=1, lifted=0, stacked=0, tumbled=0, held=0))
    for i in range(30):
        state, _ = sampler.sample(base_state(), np.random.default_rng(i))
        for cube in DEFAULT_SCENE.cubes:
            p = state.position(cube.name)
            inside = [np.all(np.abs(p[:2] - b.position[:2]) <= np.array(b.inner) / 2 - cube.size / 2)
                      for b in DEFAULT_SCENE.boxes]
            assert any(inside), p


def test_reproducible_from_the_generator():
    sampler = Sampler(DEFAULT_SCENE, camera())
    a, _ = sampler.sample(base_state(), np.random.default_rng([1, 2]))
    b, _ = sampler.sample(base_state(), np.random.default_rng([1, 2]))
    c, _ = sampler.sample(base_state(), np.random.default_rng([1, 3]))
    assert a.to_dict() == b.to_dict() and a.to_dict() != c.to_dict()
