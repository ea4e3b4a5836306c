"""The conformance kit rejects broken backends, naming the rule each one breaks.

Each broken backend is a real one (PyBullet, the oracle detector, the rule
interpreter) with one defect put in front of it, so a check that passes
everything would fail here.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from typing import Any
from xml.etree import ElementTree

import numpy as np
import pytest
from poel_task_tabletop.testing import CrossBackendConformance, check_gymnasium_env, check_simulator

from poel_core.records import Interpretation
from poel_core.registry import create
from poel_core.testing import check_detector, check_interpreter, check_reward

CAPS = {"depth", "segmentation", "set_state"}


class Defective:
    """Forwards everything to ``inner`` except the attributes given as keyword arguments."""

    def __init__(self, inner: Any, **overrides: Any) -> None:
        self._inner = inner
        self.__dict__.update(overrides)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


@pytest.fixture(scope="module")
def sim():
    s = create("simulator", "pybullet")
    yield s
    s.close()


def test_the_real_backends_pass(sim):
    """The baseline the defects below are measured against."""
    check_simulator(sim, CAPS)
    check_detector(create("detector", "oracle"), sim, {"3d"})
    check_interpreter(create("interpreter", "rule"), {"exact"})


# ------------------------------------------------------------------ simulators
def _blank_render(sim):
    def render(**kw):
        frame = sim.render(**kw)
        return dataclasses.replace(frame, rgb=np.zeros_like(frame.rgb))
    return render


def _small_render(sim):
    def render(**kw):
        frame = sim.render(**kw)
        return dataclasses.replace(frame, rgb=frame.rgb[::2, ::2].copy())
    return render


@pytest.mark.parametrize(("defect", "message"), [
    (lambda s: {"render": _blank_render(s)}, "blank"),
    (lambda s: {"render": _small_render(s)}, "rgb must be"),
    (lambda s: {"control": lambda target, gripper: None}, "joint 0 moved"),
    (lambda s: {"set_state": lambda state: None}, "set_state did not set"),
])
def test_broken_simulator_is_named(sim, defect, message):
    with pytest.raises(AssertionError, match=message):
        check_simulator(Defective(sim, **defect(sim)), CAPS)


def test_gymnasium_check_catches_a_wrong_image(sim):
    """A backend whose frames disagree with the scene's camera breaks the env's observation space."""
    with pytest.raises(AssertionError, match="observation space"):
        check_gymnasium_env(Defective(sim, render=_small_render(sim)))


# ------------------------------------------------------------------ detectors
def _dropping(detector, label):
    return Defective(detector, detect=lambda frame, **kw: [d for d in detector.detect(frame, **kw) if d.label != label])


def _shifted(detector, dz):
    def detect(frame, **kw):
        dets = detector.detect(frame, **kw)
        return [dataclasses.replace(d, position=tuple(np.add(d.position, (0, 0, dz)))) for d in dets]
    return Defective(detector, detect=detect)


def _outside(detector):
    def detect(frame, **kw):
        w = frame.rgb.shape[1]
        return [dataclasses.replace(d, box=(d.box[0], d.box[1], w + 5.0, d.box[3]))
                for d in detector.detect(frame, **kw)]
    return Defective(detector, detect=detect)


@pytest.mark.parametrize(("make", "message"), [
    (lambda d: _dropping(d, "blue_cube"), "blue_cube was not detected"),
    (lambda d: _shifted(d, 0.08), "3D position"),
    (_outside, "outside the image"),
    (lambda d: Defective(d, detect=lambda frame, **kw: [("red_cube", (0, 0, 1, 1))]), "must return Detections"),
])
def test_broken_detector_is_named(sim, make, message):
    with pytest.raises(AssertionError, match=message):
        check_detector(make(create("detector", "oracle")), sim, {"3d"})


def test_positions_are_only_checked_when_claimed(sim):
    check_detector(_shifted(create("detector", "oracle"), 0.08), sim, set())


# ------------------------------------------------------------------ interpreters
def _answer(relevant: tuple[str, ...], matched: bool = True, echo: bool = True):
    def interpret(purpose, objects):
        return Interpretation(purpose=purpose if echo else "x", relevant=relevant, rationale="r",
                              interpreter="defective", matched=matched)
    return interpret


@pytest.mark.parametrize(("interpret", "message"), [
    (_answer(("purple_unicorn",)), "malformed"),
    (_answer(("blue_cube",), echo=False), "echo the purpose"),
    (lambda purpose, objects: {"relevant": ["blue_cube"]}, "not Interpretation"),
])
def test_broken_interpreter_is_named(interpret, message):
    with pytest.raises(AssertionError, match=message):
        check_interpreter(Defective(create("interpreter", "rule"), interpret=interpret))


def test_exact_claim_is_held_to_the_answers():
    """Always naming the scene's first object is well formed: it passes without ``exact``, fails with it."""
    def first(purpose, objects):
        return _answer((objects[0].name,))(purpose, objects)

    lazy = Defective(create("interpreter", "rule"), interpret=first)
    check_interpreter(lazy)
    with pytest.raises(AssertionError, match="expected"):
        check_interpreter(lazy, {"exact"})


