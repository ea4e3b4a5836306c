"""Options, environment variables and answer parsing: the checks that need no model."""

from __future__ import annotations

import re

import pytest
from poel_llm_llava.answer import InvalidAnswer, parse_answer
from poel_llm_llava.prompt import answer_schema, object_views, user_message
from poel_llm_llava.settings import Settings, smollm2_path
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError
from poel_core.records import Detection

NAMES = ("red_cube", "green_cube", "blue_cube", "left_box", "right_box")


def test_environment_variables_and_options():
    env = {"POEL_LLAVA_SERVER": "http://127.0.0.1:11434", "POEL_LLAVA_MODEL": "llava:7b-v1.5-q4_0"}
    s = Settings.from_options(env=env)
    assert s.backend == "ollama" and s.model == "llava:7b-v1.5-q4_0"  # api guessed from Ollama's port
    s = Settings.from_options(env={**env, "POEL_LLAVA_API": "openai"})
    assert s.backend == "openai"
    s = Settings.from_options(env=env, server="http://127.0.0.1:8080", timeout="5", retries=0, vision=True)
    assert s.backend == "openai" and s.timeout == 5.0 and s.retries == 0 and s.vision == "true"
    assert Settings.from_options(env={"POEL_LLAVA_MODEL": "/m.gguf", "POEL_LLAVA_MMPROJ": "/p.gguf"}).backend == "local"


@pytest.mark.parametrize(
    "options,needle",
    [
        ({}, "no model to ask"),
        ({"model": "x", "modle": "y"}, "no option 'modle'"),
        ({"server": "localhost:11434"}, "not an http(s) URL"),
        ({"server": "http://h:1", "api": "vllm"}, "unknown api"),
        ({"server": "http://h:1", "mmproj": "p.gguf"}, "mmproj applies to an in-process model"),
        ({"model": "m", "on_failure": "ignore"}, "unknown on_failure"),
        ({"model": "m", "retries": "1.5"}, "whole number"),
        ({"model": "m", "timeout": "soon"}, "expects a number"),
        ({"model": "m", "vision": "maybe"}, "auto, true or false"),
    ],
)
def test_bad_options_are_config_errors(options, needle):
    with pytest.raises(ConfigError, match=re.escape(needle)) as info:
        Settings.from_options(env={}, **options)
    assert info.value.hint


def test_unknown_option_suggests_the_close_one():
    with pytest.raises(ConfigError) as info:
        Settings.from_options(env={}, model="m", max_token=5)
    assert info.value.hint == "did you mean 'max_tokens'?"


def test_smollm2_alias_resolves_to_the_wheel_file(smollm2):
    assert smollm2_path() == smollm2
    assert Settings.from_options(env={}, model="smollm2").model_path() == smollm2


def test_schema_enumerates_the_detected_names():
    schema = answer_schema(NAMES)
    assert schema["properties"]["relevant"]["items"]["enum"] == list(NAMES)
    assert schema["properties"]["relevant"]["maxItems"] == len(NAMES)
    assert schema["required"] == ["rationale", "relevant"]


def test_prompt_lists_names_colours_sizes_positions():
    views = object_views([Detection("blue_cube", (0, 0, 4, 4), 0.9, (0.5, -0.15, 0.025), "blue", "cube")])
    text = user_message("Learn to lift it", views, with_image=True)
    assert '"Learn to lift it"' in text and "- blue_cube: blue cube, at x=0.50 y=-0.15 z=0.03 m" in text
    assert "image" in text
    scene = user_message("x", object_views(DEFAULT_SCENE.objects, {"red_cube": (0.68, 0.0, 0.025)}), False)
    assert "- red_cube: red cube, size 5 x 5 x 5 cm, at x=0.68" in scene and "image" not in scene


def test_parse_answer_accepts_and_orders():
    a = parse_answer('{"rationale": " blue  ones ", "relevant": ["blue_cube", "red_cube", "blue_cube"]}', NAMES)
    assert a.relevant == ("red_cube", "blue_cube") and a.rationale == "blue ones"
    fenced = '```json\n{"rationale": "none fits", "relevant": []}\n```'
    assert parse_answer(fenced, NAMES).relevant == ()


@pytest.mark.parametrize(
    "text,finish,needle",
    [
        ("", None, "empty"),
        ('{"rationale": "x", "relevant": ["red_cube"]}', "length", "cut off"),
        ("the blue cube", None, "not JSON"),
        ('["blue_cube"]', None, "not an object"),
        ('{"rationale": "  ", "relevant": []}', None, "no rationale"),
        ('{"rationale": "x", "relevant": "blue_cube"}', None, "not a list"),
        ('{"rationale": "x", "relevant": ["blue cube"]}', None, "not detected: ['blue cube']"),
    ],
)
def test_parse_answer_rejects(text, finish, needle):
    with pytest.raises(InvalidAnswer, match=re.escape(needle)):
        parse_answer(text, NAMES, finish)
