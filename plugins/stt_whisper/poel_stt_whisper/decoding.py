"""Whisper's N best sentences for one clip, and how likely Whisper finds any other sentence.

faster-whisper's ``transcribe`` returns one transcript. Scene mode needs
more (:mod:`.grammar_choice`): the several hypotheses of the beam with
their scores, and the score Whisper gives a sentence it did not choose
(the scene grammar's, from sphinx). Both use the CTranslate2 model that
faster-whisper holds, on one encoding of the clip:

* :meth:`Decoding.nbest`: ``Whisper.generate`` with ``num_hypotheses``;
* :meth:`Decoding.score`: ``Whisper.align``, whose ``text_token_probs``
  are the probabilities of a given sentence's tokens under forced
  decoding, from the same prompt.

A score is the mean log-probability per token (nats), the quantity
faster-whisper reports as ``avg_logprob``, so sentences of different
lengths compare. The prompt, features and "no speech" rule are faster-whisper's own
(``get_prompt``, ``pad_or_trim``, no-speech probability above 0.6 with a
mean log-probability below -1), so the best hypothesis is the transcript
``transcribe`` would give with the same beam. Only the first 30 s are
decoded: :meth:`Decoding.fits` tells the caller when to use
``transcribe`` instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: faster-whisper's defaults for dropping a window as silence.
NO_SPEECH_PROB, NO_SPEECH_LOGPROB = 0.6, -1.0
SAMPLE_RATE = 16000
HOP = 160  # samples per feature frame


@dataclass(frozen=True)
class Hypothesis:
    """One sentence Whisper proposes, with its mean log-probability per token (EOT included)."""

    text: str
    logprob: float


class Decoding:
    """One clip encoded once, for the N-best search and for scoring sentences against it."""

    def __init__(self, model: Any, samples: np.ndarray, prompt: str | None = None, hotwords: str | None = None,
                 language: str = "en") -> None:
        from faster_whisper.audio import pad_or_trim
        from faster_whisper.tokenizer import Tokenizer

        self.model = model  # faster_whisper.WhisperModel; .model is the ctranslate2.models.Whisper
        self.tokenizer = Tokenizer(model.hf_tokenizer, model.model.is_multilingual, task="transcribe",
                                   language=language)
        self.frames = min(len(samples) // HOP, model.feature_extractor.nb_max_frames)
        features = pad_or_trim(model.feature_extractor(samples))  # (n_mels, 3000): a 30 s window
        self.encoded = model.encode(features)  # StorageView (1, 1500, d_model)
        previous = self.tokenizer.encode(" " + prompt.strip()) if prompt else []
        self.start = model.get_prompt(self.tokenizer, previous, without_timestamps=True, hotwords=hotwords)

    @staticmethod
    def fits(samples: np.ndarray) -> bool:
        """Whether the clip is one Whisper window (30 s), which is all this class decodes."""
        return len(samples) <= 30 * SAMPLE_RATE

    def nbest(self, beam_size: int = 5) -> list[Hypothesis]:
        """The beam's hypotheses, best first (as many as the beam is wide); [] when Whisper hears no speech."""
        result = self.model.model.generate(
            self.encoded, [self.start], beam_size=beam_size, num_hypotheses=beam_size, return_scores=True,
            return_no_speech_prob=True, max_length=self.model.max_length)[0]
        hypotheses = []
        for tokens, score in zip(result.sequences_ids, result.scores, strict=True):
            # CTranslate2's score is the summed log-probability over len(tokens); faster-whisper counts EOT too
            logprob = score * len(tokens) / (len(tokens) + 1)
            text = self.tokenizer.decode(tokens).strip()
            if text:
                hypotheses.append(Hypothesis(text, logprob))
        if not hypotheses or (result.no_speech_prob > NO_SPEECH_PROB
                              and hypotheses[0].logprob < NO_SPEECH_LOGPROB):
            return []
        return hypotheses

    def score(self, texts: Sequence[str]) -> list[float]:
        """Mean log-probability per token of each text, forced after the same prompt (EOT not included)."""
        import ctranslate2

        tokens = [self.tokenizer.encode(" " + t.strip()) for t in texts]
        encoded = np.array(self.encoded)  # (1, 1500, d_model); align wants one row per text
        batch = ctranslate2.StorageView.from_array(np.ascontiguousarray(np.repeat(encoded, len(texts), axis=0)))
        results = self.model.model.align(batch, self.start, tokens, [max(self.frames, 1)] * len(texts))
        return [float(np.mean(np.log(np.maximum(r.text_token_probs, 1e-30)))) for r in results]


def written(words: Sequence[str]) -> str:
    """A grammar sentence as Whisper writes one ('pick up the red cube' -> 'Pick up the red cube.')."""
    text = " ".join(words)
    return text[:1].upper() + text[1:] + "." if text else ""
