"""The in-process backend on the real SmolLM2 GGUF: load, chat template, grammar, parsing, retry, fallback.

SmolLM2-135M is a weak model, so these tests assert what the code
guarantees (valid JSON, names drawn from the detected set, the retry and
fallback paths), never the model's judgement.
"""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest
from poel_llm_llava import LlavaInterpreter
from poel_llm_llava.prompt import encode_image
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, PoelError
from poel_core.interpreter import validate
from poel_core.records import Detection, SceneObject
from poel_core.registry import create

OBJECTS = list(DEFAULT_SCENE.objects)
NAMES = {o.name for o in OBJECTS}
MANY = [SceneObject(f"{c}_{k}", c, k, (0.05, 0.05, 0.05))
        for c in ("red", "green", "blue", "yellow") for k in ("cube", "ball")]


def test_answer_is_schema_json_with_detected_names(local, smollm2):
    result = local.interpret("learn to manipulate blue objects", OBJECTS)
    data = json.loads(result.raw)  # the raw answer itself is JSON, not text around JSON
    assert set(data) == {"rationale", "relevant"}
    assert set(result.relevant) <= NAMES and set(data["relevant"]) <= NAMES
    assert result.matched == bool(result.relevant)
    assert result.interpreter == "llava" and result.model == smollm2.name
    assert result.rationale and result.candidates == tuple(o.name for o in OBJECTS)
    assert not validate(result, OBJECTS)
    assert local.last.attempts == 1 and not local.last.fell_back


def test_enum_holds_for_an_unfamiliar_scene(local):
    result = local.interpret("learn to throw the yellow ball", MANY)
    assert set(result.relevant) <= {o.name for o in MANY}
    assert not validate(result, MANY)


def test_detections_with_positions_are_accepted(local):
    dets = [Detection("blue_cube", (1, 2, 10, 12), 0.9, (0.5, -0.15, 0.025), "blue", "cube"),
            Detection("red_cube", (20, 2, 30, 12), 0.8, (0.68, 0.0, 0.025), "red", "cube")]
    result = local.interpret("learn to lift the blue cube", dets)
    assert set(result.relevant) <= {"blue_cube", "red_cube"}
    assert result.candidates == ("blue_cube", "red_cube")


def test_text_model_ignores_the_image(local):
    assert local.takes_images is False
    image = np.zeros((64, 64, 3), np.uint8)
    result = local.interpret("learn to manipulate blue objects", OBJECTS, image)
    assert not validate(result, OBJECTS)
    with pytest.raises(ValueError, match="uint8"):
        encode_image(np.zeros((4, 4)), 8)


def test_no_objects_is_an_explicit_no_match(local):
    result = local.interpret("learn to stack cubes", [])
    assert result.matched is False and result.relevant == () and local.last.attempts == 0


def test_cut_off_answer_retries_then_falls_back_to_rule(smollm2, threads, caplog):
    interp = LlavaInterpreter(model=str(smollm2), n_threads=threads, max_tokens=4)  # 4 tokens cannot hold the JSON
    with caplog.at_level(logging.WARNING, logger="poel_llm_llava"):
        result = interp.interpret("learn to manipulate blue objects", OBJECTS)
    rule = create("interpreter", "rule").interpret("learn to manipulate blue objects", OBJECTS)
    assert interp.last.attempts == 2 and interp.last.fell_back
    assert interp.last.problems == ["the answer was cut off at max_tokens"] * 2
    assert result.interpreter == "rule" and result.relevant == rule.relevant == ("blue_cube",)
    assert "fallback" in result.rationale and "2 attempts" in result.rationale
    assert len(result.raw.split("\n---\n")) == 2  # both invalid answers are kept
    assert any("rule" in r.message and "no valid answer" in r.message for r in caplog.records)
    interp.close()


def test_cut_off_answer_fails_when_configured(smollm2, threads):
    interp = LlavaInterpreter(model=str(smollm2), n_threads=threads, max_tokens=4, retries=0, on_failure="error")
    with pytest.raises(PoelError, match="no valid answer in 1 attempts") as info:
        interp.interpret("learn to manipulate blue objects", OBJECTS)
    assert "max_tokens" in info.value.hint
    assert interp.last.attempts == 1
    interp.close()


def test_unknown_fallback_fails_at_construction(smollm2):
    with pytest.raises(PoelError, match="unknown interpreter 'nosuch'"):
        LlavaInterpreter(model=str(smollm2), fallback="nosuch")
    with pytest.raises(ConfigError, match="itself"):
        LlavaInterpreter(model=str(smollm2), fallback="llava")


def test_bad_mmproj_is_a_clear_error(smollm2, threads):
    """A GGUF that is not a CLIP projector fails at load, not at first use, saying what it is."""
    with pytest.raises(PoelError, match="is not a CLIP projector \\(its GGUF architecture is 'llama'"):
        LlavaInterpreter(model=str(smollm2), mmproj=str(smollm2), n_threads=threads)


def test_missing_and_broken_files(tmp_path, smollm2):
    with pytest.raises(ConfigError, match="does not exist") as info:
        LlavaInterpreter(model=str(tmp_path / "llava-v1.5-7b-Q4_K.gguf"))
    assert "huggingface.co" in info.value.hint and "ollama pull" in info.value.hint
    with pytest.raises(ConfigError, match="mmproj file"):
        LlavaInterpreter(model=str(smollm2), mmproj=str(tmp_path / "mmproj.gguf"))
    junk = tmp_path / "junk.gguf"
    junk.write_bytes(b"not a gguf" * 100)
    with pytest.raises(PoelError, match="could not load"):
        LlavaInterpreter(model=str(junk))


def test_registry_factory_and_environment(monkeypatch, smollm2, threads):
    monkeypatch.setenv("POEL_LLAVA_MODEL", str(smollm2))
    interp = create("interpreter", "llava", n_threads=threads)
    assert isinstance(interp, LlavaInterpreter) and interp.chat.kind == "local"
    assert interp.model_name == smollm2.name
    interp.close()
