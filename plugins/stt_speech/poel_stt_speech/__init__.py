"""Speech to text for POEL purposes: offline PocketSphinx (``sphinx``), and Whisper/Vosk on local models."""

from .sphinx import SphinxSpeech

__all__ = ["SphinxSpeech"]
