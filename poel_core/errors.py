"""Errors that carry a fix: the CLI prints ``error: <message> (<hint>)`` on one line and exits 2, not a traceback."""

from __future__ import annotations


class PoelError(Exception):
    """A problem the user can fix; ``hint`` says how."""

    exit_code = 2

    def __init__(self, message: str, hint: str = "") -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self) -> str:
        return f"{self.message} ({self.hint})" if self.hint else self.message


class UnknownBackendError(PoelError, LookupError):
    """A backend name that no loaded plugin registered."""


class DuplicateBackendError(PoelError):
    """Two plugins registered a backend of one kind under the same name."""


class PluginLoadError(PoelError):
    """A plugin failed to import or to validate (raised in strict mode)."""


class ConfigError(PoelError, KeyError):
    """A configuration key or value that does not exist or does not parse."""

    def __str__(self) -> str:  # KeyError would repr() the message otherwise
        return PoelError.__str__(self)


class MissingDependencyError(PoelError, ImportError):
    """A backend whose optional dependency is not installed."""


def missing_dependency(package: str, plugin: str, exc: BaseException) -> MissingDependencyError:
    """Turn an ImportError inside a backend factory into an install hint."""
    return MissingDependencyError(f"the {plugin} plugin needs '{package}', which failed to import: {exc}",
                                  f"install it with: pip install {package}")
