"""Scene mode's choice between Whisper's best guess and a scene-grammar sentence, on real audio and tiny.en."""

from __future__ import annotations

import numpy as np
import pytest
from poel_stt_speech import audio
from poel_stt_speech.grammar import words_of
from poel_stt_speech.synth import Voice
from poel_stt_whisper.backend import scene_grammar
from poel_stt_whisper.decoding import Decoding, Hypothesis, written
from poel_stt_whisper.grammar_choice import MARGIN, choose
from poel_stt_whisper.prompt import initial_prompt
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import PoelError
from poel_core.registry import create
from poel_core.speech import scene_vocabulary

VOCABULARY = tuple(scene_vocabulary(DEFAULT_SCENE.objects))
KLATT, US = Voice(), Voice("en-us")


def _relevant(text: str) -> set[str]:
    return set(create("interpreter", "rule").interpret(text, list(DEFAULT_SCENE.objects)).relevant)


def _samples(path) -> np.ndarray:
    return audio.load(path).samples.astype(np.float32) / 32768.0  # (N,) at 16 kHz


# ------------------------------------------------------------------ the rule, on given hypotheses
def _never(*_):
    raise AssertionError("not to be called")


def test_a_grammar_hypothesis_of_the_beam_wins_within_the_margin():
    beam = [Hypothesis("Press the red cube.", -0.5), Hypothesis("Grasp the red cube.", -0.9)]
    got = choose(beam, scene_grammar(VOCABULARY).accepts, _never, _never)
    assert (got.text, got.source) == ("Grasp the red cube.", "n-best")


def test_a_grammar_hypothesis_beyond_the_margin_loses():
    beam = [Hypothesis("Press the red cube.", -0.5), Hypothesis("Grasp the red cube.", -0.6 - MARGIN)]
    got = choose(beam, scene_grammar(VOCABULARY).accepts, lambda: None, _never)
    assert (got.text, got.source) == ("Press the red cube.", "whisper")


@pytest.mark.parametrize("gap,source", [(MARGIN - 0.1, "sphinx"), (MARGIN + 0.1, "whisper")])
def test_the_second_opinion_wins_only_when_whisper_scores_it_within_the_margin(gap, source):
    scored = []

    def score(texts):
        scored.append(list(texts))
        return [-1.0, -1.0 - gap]

    beam = [Hypothesis("Lift the cube next step to the green one.", -0.2)]
    words = "lift the cubes except the green one".split()
    got = choose(beam, scene_grammar(VOCABULARY).accepts, lambda: words, score)
    assert got.source == source and scored == [[beam[0].text, "Lift the cubes except the green one."]]


def test_nothing_heard_is_no_choice():
    assert choose([], scene_grammar(VOCABULARY).accepts, _never, _never) is None


# ------------------------------------------------------------------ the real model
def test_the_best_hypothesis_is_fasterwhispers_transcript(whisper, say):
    clip = say("push the green cube", US)
    plain = create("speech", "whisper", grammar=False)  # faster-whisper's transcribe, same prompt and beam
    decoding = Decoding(whisper.model, _samples(clip), initial_prompt(VOCABULARY))
    beam = decoding.nbest(whisper.beam_size)
    assert len(beam) > 1 and beam[0].logprob >= max(h.logprob for h in beam)
    assert " ".join(words_of(beam[0].text)) == plain.transcribe(clip).text


def test_forced_scores_prefer_what_was_said(whisper, say):
    decoding = Decoding(whisper.model, _samples(say("pick up the red cube", US)), initial_prompt(VOCABULARY))
    said, other = decoding.score([written("pick up the red cube".split()), written("push the blue box".split())])
    assert said > other + 1.0  # nats per token


def test_a_misheard_exclusion_is_repaired_by_the_scene_grammar(whisper, say):
    clip = say("lift the cubes except the green one", KLATT)
    alone = create("speech", "whisper", grammar=False).transcribe(clip).text
    assert _relevant(alone) != {"red_cube", "blue_cube"}  # tiny.en alone: "the cube next step to ..."
    got = whisper.transcribe(clip)
    assert got.text == "lift the cubes except the green one" and whisper.last_choice.source == "sphinx"
    assert 0.0 < got.confidence < 1.0


# Whisper's beam for this clip can hold "The red box, reach it." a hair above "The grey box, reach it."
# (-0.338 vs -0.343 nats per token on one machine): the scene has no red box, so the scene-exact grammar
# refuses the first and the beam's grammar sentence is the grey box either way.
def test_a_grammar_sentence_of_the_beam_replaces_a_near_miss(whisper, say):
    clip = say("the grey box, reach it", KLATT)
    alone = create("speech", "whisper", grammar=False).transcribe(clip).text
    assert _relevant(alone) != {"right_box"}  # tiny.en alone: "that red box, reach it"
    got = whisper.transcribe(clip)
    assert got.text == "the grey box reach it" and whisper.last_choice.source == "n-best"


def test_a_purpose_in_free_words_stays_as_said(whisper, say):
    got = whisper.transcribe(say("I'd like it to practise with the green block", US))
    assert whisper.last_choice.source == "whisper" and "block" in got.text
    assert _relevant(got.text) == {"green_cube"}


def test_a_distractor_is_not_turned_into_a_grammar_purpose(whisper, say):
    # sphinx reads this against the grammar as "lift a thing other than blue"; Whisper finds that unlikely
    with pytest.raises(PoelError, match="no purpose"):
        whisper.transcribe(say("my favourite colour is blue", KLATT))
    assert whisper.last_choice.source == "whisper"


def test_without_a_second_opinion_only_the_beam_is_used(say):
    stt = create("speech", "whisper", second_opinion="none")
    clip = say("lift the cubes except the green one", KLATT)
    assert stt._sphinx_sentence(audio.load(clip), VOCABULARY) is None
    assert stt.transcribe(clip).text != "lift the cubes except the green one"
