"""POEL's Whisper speech backend: purposes said in the user's own words, decoded offline."""

__version__ = "0.1.0"