# ------------------------------------------------------------------ rewards
class ConstantReward:
    """A reward term with a chosen defect in its output."""

    name = "constant"
    needs = frozenset({"ee_position"})
    learned = False

    def __init__(self, value: float = 1.0, flat: bool = False) -> None:
        self.value, self.flat = value, flat

    def __call__(self, batch: dict[str, Any], ctx: Any) -> np.ndarray:
        lead = batch["ee_position"].shape[:-1]
        return np.full((int(np.prod(lead)),) if self.flat else lead, self.value)


@pytest.mark.parametrize(("term", "caps", "message"), [
    (ConstantReward(np.nan), set(), "NaN"),
    (ConstantReward(0.5), {"binary"}, "binary"),
    (ConstantReward(1.0, flat=True), set(), r"\(2, 8\)"),
])
def test_broken_reward_is_named(term, caps, message):
    with pytest.raises(AssertionError, match=message):
        check_reward(term, caps)


def test_a_sound_reward_passes():
    check_reward(ConstantReward(1.0), {"binary"})


# ------------------------------------------------------------------ cross-backend checks from a package
SIM_PACKAGE = {
    "poel_sim_kitpkg/__init__.py": '"""A simulator package outside the repository: PyBullet under its own names."""\n',
    "poel_sim_kitpkg/plugin.py": '''
import numpy as np
from poel_sim_pybullet.sim import PyBulletSim

from poel_core import SimulatorBackend, hookimpl

CAPS = {"depth", "segmentation", "set_state"}


class SoundSim(PyBulletSim):
    """The reference engine subclassed: it must pass every pair check it is run through."""


class ShiftedSim(PyBulletSim):
    """Reports every object 5 mm along x from where it is: the pair checks must see it."""

    def get_state(self):
        state = super().get_state()
        for obj in state.objects.values():
            obj.position = obj.position + np.array([0.005, 0.0, 0.0])
        return state


@hookimpl
def poel_simulators():
    return [SimulatorBackend("kit_sound", SoundSim, "PyBullet, subclassed", CAPS),
            SimulatorBackend("kit_shifted", ShiftedSim, "PyBullet, objects reported 5 mm off", CAPS)]
''',
    # the one subclass a package writes, plus a gap declared on a check that passes: it must fail (strict)
    "tests/test_cross.py": '''
from poel_task_tabletop.testing import CrossBackendConformance


class TestSound(CrossBackendConformance):
    simulator_name = "kit_sound"


class TestShifted(CrossBackendConformance):
    simulator_name = "kit_shifted"


class TestClosedGap(CrossBackendConformance):
    simulator_name = "kit_sound"
    known_gaps = {"test_camera_parameters_agree": "declared, but the cameras agree"}
''',
    "pyproject.toml": '[project]\nname = "poel-sim-kitpkg"\nversion = "0.1"\n\n[tool.pytest.ini_options]\n',
}
#: a few fast pair checks (the full kit takes minutes; tests/cross_backend runs all of it on MuJoCo)
SELECTED = "reset_agrees or camera_parameters_agree or same_spaces_and_info or test_reset_puts_objects"


def test_a_simulator_package_runs_the_cross_backend_checks(tmp_path):
    """A package in a temporary folder, found through its entry point (a ``.dist-info`` on ``PYTHONPATH``,
    not installed), runs the kit's cross-backend checks against PyBullet with one subclass."""
    for rel, text in SIM_PACKAGE.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    info = tmp_path / "poel_sim_kitpkg-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: poel-sim-kitpkg\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[poel]\nkitpkg = poel_sim_kitpkg.plugin\n")
    report = tmp_path / "report.xml"
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", SELECTED,
                    f"--junitxml={report}", "tests"], cwd=tmp_path, env=env, capture_output=True, timeout=600)
    outcomes: dict[str, dict[str, str]] = {}
    for case in ElementTree.parse(report).iter("testcase"):
        problem = next((c for c in case if c.tag in ("failure", "error", "skipped")), None)
        verdict = "passed" if problem is None else f"{problem.tag}: {problem.get('message', '')}"
        outcomes.setdefault(case.get("classname").rsplit(".", 1)[-1], {})[case.get("name")] = verdict
    sound, shifted, closed = outcomes["TestSound"], outcomes["TestShifted"], outcomes["TestClosedGap"]
    assert len(sound) == 10 and set(sound.values()) == {"passed"}, sound
    for seed in (0, 1, 7):
        verdict = shifted[f"test_reset_agrees_between_simulators[{seed}]"]
        assert verdict.startswith("failure") and "mm apart after reset" in verdict, verdict
    assert shifted["test_camera_parameters_agree[size0]"] == "passed"  # the camera is not what was broken
    gap = closed["test_camera_parameters_agree[size0]"]
    assert gap.startswith("failure") and "XPASS(strict)" in gap, gap


def test_a_known_gap_must_name_a_check():
    with pytest.raises(TypeError, match="names no check"):
        type("TestTypo", (CrossBackendConformance,), {"known_gaps": {"test_pushed_cubes_end_within_3cm": "x"}})
