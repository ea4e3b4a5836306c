"""The purpose pipeline: purpose text (or speech) + first frame -> detections -> relevant objects.

This is how ``poel run --purpose`` (and every run of ``poel experiment``)
starts, in :mod:`poel_trainer.launch`: the detector sees the scene once, the
interpreter picks the objects that serve the purpose, and a purpose that
selects nothing stops with the list of what was detected instead of starting
a run that would ignore the user.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from poel_core.errors import PoelError
from poel_core.records import Detection, Interpretation, SceneObject
from poel_core.registry import Registry, get_registry


@dataclass
class PurposeResult:
    """Everything the pipeline saw and decided, saved with a run."""

    text: str
    source: str
    detections: list[Detection]
    interpretation: Interpretation

    @property
    def relevant(self) -> tuple[str, ...]:
        return self.interpretation.relevant

    def to_dict(self) -> dict[str, Any]:
        return {
            "purpose": self.text,
            "source": self.source,
            "detections": [d.to_dict() for d in self.detections],
            "interpretation": self.interpretation.to_dict(),
        }


def transcribe(audio: str, objects: Sequence[SceneObject], speech: str = "whisper", registry: Registry | None = None,
               options: dict[str, Any] | None = None) -> str:
    """Speech to text with the vocabulary of ``objects`` (the task's scene objects, passed by the caller).

    ``options`` go to the speech backend's factory.
    """
    from poel_core.speech import scene_vocabulary

    reg = registry or get_registry()
    stt = reg.create("speech", speech, **(options or {}))
    return stt.transcribe(audio, vocabulary=scene_vocabulary(objects)).text


def run_pipeline(
    text: str,
    simulator: Any,
    detector: str = "oracle",
    interpreter: str = "rule",
    source: str = "text",
    registry: Registry | None = None,
    interpreter_options: dict[str, Any] | None = None,
    detector_options: dict[str, Any] | None = None,
) -> PurposeResult:
    """Detect objects in the simulator's current frame and interpret the purpose over them."""
    reg = registry or get_registry()
    frame = simulator.render(depth=True, segmentation=True)
    detections = reg.create("detector", detector, **(detector_options or {})).detect(frame, simulator=simulator)
    if not detections:
        raise PoelError(f"the {detector!r} detector found no objects in the scene",
                        "check the simulator's camera, or try --detector oracle")
    scene = getattr(simulator, "scene", None)
    objects = [d.as_scene_object(scene.objects if scene is not None else ()) for d in detections]
    result = reg.check_interpretation(interpreter, reg.create("interpreter", interpreter, **(interpreter_options or {}))
                                      .interpret(text, objects, image=frame.rgb))
    if not result.matched or not result.relevant:
        seen = ", ".join(d.label for d in detections)
        raise PoelError(
            f"the purpose {text!r} selects none of the detected objects ({seen}): {result.rationale}",
            "rephrase the purpose to name one of the detected objects",
        )
    return PurposeResult(text, source, list(detections), result)
