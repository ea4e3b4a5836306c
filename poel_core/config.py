"""Dotted ``key=value`` config overrides, type-checked; an unknown key is an error (a typo must not run defaults)."""

from __future__ import annotations

import copy
import difflib
import json
import math
from collections.abc import Iterable, Mapping
from typing import Any

from .errors import ConfigError
from .records import FALSE_WORDS, TRUE_WORDS


def flatten(cfg: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{"a": {"b": 1}} -> {"a.b": 1}."""
    out: dict[str, Any] = {}
    for k, v in cfg.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def parse_value(raw: str, like: Any = None, key: str = "value") -> Any:
    """``raw`` as the type of the preset's value ``like`` (lists: JSON or comma-separated; None: JSON or text)."""
    if isinstance(like, bool):
        if raw.strip().lower() not in TRUE_WORDS | FALSE_WORDS:
            raise ConfigError(f"config key {key!r} expects true/false, got {raw!r}", f"use {key}=true or {key}=false")
        return raw.strip().lower() in TRUE_WORDS
    if isinstance(like, (int, float)):
        try:
            value = float(raw)
        except ValueError:
            raise ConfigError(f"config key {key!r} expects a number, got {raw!r}", f"use {key}=<number>") from None
        if not math.isfinite(value):
            raise ConfigError(f"config key {key!r} must be a finite number, got {raw!r}", f"use {key}=<number>")
        if isinstance(like, int) and not value.is_integer():
            raise ConfigError(f"config key {key!r} expects a whole number, got {raw!r}", f"use {key}=<integer>")
        return int(value) if isinstance(like, int) else value
    if like is not None and not isinstance(like, (list, tuple)):
        return raw
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw if like is None else [s.strip() for s in raw.split(",") if s.strip()]
    return value if like is None or isinstance(value, list) else [value]  # JSON gives a list or one value


def apply_overrides(cfg: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of ``cfg`` with ``section.key=value`` overrides applied and type-checked."""
    out = copy.deepcopy(dict(cfg))
    valid = flatten(out)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"override {item!r} is not key=value", "write it as section.key=value")
        key, raw = item.split("=", 1)
        key = key.strip()
        if key not in valid:
            close = difflib.get_close_matches(key, list(valid), n=1)
            hint = f"did you mean {close[0]!r}?" if close else "see 'poel config show' for valid keys"
            raise ConfigError(f"unknown config key {key!r}", hint)
        node = out
        parts = key.split(".")
        for p in parts[:-1]:
            node = node[p]
        node[parts[-1]] = parse_value(raw, valid[key], key)
    return out
