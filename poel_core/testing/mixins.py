"""pytest mixins: subclass one and provide its fixture; capability flags pick optional checks."""

from __future__ import annotations

from typing import ClassVar

import pytest

from . import checks


def _needs(test: object, capability: str, *alike: str) -> None:
    """Skip a check the backend does not claim (``capability`` or one of ``alike``) instead of failing it."""
    if not {capability, *alike} & set(getattr(test, "capabilities", ())):
        pytest.skip(f"backend does not claim the {capability!r} capability")


class InterpreterConformance:
    """Supply an ``interpreter`` fixture; set ``capabilities`` (e.g. {"exact"})."""

    capabilities: ClassVar[set[str]] = set()

    @pytest.mark.parametrize("purpose", checks.PURPOSES)
    def test_answer_is_well_formed(self, interpreter, purpose):
        checks.interpreter_answers(interpreter, purpose)

    @pytest.mark.parametrize("purpose", list(checks.MULTI_OBJECT_PURPOSES))
    def test_multi_object_answer_is_well_formed(self, interpreter, purpose):
        checks.interpreter_answers(interpreter, purpose)

    def test_unfamiliar_objects(self, interpreter):
        checks.interpreter_answers(interpreter, "learn to play with the yellow ball", checks.UNFAMILIAR_SCENE)

    def test_exact_answers(self, interpreter):
        _needs(self, "exact")
        checks.check_interpreter_exact(interpreter)


class SimulatorConformance:
    """Supply a ``simulator`` fixture; capabilities: depth, segmentation, set_state."""

    capabilities: ClassVar[set[str]] = set()

    def test_reset_matches_scene(self, simulator):
        checks.check_reset_matches_scene(simulator)

    def test_render(self, simulator):
        checks.check_render(simulator, self.capabilities)

    def test_control_moves_arm(self, simulator):
        checks.check_control_moves_arm(simulator)

    def test_set_state_roundtrip(self, simulator):
        _needs(self, "set_state")
        checks.check_set_state_roundtrip(simulator)


class DetectorConformance:
    """Supply ``detector`` and ``simulator`` fixtures; capability ``3d`` checks positions."""

    capabilities: ClassVar[set[str]] = set()

    def test_detects_default_scene(self, detector, simulator):
        checks.check_detector(detector, simulator, self.capabilities)


class RewardConformance:
    """Supply a ``reward_term`` fixture built with ``checks.REWARD_DIMS``; capabilities: binary, torch,
    differentiable (gradients reach the features), learned (trains and checkpoints exactly)."""

    capabilities: ClassVar[set[str]] = set()

    def test_reward_shapes(self, reward_term):
        checks.check_reward(reward_term, self.capabilities)

    def test_learned_flag_matches(self, reward_term):
        assert reward_term.learned == ("learned" in self.capabilities), "'learned' must match the capabilities"

    def test_torch_batches(self, reward_term):
        _needs(self, "torch", "differentiable")
        checks.check_reward_torch(reward_term, self.capabilities)

    def test_training_and_restore(self, reward_term):
        _needs(self, "learned")
        checks.check_reward_training(reward_term)
