"""Entry point of the ``rule`` interpreter plugin."""

from __future__ import annotations

from poel_core import InterpreterBackend, hookimpl


def _make(**options: object):
    from .rule import RuleInterpreter

    return RuleInterpreter(**options)


@hookimpl
def poel_interpreters():
    return [
        InterpreterBackend(
            "rule",
            _make,
            "keyword rules: colours, kinds, plurals, all/everything, exclusions",
            {"text", "exact", "offline"},
        )
    ]
