"""Speech to text for POEL purposes: offline PocketSphinx (``sphinx``) and Vosk on a local model."""

from .sphinx import SphinxSpeech

__all__ = ["SphinxSpeech"]
