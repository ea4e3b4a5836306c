"""The ``poel`` command line: built-in commands plus commands from plugins."""

from .main import main

__all__ = ["main"]
