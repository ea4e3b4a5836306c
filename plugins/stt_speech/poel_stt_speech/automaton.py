"""The purpose grammar as a minimal deterministic word automaton, and its sphinx FSG file.

Handing pocketsphinx the JSGF text gave a finite-state graph of about a
thousand states, mostly empty (epsilon) transitions, on which its search
lost correct sentences ("touch the grey box" -> no result at all). The
same language compiled here to a minimal DFA over words has a few dozen
states and no empty transitions except into the single final state, and
decodes those sentences. The DFA also answers whether a hypothesis is a
whole sentence (the search can end inside one).

Pipeline: JSGF-subset rule expansions (words, ``|``, ``[...]``,
``(...)``, ``*``, ``+``, ``<rule>``, no recursion) -> Thompson NFA ->
subset construction -> Moore minimisation.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

_TOKEN = re.compile(r"<[A-Za-z0-9_]+>|[A-Za-z']+|[][()|*+]")


class _NFA:
    """Thompson construction: states are ints, ``eps`` and ``arcs`` map a state to its successors."""

    def __init__(self) -> None:
        self.eps: list[list[int]] = []
        self.arcs: list[list[tuple[str, int]]] = []

    def state(self) -> int:
        self.eps.append([])
        self.arcs.append([])
        return len(self.eps) - 1


class _Parser:
    """Recursive descent over one rule body; returns (entry, exit) NFA fragments."""

    def __init__(self, nfa: _NFA, table: Mapping[str, str]) -> None:
        self.nfa, self.table = nfa, table

    def rule(self, name: str, stack: tuple[str, ...] = ()) -> tuple[int, int]:
        if name in stack:
            raise ValueError(f"grammar rule <{name}> is recursive: {' -> '.join(stack + (name,))}")
        if name not in self.table:
            raise ValueError(f"grammar rule <{name}> is not defined")
        tokens = _TOKEN.findall(self.table[name])
        frag, pos = self._alternatives(tokens, 0, stack + (name,))
        if pos != len(tokens):
            raise ValueError(f"grammar rule <{name}>: unexpected {tokens[pos]!r}")
        return frag

    def _alternatives(self, toks: list[str], pos: int, stack: tuple[str, ...]) -> tuple[tuple[int, int], int]:
        start, end = self.nfa.state(), self.nfa.state()
        while True:
            (a, b), pos = self._sequence(toks, pos, stack)
            self.nfa.eps[start].append(a)
            self.nfa.eps[b].append(end)
            if pos < len(toks) and toks[pos] == "|":
                pos += 1
                continue
            return (start, end), pos

    def _sequence(self, toks: list[str], pos: int, stack: tuple[str, ...]) -> tuple[tuple[int, int], int]:
        start = cur = self.nfa.state()
        while pos < len(toks) and toks[pos] not in "|)]":
            (a, b), pos = self._item(toks, pos, stack)
            self.nfa.eps[cur].append(a)
            cur = b
        return (start, cur), pos

    def _item(self, toks: list[str], pos: int, stack: tuple[str, ...]) -> tuple[tuple[int, int], int]:
        tok = toks[pos]
        if tok in "([":
            (a, b), pos = self._alternatives(toks, pos + 1, stack)
            close = ")" if tok == "(" else "]"
            if pos >= len(toks) or toks[pos] != close:
                raise ValueError(f"unbalanced {tok!r} in grammar")
            pos += 1
            if tok == "[":
                self.nfa.eps[a].append(b)
        elif tok == "<VOID>":
            a, b = self.nfa.state(), self.nfa.state()  # no path from a to b
            pos += 1
        elif tok.startswith("<"):
            a, b = self.rule(tok[1:-1], stack)
            pos += 1
        else:
            a, b = self.nfa.state(), self.nfa.state()
            self.nfa.arcs[a].append((tok.lower(), b))
            pos += 1
        while pos < len(toks) and toks[pos] in "*+":
            if toks[pos] == "*":
                self.nfa.eps[a].append(b)
            self.nfa.eps[b].append(a)
            pos += 1
        return (a, b), pos


@dataclass(frozen=True)
class WordDFA:
    """A minimal DFA over words: ``arcs[s]`` maps a word to the next state; state 0 starts."""

    arcs: tuple[Mapping[str, int], ...]
    finals: frozenset[int]

    @classmethod
    def compile(cls, table: Mapping[str, str], start: str) -> WordDFA:
        nfa = _NFA()
        entry, exit_ = _Parser(nfa, table).rule(start)
        return _minimise(*_determinise(nfa, entry, exit_))

    def accepts(self, words: Iterable[str]) -> bool:
        state = 0
        for w in words:
            nxt = self.arcs[state].get(w)
            if nxt is None:
                return False
            state = nxt
        return state in self.finals

    @property
    def vocabulary(self) -> set[str]:
        return {w for arcs in self.arcs for w in arcs}

    def transitions(self) -> tuple[int, int, list[tuple[int, int, float] | tuple[int, int, float, str]]]:
        """(start, final, transitions) for ``Decoder.create_fsg``.

        Each state's choices (its words, and ending there) are equally
        likely; sphinx FSGs have one final state, so one extra state is
        reached by an empty transition from every accepting state.
        """
        final = len(self.arcs)
        out: list[tuple[int, int, float] | tuple[int, int, float, str]] = []
        for s, arcs in enumerate(self.arcs):
            p = 1.0 / (len(arcs) + (s in self.finals))
            out += [(s, t, p, w) for w, t in sorted(arcs.items())]
            if s in self.finals:
                out.append((s, final, p))
        return 0, final, out

    def perplexity_bits(self) -> float:
        """Mean log2 branching over states: a size measure for comparing grammars."""
        return sum(math.log2(len(a) + (s in self.finals)) for s, a in enumerate(self.arcs)) / len(self.arcs)


def _closure(nfa: _NFA, states: Iterable[int]) -> frozenset[int]:
    seen = set(states)
    stack = list(seen)
    while stack:
        for n in nfa.eps[stack.pop()]:
            if n not in seen:
                seen.add(n)
                stack.append(n)
    return frozenset(seen)


def _determinise(nfa: _NFA, entry: int, exit_: int) -> tuple[list[dict[str, int]], set[int]]:
    first = _closure(nfa, [entry])
    index = {first: 0}
    order = [first]
    arcs: list[dict[str, int]] = []
    for subset in order:  # grows while we iterate: a worklist in creation order
        moves: dict[str, set[int]] = {}
        for s in subset:
            for w, t in nfa.arcs[s]:
                moves.setdefault(w, set()).add(t)
        out: dict[str, int] = {}
        for w, targets in moves.items():
            nxt = _closure(nfa, targets)
            if nxt not in index:
                index[nxt] = len(order)
                order.append(nxt)
            out[w] = index[nxt]
        arcs.append(out)
    finals = {i for i, subset in enumerate(order) if exit_ in subset}
    return arcs, finals


def _minimise(arcs: list[dict[str, int]], finals: set[int]) -> WordDFA:
    """Moore partition refinement; the start state keeps number 0."""
    block = [int(s in finals) for s in range(len(arcs))]
    while True:
        signature = [(block[s], tuple(sorted((w, block[t]) for w, t in arcs[s].items()))) for s in range(len(arcs))]
        ids: dict[tuple, int] = {}
        for s in range(len(arcs)):  # numbering by first appearance keeps state 0 first
            ids.setdefault(signature[s], len(ids))
        new = [ids[signature[s]] for s in range(len(arcs))]
        if len(ids) == len(set(block)):
            break
        block = new
    n = len(set(new))
    out: list[dict[str, int]] = [{} for _ in range(n)]
    for s in range(len(arcs)):
        out[new[s]] = {w: new[t] for w, t in arcs[s].items()}
    return WordDFA(tuple(out), frozenset(new[s] for s in finals))
