"""The purpose grammar: lexicon roles, the word automaton, and agreement with pocketsphinx's JSGF compiler."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from poel_stt_speech.automaton import WordDFA
from poel_stt_speech.grammar import grammar_words, jsgf, lexicon, rules, words_of
from poel_stt_speech.phrases import load_phrases
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.speech import scene_vocabulary

LEX = lexicon(scene_vocabulary(DEFAULT_SCENE.objects))
DFA = WordDFA.compile(rules(LEX), "purpose")

REJECTED = [
    "learn to manipulate blue object",  # a singular count noun needs a determiner
    "pick up the red and green cube",  # two colours, one cube
    "cube red pick up",
    "move the brown",
    "the red cube",  # a noun phrase is not a purpose
    "onto a green box",
    "pick up the purple cube",  # not a colour of the scene
    "reach the red box",  # a colour of the scene, but no box is red
    "the red box, reach it",
    "learn to manipulate red boxes",
    "pick up the red and grey cubes",  # grey is a box's colour
    "learn to dance",
    "",
]


def test_lexicon_sorts_scene_words():
    assert set(LEX.colours) == {"red", "green", "blue", "brown", "grey"}
    assert {"cube", "box", "object"} <= set(LEX.singular)
    assert {"cubes", "boxes", "objects"} <= set(LEX.plural)
    assert not {"the", "all", "except", "and"} & set(LEX.words)  # function words are the grammar's own


def test_lexicon_keeps_each_named_kind_to_its_own_colours():
    assert set(LEX.pairs) == {("red", "cube"), ("green", "cube"), ("blue", "cube"), ("brown", "box"), ("grey", "box")}
    assert LEX.colours_of("box") == ("brown", "grey") and LEX.colours_of("object") == LEX.colours
    words_only = lexicon(["red", "cube", "box"])  # a vocabulary without names: every noun takes every colour
    assert words_only.pairs == ()
    assert WordDFA.compile(rules(words_only), "purpose").accepts(words_of("reach the red box"))
    odd = lexicon(["red", "object", "blue", "cube", "red object", "blue cube"])  # an object whose kind is "object"
    assert odd.colours_of("object") == ("red", "blue")  # a generic noun still takes every colour


def test_lexicon_adds_regular_plurals_and_drops_unknown_words():
    known = {"ball", "balls", "glass", "glasses", "yellow"}
    lex = lexicon(["yellow", "ball", "glass", "zzyzx"], known=lambda w: w in known)
    assert "balls" in lex.plural and "glasses" in lex.plural
    assert "zzyzx" not in lex.words
    assert lex.colours == ("yellow",)


@pytest.mark.parametrize("text", [p.text for p in load_phrases()])
def test_every_test_phrase_is_a_sentence(text):
    assert DFA.accepts(words_of(text))


@pytest.mark.parametrize("text", REJECTED)
def test_non_sentences_are_rejected(text):
    assert not DFA.accepts(words_of(text))


def test_pocketsphinx_jsgf_compiler_agrees_with_the_automaton():
    """Our compiler and pocketsphinx's read the same rules the same way (on accepted and rejected sentences)."""
    from pocketsphinx import Jsgf, LogMath

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "purpose.gram"
        path.write_text(jsgf(LEX))
        grammar = Jsgf(str(path))
        fsg = grammar.build_fsg(grammar.get_rule("purpose.purpose"), LogMath(), 1.0)
        out = Path(tmp) / "purpose.fsg"
        fsg.writefile(str(out))
        start, final, arcs = _read_fsg(out.read_text())
    for text in [p.text for p in load_phrases()] + REJECTED:
        words = words_of(text)
        assert _fsg_accepts(start, final, arcs, words) == DFA.accepts(words), text


def test_automaton_is_small_and_its_transitions_are_distributions():
    start, final, transitions = DFA.transitions()
    assert start == 0 and final == len(DFA.arcs)
    assert len(DFA.arcs) < 200  # minimised: pocketsphinx's own JSGF graph has over a thousand states
    totals: dict[int, float] = {}
    for t in transitions:
        totals[t[0]] = totals.get(t[0], 0.0) + t[2]
    assert all(abs(v - 1.0) < 1e-9 for v in totals.values())
    assert DFA.vocabulary <= grammar_words(LEX)


def test_automaton_compiles_jsgf_operators():
    dfa = WordDFA.compile({"s": "[please] (pick up | lift) <thing>+ [now]", "thing": "cube | box"}, "s")
    assert dfa.accepts("pick up cube".split())
    assert dfa.accepts("please lift cube box cube now".split())
    assert not dfa.accepts("please now".split())
    assert not dfa.accepts("lift".split())
    star = WordDFA.compile({"s": "a (b)* c"}, "s")
    assert star.accepts("a c".split()) and star.accepts("a b b b c".split())
    assert len(star.arcs) == 3  # minimal: before a, the b-loop, after c


def test_automaton_rejects_recursive_and_undefined_rules():
    with pytest.raises(ValueError, match="recursive"):
        WordDFA.compile({"s": "a <s>"}, "s")
    with pytest.raises(ValueError, match="not defined"):
        WordDFA.compile({"s": "a <t>"}, "s")


def test_every_grammar_word_has_a_sphinx_pronunciation(sphinx_scene):
    decoder = sphinx_scene._load()
    assert [w for w in sorted(grammar_words(LEX)) if decoder.lookup_word(w) is None] == []


def _read_fsg(text: str) -> tuple[int, int, dict[int, list[tuple[int, str | None]]]]:
    start = final = -1
    arcs: dict[int, list[tuple[int, str | None]]] = {}
    for line in text.splitlines():
        parts = line.split()
        if parts[:1] == ["START_STATE"]:
            start = int(parts[1])
        elif parts[:1] == ["FINAL_STATE"]:
            final = int(parts[1])
        elif parts[:1] in (["TRANSITION"], ["T"]):
            arcs.setdefault(int(parts[1]), []).append((int(parts[2]), parts[4] if len(parts) > 4 else None))
    return start, final, arcs


def _fsg_accepts(start: int, final: int, arcs: dict[int, list[tuple[int, str | None]]], words: list[str]) -> bool:
    def closure(states: set[int]) -> set[int]:
        todo, seen = list(states), set(states)
        while todo:
            for nxt, word in arcs.get(todo.pop(), []):
                if word is None and nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen

    current = closure({start})
    for w in words:
        current = closure({n for s in current for n, word in arcs.get(s, []) if word == w})
    return final in current


def test_the_free_word_purposes_are_outside_the_grammar():
    from poel_stt_speech.phrases import load_free_phrases

    free = load_free_phrases()
    assert len(free) * 3 >= len(free) + len(load_phrases())  # at least a third of the purposes
    assert not [p.text for p in free if DFA.accepts(p.words)]
