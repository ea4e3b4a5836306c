"""llama.cpp's real multimodal path: a CLIP projector GGUF, the scene image, image tokens in the model.

The projector is written here with the ``gguf`` writer (see
:mod:`poel_llm_llava.tiny_mmproj`): a valid LLaVA-1.5-style file with a
one-block vision tower and random weights whose image embeddings are 576
wide, SmolLM2-135M's embedding width. It is loaded exactly as the real
LLaVA-v1.5-7B pair is (``Llava15ChatHandler(clip_model_path=...)`` in
:class:`poel_llm_llava.local.LocalChat`), and the PyBullet scene image is
passed in. What this shows: the file is accepted, the image is encoded and
its embeddings are evaluated by the language model (the prompt grows by the
image's tokens; another image gives another answer), and the answer is
still schema-valid with only detected names. What it cannot show: that the
model understands the image; random weights carry no meaning, and only the
real weights can be judged on that.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from poel_llm_llava import LlavaInterpreter, prompt
from poel_llm_llava.local import LocalChat
from poel_llm_llava.tiny_mmproj import IMAGE_TOKENS, write_tiny_mmproj
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.cli.main import main
from poel_core.errors import PoelError
from poel_core.interpreter import validate
from poel_core.registry import get_registry

OBJECTS = list(DEFAULT_SCENE.objects)
NAMES = tuple(o.name for o in OBJECTS)
PURPOSE = "learn to manipulate blue objects"


@pytest.fixture(scope="module")
def mmproj(tmp_path_factory):
    return write_tiny_mmproj(tmp_path_factory.mktemp("mmproj") / "tiny-mmproj-f32.gguf")


@pytest.fixture(scope="module")
def scene_image() -> np.ndarray:
    """The default scene from PyBullet's camera: (64, 64, 3) uint8."""
    sim = get_registry().create("simulator", "pybullet")
    try:
        sim.reset(seed=0)
        return sim.render().rgb
    finally:
        sim.close()


@pytest.fixture(scope="module")
def vision(smollm2, mmproj, threads):
    interp = LlavaInterpreter(model=str(smollm2), mmproj=str(mmproj), n_threads=threads)
    yield interp
    interp.close()


def test_image_tokens_are_evaluated(smollm2, mmproj, threads, scene_image):
    """Same messages with and without the image: the prompt grows by the projector's 16 image tokens."""
    chat = LocalChat(smollm2, mmproj, n_threads=threads, max_tokens=2)  # the prompt is what is measured
    try:
        assert chat.takes_images
        messages = [{"role": "system", "content": prompt.SYSTEM},
                    {"role": "user", "content": prompt.user_message(PURPOSE, prompt.object_views(OBJECTS), True)}]
        schema = prompt.answer_schema(NAMES)
        with_image = chat.chat(messages, schema, prompt.encode_image(scene_image, 336))
        text_only = chat.chat(messages, schema, None)
    finally:
        chat.close()
    # the image splits the text around it into two chunks, which can tokenize one token apart
    assert abs(with_image.prompt_tokens - text_only.prompt_tokens - IMAGE_TOKENS) <= 1, (
        with_image.prompt_tokens, text_only.prompt_tokens)


def test_answer_depends_on_the_image_and_stays_valid(vision, scene_image):
    assert vision.takes_images
    answers = []
    for image in (scene_image, np.zeros_like(scene_image)):  # the scene, then a black frame
        result = vision.interpret(PURPOSE, OBJECTS, image)
        assert not validate(result, OBJECTS) and result.interpreter == "llava" and not vision.last.fell_back
        assert set(json.loads(result.raw)) == {"rationale", "relevant"}  # the raw answer is the schema's JSON
        assert set(result.relevant) <= set(NAMES)
        answers.append((result.raw, vision.last.prompt_tokens))
    (scene_raw, scene_tokens), (black_raw, black_tokens) = answers
    assert scene_tokens == black_tokens  # the same prompt shape ...
    assert scene_raw != black_raw  # ... so the different answer comes from the image embeddings


def test_mismatched_projector_is_one_error(smollm2, tmp_path, threads, capsys):
    narrow = write_tiny_mmproj(tmp_path / "mmproj-64.gguf", out_width=64)
    with pytest.raises(PoelError, match="makes 64-wide image embeddings but the model's embeddings are 576 wide"):
        LlavaInterpreter(model=str(smollm2), mmproj=str(narrow), n_threads=threads)
    cut = tmp_path / "mmproj-cut.gguf"
    cut.write_bytes(write_tiny_mmproj(tmp_path / "whole.gguf").read_bytes()[:300])
    with pytest.raises(PoelError, match="ends inside its GGUF header"):
        LlavaInterpreter(model=str(smollm2), mmproj=str(cut), n_threads=threads)
    code = main(["purpose", PURPOSE, "--interpreter", "llava", "--set", f"interpreter.model={smollm2}",
                 "--set", f"interpreter.mmproj={narrow}", "--set", f"interpreter.n_threads={threads}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: the CLIP projector")
    assert "mmproj-model-f16.gguf" in err[0]  # the hint names the file that belongs to LLaVA-1.5-7B
