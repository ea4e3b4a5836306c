"""Scene mode's choice: Whisper's best guess, or a sentence of the scene grammar that Whisper finds nearly as likely.

Whisper tiny.en's best guess is sometimes a near miss of a purpose the
scene grammar (:mod:`poel_stt_speech.grammar`) contains: "lift the cubes
except the green one" comes back as "lift the cube next step to the green
one", "grasp the red cube" as "press the red cube". The right sentence is
often among the beam's other hypotheses, and when it is not, sphinx
decoding the same clip against the grammar often finds it. Choosing by
spelling (the grammar sentence nearest in edit distance) picked wrong
objects; here the audio decides, through Whisper's own scores:

1. the best-scored of Whisper's N best hypotheses that the grammar
   accepts, if its mean log-probability per token is within ``margin``
   of the best hypothesis';
2. otherwise the second opinion's grammar sentence (sphinx), scored by
   Whisper under forced decoding, if it is within ``margin`` of the best
   hypothesis scored the same way;
3. otherwise Whisper's best hypothesis: a purpose in free words stays as
   said.

``margin`` is a prior for the scene grammar in nats per token. On the
benchmark's clips (3 voices, ``poel bench speech``) the misheard grammar
purposes that step 2 repairs lie 0.8 to 1.5 nats per token below
Whisper's best guess; sphinx's forced sentence for a free-word purpose or
a distractor lies 1.9 (one with the right objects anyway) and mostly 3.6
to 7.8 below, and on two voices the benchmark does not use (en-us+m3,
en-gb) no lower than 2.8. The default 2.0 sits between 1.5 and 2.8. A
distractor stays what Whisper heard, and the purpose-or-not check
refuses it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from poel_stt_speech.grammar import words_of

from .decoding import Hypothesis, written
from .plugin import MARGIN


@dataclass(frozen=True)
class Choice:
    """The sentence scene mode returns, its score, and which step chose it."""

    text: str
    logprob: float
    source: str  # "whisper": the best guess; "n-best": a grammar hypothesis of the beam; "sphinx": the second opinion


def choose(hypotheses: Sequence[Hypothesis], accepts: Callable[[list[str]], bool],
           second_opinion: Callable[[], list[str] | None], score: Callable[[Sequence[str]], list[float]],
           margin: float = MARGIN) -> Choice | None:
    """Pick the sentence (see the module docstring); None when Whisper heard nothing.

    ``hypotheses`` are best first; ``accepts`` tells a grammar sentence's
    words; ``second_opinion`` gives another recogniser's grammar sentence
    (called only when no hypothesis qualifies); ``score`` is Whisper's
    forced mean log-probability per token of each text.
    """
    if not hypotheses:
        return None
    best = hypotheses[0]
    for hyp in hypotheses:
        if best.logprob - hyp.logprob > margin:
            break
        if accepts(words_of(hyp.text)):
            return Choice(hyp.text, hyp.logprob, "whisper" if hyp is best else "n-best")
    words = second_opinion()
    if words and accepts(words):
        mine, theirs = score([best.text, written(words)])
        if mine - theirs <= margin:
            return Choice(" ".join(words), theirs, "sphinx")
    return Choice(best.text, best.logprob, "whisper")
