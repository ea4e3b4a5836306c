"""The ``sphinx`` speech backend: CMU PocketSphinx, fully offline, two modes.

* ``scene`` (default): decode against the grammar of purpose sentences
  built from the scene vocabulary (:mod:`.grammar`), compiled to a word
  automaton (:mod:`.automaton`). The search only follows word sequences a
  purpose can take, which is what makes a synthetic or accented voice
  recognisable at all; a result that is not a whole sentence is replaced
  by the best whole sentence of the n-best list, or refused.
* ``open``: sphinx's general US-English trigram language model, for
  sentences the grammar does not cover; far less accurate on short
  commands.

The acoustic model, dictionary and language model are the US-English set
that pocketsphinx ships (SpeechRecognition's copy for ``recognize_sphinx``
when that is missing; it scored lower on the phrase set). One decoder is
loaded per backend and reused; each distinct vocabulary compiles its
grammar once. Leading and trailing quiet is trimmed before decoding
(see :meth:`.audio.Clip.trimmed`), and the cepstral mean is taken from each
clip alone, so a clip is heard the same whatever was decoded before it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, MissingDependencyError, PoelError
from poel_core.records import Purpose
from poel_core.speech import scene_vocabulary

from . import audio as audio_io
from .automaton import WordDFA
from .grammar import grammar_words, lexicon, rules

MODES = ("scene", "open")
FILLERS = {"<s>", "</s>", "<sil>", "<unk>"}
NOTHING_HINT = {
    "scene": "speak a purpose about the scene, such as 'pick up the red cube', or try --mode open",
    "open": "speak clearly and close to the microphone, or use --mode scene",
}


@dataclass(frozen=True)
class ModelFiles:
    """Paths of one sphinx model: acoustic model directory, language model, pronunciation dictionary."""

    hmm: str
    lm: str
    dictionary: str

    @classmethod
    def find(cls, hmm: str | None = None, lm: str | None = None, dictionary: str | None = None) -> ModelFiles:
        """pocketsphinx's bundled en-US model, else SpeechRecognition's copy; explicit paths win."""
        base = _bundled_model()
        files = cls(hmm or base.hmm, lm or base.lm, dictionary or base.dictionary)
        for label, path in (("acoustic model", files.hmm), ("language model", files.lm),
                            ("dictionary", files.dictionary)):
            if not Path(path).exists():
                raise ConfigError(f"sphinx {label} {path!r} does not exist",
                                  "pass existing paths as options hmm=DIR, lm=FILE, dictionary=FILE")
        return files


def _bundled_model() -> ModelFiles:
    try:
        from pocketsphinx import get_model_path
    except ImportError as exc:
        raise MissingDependencyError(f"the sphinx backend needs pocketsphinx: {exc}",
                                     "install it with: pip install pocketsphinx") from exc
    root = Path(get_model_path()) / "en-us"
    if (root / "en-us").is_dir():
        return ModelFiles(str(root / "en-us"), str(root / "en-us.lm.bin"), str(root / "cmudict-en-us.dict"))
    try:
        import speech_recognition as sr
    except ImportError as exc:
        raise MissingDependencyError(f"pocketsphinx has no en-us model and SpeechRecognition is missing: {exc}",
                                     "reinstall pocketsphinx, or pip install SpeechRecognition") from exc
    data = Path(sr.__file__).parent / "pocketsphinx-data" / "en-US"
    return ModelFiles(str(data / "acoustic-model"), str(data / "language-model.lm.bin"),
                      str(data / "pronounciation-dictionary.dict"))


class SphinxSpeech:
    """Audio -> :class:`Purpose` with PocketSphinx (see the module docstring for the modes).

    ``confidence`` is the mean posterior probability of the recognised
    words, and None when the sentence came from the n-best list (sphinx
    gives no posterior for those). Options: ``mode``; ``hmm``, ``lm``,
    ``dictionary`` (model paths); ``decoder`` (extra pocketsphinx
    settings); ``nbest`` (how deep to look for a whole sentence).
    """

    name = "sphinx"

    def __init__(self, mode: str = "scene", hmm: str | None = None, lm: str | None = None,
                 dictionary: str | None = None, decoder: dict[str, Any] | None = None, nbest: int = 50) -> None:
        if mode not in MODES:
            raise ConfigError(f"unknown speech mode {mode!r}", f"choose one of: {', '.join(MODES)}")
        self.mode = mode
        self.files = ModelFiles.find(hmm, lm, dictionary)
        self.decoder_options = dict(decoder or {})  # extra pocketsphinx settings, e.g. {"beam": 1e-60}
        self.nbest = nbest
        self._decoder: Any = None
        self._cmn_start: str | None = None
        self._grammars: dict[tuple[str, ...], tuple[str, WordDFA]] = {}

    # ------------------------------------------------------------------ public
    def transcribe(self, audio: str | Path | audio_io.Clip, vocabulary: Sequence[str] | None = None) -> Purpose:
        """Recognise a spoken purpose; ``vocabulary`` defaults to the words of the core's default scene."""
        clip = (audio if isinstance(audio, audio_io.Clip) else audio_io.load(audio)).require_sound().trimmed()
        decoder, dfa = self._ready(vocabulary)
        self._normalise_to(decoder, clip)
        decoder.start_utt()
        decoder.process_raw(clip.raw, False, True)
        decoder.end_utt()
        hyp = decoder.hyp()
        segments = [s for s in (decoder.seg() if hyp is not None else ()) if not _filler(s.word)]
        words = [_word(s.word) for s in segments]
        confidence = sum(s.prob for s in segments) / len(segments) if segments else None  # mean word posterior
        if dfa is not None and words and not dfa.accepts(words):
            # the search ended inside a sentence: take the best whole sentence of the n-best list
            partial, words, confidence = " ".join(words), self._best_sentence(decoder, dfa), None
            if not words:
                raise PoelError(f"no purpose recognised in {clip.source} (the closest match, {partial!r}, "
                                "is not a whole sentence)", NOTHING_HINT[self.mode])
        if not words:
            raise PoelError(f"no purpose recognised in {clip.source}", NOTHING_HINT[self.mode])
        return Purpose(text=" ".join(words), source="speech",
                       confidence=None if confidence is None else round(float(confidence), 3))

    def _normalise_to(self, decoder: Any, clip: audio_io.Clip) -> None:
        """Set the cepstral mean from this clip alone, so a result never depends on earlier clips.

        pocketsphinx updates its mean estimate live across utterances; a
        feature-only pass from a fixed start makes every transcription a
        function of its own audio (the same in ``poel listen`` as in a
        benchmark loop) at the cost of computing the features twice.
        """
        if self._cmn_start is None:
            self._cmn_start = decoder.get_cmn()
        decoder.set_cmn(self._cmn_start)
        decoder.start_utt()
        decoder.process_raw(clip.raw, True, True)  # no search: features (and the mean) only
        decoder.end_utt()

    def _best_sentence(self, decoder: Any, dfa: WordDFA) -> list[str]:
        for i, alt in enumerate(decoder.nbest()):
            if i >= self.nbest:
                break
            words = [_word(t) for t in alt.hypstr.split() if not _filler(t)]
            if dfa.accepts(words):
                return words
        return []

    # ------------------------------------------------------------------ decoder
    def _ready(self, vocabulary: Sequence[str] | None) -> tuple[Any, WordDFA | None]:
        """The decoder with the right search active, and the grammar's automaton in scene mode."""
        decoder = self._load()
        if self.mode == "open":
            return decoder, None
        vocab = tuple(vocabulary) if vocabulary else tuple(scene_vocabulary(DEFAULT_SCENE.objects))
        if vocab not in self._grammars:
            lex = lexicon(vocab, known=lambda w: decoder.lookup_word(w) is not None)
            missing = sorted(w for w in grammar_words(lex) if decoder.lookup_word(w) is None)
            if missing:  # the fixed phrasings are dictionary words; this guards a custom dictionary
                raise ConfigError(f"the sphinx dictionary has no pronunciation for: {', '.join(missing)}",
                                  "use a dictionary that covers them (option dictionary=FILE)")
            dfa = WordDFA.compile(rules(lex), "purpose")
            name = f"purpose{len(self._grammars)}"
            start, final, transitions = dfa.transitions()
            decoder.add_fsg(name, decoder.create_fsg(name, start, final, transitions))
            self._grammars[vocab] = (name, dfa)
        name, dfa = self._grammars[vocab]
        decoder.activate_search(name)
        return decoder, dfa

    def _load(self) -> Any:
        if self._decoder is None:
            try:
                from pocketsphinx import Decoder
            except ImportError as exc:
                raise MissingDependencyError(f"the sphinx backend needs pocketsphinx: {exc}",
                                             "install it with: pip install pocketsphinx") from exc
            options = {"hmm": self.files.hmm, "dict": self.files.dictionary, "bestpath": True,
                       "lm": self.files.lm if self.mode == "open" else None,
                       "logfn": os.devnull, **self.decoder_options}
            try:
                self._decoder = Decoder(**options)
            except (RuntimeError, ValueError, KeyError) as exc:
                raise ConfigError(f"pocketsphinx rejected its settings ({exc})",
                                  "check the decoder options and model paths") from exc
        return self._decoder


def _filler(token: str) -> bool:
    """Silence and noise tokens: <sil>, [NOISE], [SPEECH], ++BREATH++ ..."""
    return token in FILLERS or token[:1] in "<[+"


def _word(token: str) -> str:
    """'to(3)' (a pronunciation variant) -> 'to'."""
    return token.split("(", 1)[0]
