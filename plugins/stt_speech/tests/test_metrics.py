"""Word error rate."""

from __future__ import annotations

import pytest
from poel_stt_speech.metrics import edit_distance, word_error_rate


@pytest.mark.parametrize(
    "ref,hyp,d",
    [
        ("pick up the red cube", "pick up the red cube", 0),
        ("pick up the red cube", "pick up a red cube", 1),  # substitution
        ("pick up the red cube", "the red cube", 2),  # deletions
        ("lift the cube", "lift the blue cube now", 2),  # insertions
        ("a b", "", 2),
        ("", "a", 1),
    ],
)
def test_edit_distance(ref, hyp, d):
    assert edit_distance(ref.split(), hyp.split()) == d


def test_corpus_wer_weights_by_reference_length():
    refs = [["a", "b", "c", "d"], ["e"]]
    assert word_error_rate(refs, [["a", "b", "c", "d"], []]) == pytest.approx(1 / 5)
    with pytest.raises(ValueError):
        word_error_rate([[]], [[]])
