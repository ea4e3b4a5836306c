"""The server backends: OpenAI-compatible against a real llama.cpp server, Ollama against a stand-in.

The llama.cpp server is llama-cpp-python's own (``python -m llama_cpp.server``)
with the SmolLM2 GGUF. The Ollama stand-in (conftest.FakeOllama) checks the
request shapes the plugin sends and answers in Ollama's shapes.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from poel_llm_llava import LlavaInterpreter
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import PoelError
from poel_core.interpreter import validate

OBJECTS = list(DEFAULT_SCENE.objects)
NAMES = [o.name for o in OBJECTS]


# ---------------------------------------------------------------------- OpenAI-compatible (real server)
def test_openai_answers_valid_json(openai, smollm2):
    result = openai.interpret("learn to manipulate blue objects", OBJECTS)
    assert json.loads(result.raw).keys() == {"rationale", "relevant"}
    assert set(result.relevant) <= set(NAMES) and not validate(result, OBJECTS)
    assert result.interpreter == "llava" and result.model.endswith(smollm2.name)  # the server's model id
    # llama-cpp-python's server rejects the standard json_schema form: auto mode moved to its json_object form
    assert openai.chat.response_format == "json_object"


def test_openai_image_to_text_model_is_a_clear_http_error(llama_server):
    interp = LlavaInterpreter(server=llama_server, api="openai", vision="true", response_format="json_object")
    assert interp.takes_images
    with pytest.raises(PoelError, match="answered HTTP 500") as info:
        interp.interpret("learn to manipulate blue objects", OBJECTS, np.zeros((64, 64, 3), np.uint8))
    assert "vision=false" in info.value.hint


def test_openai_wrong_path_and_unreachable(llama_server, free_port):
    with pytest.raises(PoelError, match="answered HTTP 404"):
        LlavaInterpreter(server=llama_server + "/nope", api="openai")
    with pytest.raises(PoelError, match="cannot reach the OpenAI-compatible server"):
        LlavaInterpreter(server=f"http://127.0.0.1:{free_port}", api="openai", timeout=5)


# ---------------------------------------------------------------------- Ollama (stand-in server)
def test_ollama_request_shapes(ollama):
    interp = LlavaInterpreter(server=ollama.url, api="ollama")
    assert interp.model_name == "llava:7b-v1.5-q4_0" and interp.takes_images
    image = np.zeros((64, 64, 3), np.uint8)
    image[:, :32] = (0, 0, 255)  # left half blue
    result = interp.interpret("learn to manipulate blue objects", OBJECTS, image)
    assert result.relevant == ("blue_cube",) and result.model == "llava:7b-v1.5-q4_0"
    req = ollama.requests[-1]
    assert req["stream"] is False and req["model"] == "llava:7b-v1.5-q4_0"
    assert req["format"]["properties"]["relevant"]["items"]["enum"] == NAMES
    assert [m["role"] for m in req["messages"]] == ["system", "user"]
    assert "blue_cube" in req["messages"][1]["content"]
    assert req["options"]["temperature"] == 0.0 and req["options"]["num_predict"] == 256
    (png,) = ollama.images
    assert png.format == "PNG" and png.size == (336, 336)
    assert png.convert("RGB").getpixel((10, 10)) == (0, 0, 255) and png.convert("RGB").getpixel((330, 10)) == (0, 0, 0)


def test_ollama_text_model_gets_no_image(fake_ollama):
    fake = fake_ollama(models=("smollm2",), vision=False)
    try:
        interp = LlavaInterpreter(server=fake.url, api="ollama", model="smollm2")
        interp.interpret("learn to lift the red cube", OBJECTS, np.zeros((8, 8, 3), np.uint8))
        assert not interp.takes_images and "images" not in fake.requests[-1]["messages"][-1] and not fake.images
    finally:
        fake.close()


def test_ollama_invalid_answer_is_retried_with_the_reason(ollama):
    ollama.script = ["Sure! The blue cube.", json.dumps({"rationale": "blue things", "relevant": ["blue_cube"]})]
    interp = LlavaInterpreter(server=ollama.url, api="ollama")
    result = interp.interpret("learn to manipulate blue objects", OBJECTS)
    assert interp.last.attempts == 2 and result.interpreter == "llava" and result.relevant == ("blue_cube",)
    retry = ollama.requests[-1]["messages"]
    assert [m["role"] for m in retry] == ["system", "user", "assistant", "user"]
    assert retry[2]["content"] == "Sure! The blue cube." and "not JSON" in retry[3]["content"]


def test_ollama_stray_names_then_fallback(ollama):
    bad = json.dumps({"rationale": "the ball", "relevant": ["yellow_ball"]})
    ollama.script = [bad, bad]
    interp = LlavaInterpreter(server=ollama.url, api="ollama")
    result = interp.interpret("learn to manipulate blue objects", OBJECTS)
    assert interp.last.fell_back and result.interpreter == "rule" and result.relevant == ("blue_cube",)
    assert "not detected" in result.rationale


def test_ollama_missing_model_and_timeout(ollama, fake_ollama):
    with pytest.raises(PoelError, match="has no model 'llava:13b'") as info:
        LlavaInterpreter(server=ollama.url, api="ollama", model="llava:13b")
    assert info.value.hint == "pull it with: ollama pull llava:13b"
    slow = fake_ollama(delay=1.0)
    try:
        with pytest.raises(PoelError, match="did not answer within 0.2 s"):
            LlavaInterpreter(server=slow.url, api="ollama", timeout=0.2)
    finally:
        slow.close()
