"""``poel experiment --sweep KEY=V1,V2``: every grid entry once per combination of swept values.

Why a sweep is part of the grid and not a loop of calls: a fair comparison
holds every method to the same settings, so a sweep of a shared setting
(``agent.achiever.object_weight=1,3``) runs LEXA, ALAN* and POEL at each value,
and the comparison tables hold each method against the LEXA of its own
value. Each combination's runs get their own directories
(``lexa-achiever.object_weight=3-s0``), so the sweep resumes, skips complete
runs and is exported like any other grid, and the result tables split the
groups by the settings that differ.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from poel_core.errors import ConfigError

#: Characters a swept value may have: it becomes part of a run directory's name.
_SAFE = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._+-")


def parse_sweep(items: Sequence[str], sets: Sequence[str] = ()) -> list[tuple[str, list[str]]]:
    """``["agent.achiever.object_weight=1,3"]`` -> ``[("agent.achiever.object_weight", ["1", "3"])]``, checked.

    Refused, each with the fix: no ``=``, an empty value, a value repeated, a
    value that cannot be part of a directory name, a key swept twice, and a
    key that ``--set`` also gives (which of the two would hold is not clear).
    """
    fixed = {s.split("=", 1)[0].strip() for s in sets}
    out: list[tuple[str, list[str]]] = []
    for item in items:
        key, eq, text = item.partition("=")
        key = key.strip()
        values = [v.strip() for v in text.split(",")]
        if not eq or not key:
            raise ConfigError(f"--sweep {item!r} is not KEY=V1,V2", "e.g. --sweep agent.achiever.object_weight=1,3")
        if any(not v for v in values):
            raise ConfigError(f"--sweep {item!r} has an empty value", "list the values with commas, none empty")
        if len(set(values)) < len(values):
            raise ConfigError(f"--sweep {item!r} repeats a value", "give each value once")
        bad = [v for v in values if not set(v) <= _SAFE]
        if bad:
            raise ConfigError(f"--sweep {key}: value {bad[0]!r} cannot name a run directory",
                              "use letters, digits and . _ + - only (lists and strings with spaces cannot be swept)")
        if key in fixed:
            raise ConfigError(f"--sweep {key} is also given with --set", f"drop --set {key}=... or the sweep")
        if key in (k for k, _ in out):
            raise ConfigError(f"--sweep {key} is given twice", f"give its values once: --sweep {key}=V1,V2,...")
        out.append((key, values))
    return out


def short_keys(keys: Sequence[str]) -> dict[str, str]:
    """Each key by the fewest trailing parts that tell it from the others: ``achiever.gamma``, ``explorer.gamma``.

    At least two parts (``achiever.object_weight``), so a name still says what it sets.
    """
    out = {}
    for key in keys:
        parts = key.split(".")
        n = min(2, len(parts))
        while n < len(parts) and any(o != key and o.split(".")[-n:] == parts[-n:] for o in keys):
            n += 1
        out[key] = ".".join(parts[-n:])
    return out


def combinations(sweep: Sequence[tuple[str, list[str]]]) -> list[tuple[str, str, list[str]]]:
    """Each combination of the swept values: (directory tag, label tag, ``KEY=VALUE`` overrides).

    ``("achiever.object_weight=3-explorer.gamma=0.9", "achiever.object_weight=3, explorer.gamma=0.9",
    [...])``; ``[("", "", [])]`` without a sweep.
    """
    if not sweep:
        return [("", "", [])]
    names = short_keys([k for k, _ in sweep])
    out = []
    for values in itertools.product(*(v for _, v in sweep)):
        pairs = list(zip((k for k, _ in sweep), values, strict=True))
        shown = [f"{names[k]}={v}" for k, v in pairs]
        out.append(("-".join(shown), ", ".join(shown), [f"{k}={v}" for k, v in pairs]))
    return out
