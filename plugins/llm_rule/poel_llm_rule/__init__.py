"""The ``rule`` purpose interpreter: a deterministic stand-in for the LLM."""

from .rule import RuleInterpreter

__all__ = ["RuleInterpreter"]
