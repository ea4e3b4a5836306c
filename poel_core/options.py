"""The option channel: ``--set sim.<key>=V`` (and ``detector.``, ``interpreter.``, ``speech.``) to a factory.

Checked against the record's declared options (``docs/plugins.md``, "Options"): plain JSON, saved in ``run.json``.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable, Mapping
from typing import Any

from .errors import ConfigError, UnknownBackendError
from .records import Backend

#: ``--set`` section -> backend kind in the registry.
SECTIONS: dict[str, str] = {"sim": "simulator", "detector": "detector", "interpreter": "interpreter",
                            "speech": "speech"}

#: Options of one run: section -> {option: value}; only set options appear.
BackendOptions = dict[str, dict[str, Any]]


def split(items: Iterable[str]) -> tuple[dict[str, dict[str, str]], list[str]]:
    """``--set`` items -> (raw backend options per section, the remaining config overrides in order)."""
    sets: dict[str, dict[str, str]] = {}
    rest: list[str] = []
    for item in items:
        key, eq, raw = item.partition("=")
        section, dot, name = key.strip().partition(".")
        if section not in SECTIONS:
            rest.append(item)
        elif not eq or not dot or not name:
            raise ConfigError(f"option {item!r} is not {section}.KEY=VALUE", f"write it as --set {section}.key=value")
        else:
            sets.setdefault(section, {})[name.strip()] = raw
    return sets, rest


def resolve(backend: Backend, given: Mapping[str, Any], section: str,
            env: Mapping[str, str] | None = None) -> dict[str, Any]:
    """``given`` (CLI strings or JSON values from run.json) checked and typed, plus environment fallbacks."""
    env = os.environ if env is None else env
    declared = {o.name: o for o in backend.options}
    label = f"{backend.kind} {backend.name!r}"
    out: dict[str, Any] = {}
    for key, raw in given.items():
        opt = declared.get(key)
        if opt is None and not declared:
            raise ConfigError(f"{label} takes no options (got {section}.{key})",
                              f"drop --set {section}.{key}; 'poel plugins' lists each backend's options")
        if opt is None:
            close = difflib.get_close_matches(key, list(declared), n=1)
            hint = (f"did you mean {section}.{close[0]}? " if close else "") + "choose one of: " + ", ".join(declared)
            raise ConfigError(f"{label} has no option {key!r}", hint)
        try:
            out[key] = opt.parse(raw, f"{section}.{key}")
        except ValueError as exc:
            raise ConfigError(str(exc), f"see the options of {label} in 'poel plugins'") from None
    for opt in backend.options:
        if opt.name not in out and opt.env and env.get(opt.env):
            try:
                out[opt.name] = opt.parse(env[opt.env], f"{opt.env} (for {section}.{opt.name})")
            except ValueError as exc:
                raise ConfigError(str(exc), f"fix or unset {opt.env}") from None
    return out


def resolve_all(sets: Mapping[str, Mapping[str, Any]], backends: Mapping[str, str],
                registry: Any | None = None, saved: Mapping[str, Mapping[str, Any]] | None = None) -> BackendOptions:
    """Options of every section in ``backends`` (section -> name), all checked first; ``sets`` override ``saved``."""
    if registry is None:
        from .registry import get_registry

        registry = get_registry()
    stray = [s for s in sets if s not in backends]
    if stray:
        raise ConfigError(f"--set {stray[0]}.* has no {SECTIONS[stray[0]]} to go to in this command",
                          f"this command takes options of: {', '.join(backends) or 'no backend'}")
    out: BackendOptions = {}
    for section, name in backends.items():
        given = dict((saved or {}).get(section, {})) | dict(sets.get(section, {}))
        try:
            out[section] = resolve(registry.get(SECTIONS[section], name), given, section)
        except UnknownBackendError:
            if given:
                raise
            out[section] = {}  # not installed and not configured: the command fails only if it builds it
    return out


def set_only(options: Mapping[str, Mapping[str, Any]]) -> BackendOptions:
    """The sections that hold options (what ``run.json`` records, so a run without options is unchanged)."""
    return {k: dict(v) for k, v in options.items() if v}


def setting_key(kind: str, backend: str, option: str) -> str:
    """The ``--set`` key of a declared option as ``poel plugins`` shows it (a reward term's: in the agent config)."""
    section = next((s for s, k in SECTIONS.items() if k == kind), None)
    if section is not None:
        return f"{section}.{option}"
    return f"agent.explorer.reward_options.{backend}.{option}" if kind == "reward" else option


def key_values(items: Iterable[str]) -> list[tuple[str, str]]:
    """``--option KEY=VALUE`` items as (key, raw value) pairs; an item without ``=`` is an error."""
    pairs = []
    for item in items:
        key, eq, raw = item.partition("=")
        if not eq:
            raise ConfigError(f"option {item!r} is not KEY=VALUE", "write it as --option key=value")
        pairs.append((key.strip(), raw))
    return pairs


def interpreter_shorthand(options: Iterable[str]) -> list[str]:
    """``--option KEY=V`` items (the interpreter's shorthand) as ``interpreter.KEY=V`` ``--set`` items."""
    return [f"interpreter.{key}={raw}" for key, raw in key_values(options)]
