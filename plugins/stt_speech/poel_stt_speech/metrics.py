"""Word error rate: word-level edit distance over the reference length."""

from __future__ import annotations

from collections.abc import Sequence


def edit_distance(ref: Sequence[str], hyp: Sequence[str]) -> int:
    """Levenshtein distance between word lists (substitutions, insertions, deletions cost 1)."""
    prev = list(range(len(hyp) + 1))
    for i, r in enumerate(ref, 1):
        cur = [i]
        for j, h in enumerate(hyp, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (r != h)))
        prev = cur
    return prev[-1]


def word_error_rate(refs: Sequence[Sequence[str]], hyps: Sequence[Sequence[str]]) -> float:
    """Corpus WER: total edits / total reference words (can exceed 1 with many insertions)."""
    if len(refs) != len(hyps):
        raise ValueError("references and hypotheses differ in number")
    words = sum(len(r) for r in refs)
    if words == 0:
        raise ValueError("the references hold no words")
    return sum(edit_distance(r, h) for r, h in zip(refs, hyps, strict=True)) / words
