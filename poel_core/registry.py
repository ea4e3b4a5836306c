"""Plugin loading and backend lookup.

A plugin that fails to import, misspells a hook, raises from one, returns the wrong type or takes a taken
name is recorded as a :class:`PluginFailure` and skipped. Names are first come, first served (the shipped
plugins first). ``POEL_PLUGINS=a,b`` loads only these, ``POEL_DISABLE_PLUGINS=a,b`` never these,
``POEL_STRICT_PLUGINS=1`` re-raises.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import pluggy

from . import hookspecs
from .errors import DuplicateBackendError, PluginLoadError, PoelError, UnknownBackendError
from .records import BACKEND_TYPES, TRUE_WORDS, Backend, Interpretation

ENTRY_POINT_GROUP = "poel"
ENV_ALLOW = "POEL_PLUGINS"
ENV_BLOCK = "POEL_DISABLE_PLUGINS"
ENV_STRICT = "POEL_STRICT_PLUGINS"

#: Distributions shipped in this repository: loaded before any other, so their names always win.
BUILTIN_DISTRIBUTIONS = frozenset({
    "poel-agent-lexa", "poel-agent-random", "poel-detector-oracle", "poel-detector-yolo", "poel-llm-llava",
    "poel-llm-rule", "poel-reward-disagreement", "poel-reward-objects", "poel-sim-mujoco", "poel-sim-pybullet",
    "poel-stt-speech", "poel-stt-whisper", "poel-task-tabletop", "poel-trainer",
})

#: Methods a built backend must have, per kind: a factory that returns anything else is the plugin's error.
REQUIRED_METHODS: dict[str, tuple[str, ...]] = {
    "simulator": ("render",),
    "detector": ("detect",),
    "interpreter": ("interpret",),
    "agent": ("plan_episode", "act", "update", "state_dict", "load_state_dict"),
    "speech": ("transcribe",),
    "task": ("goals", "make_env"),
}


class PluginContractError(PoelError):
    """A plugin's factory or backend returned something of the wrong type: the plugin's bug, not the user's."""


def _clash(cmd: str, other: str) -> bool:
    """Whether two command names cannot both exist: equal, or a word and a group under it (``run``, ``run x``)."""
    a, b = cmd.split(), other.split()
    return a == b or (a[0] == b[0] and (len(a) == 1 or len(b) == 1))


@dataclass(frozen=True)
class PluginFailure:
    """Why a plugin was not loaded."""

    plugin: str
    distribution: str
    error: str
    detail: str = ""


@dataclass
class PluginInfo:
    """A loaded plugin and what it offers."""

    name: str
    distribution: str
    version: str
    hooks: list[str] = field(default_factory=list)
    backends: list[Backend] = field(default_factory=list)
    commands: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Command:
    """A CLI subcommand contributed by a plugin."""

    name: str
    help: str
    configure: Callable[[Any], None]
    run: Callable[[Any], int]
    plugin: str


def _env_list(name: str) -> set[str] | None:
    raw = os.environ.get(name)
    return None if raw is None else {item.strip() for item in raw.split(",") if item.strip()}


class Registry:
    """The loaded plugins and their backends, looked up by kind and name."""

    def __init__(self, strict: bool | None = None) -> None:
        env_strict = os.environ.get(ENV_STRICT, "").strip().lower() in TRUE_WORDS
        self.strict = env_strict if strict is None else strict
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.plugins: dict[str, PluginInfo] = {}
        self.failures: list[PluginFailure] = []
        self.commands: dict[str, Command] = {}
        self.reserved: dict[str, str] = {}  # command name -> owner ("core")
        self._dists: dict[str, str] = {"core": "poel-core"}  # plugin -> distribution
        self._backends: dict[str, dict[str, tuple[Backend, str]]] = {k: {} for k in BACKEND_TYPES}

    # ------------------------------------------------------------------ loading
    def load_entry_points(self, group: str = ENTRY_POINT_GROUP) -> Registry:
        """Load every entry point of ``group`` that the allow/block lists admit."""
        allow, block = _env_list(ENV_ALLOW), _env_list(ENV_BLOCK) or set()
        eps = sorted(metadata.entry_points(group=group),  # the shipped plugins first, then the others by name
                     key=lambda ep: (ep.dist is None or ep.dist.name not in BUILTIN_DISTRIBUTIONS, ep.name))
        for ep in eps:
            if (allow is None or ep.name in allow) and ep.name not in block:
                dist, version = (ep.dist.name, ep.dist.version) if ep.dist is not None else ("?", "?")
                self.add_plugin(ep, ep.name, dist, version)
        return self

    def add_plugin(self, plugin: object, name: str, distribution: str = "?", version: str = "?") -> bool:
        """Register one plugin object (an entry point is loaded first); returns False (and records why) if it fails."""
        try:
            plugin = plugin.load() if isinstance(plugin, metadata.EntryPoint) else plugin
            info = self._register(plugin, name, distribution, version)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # an import-time failure, SystemExit from a hook included, is the plugin's
            if self.pm.get_plugin(name) is plugin:  # registered: forget what it added
                self._unload(name)
            self._fail(name, distribution, exc)
            return False
        self.plugins[name] = info
        return True

    def _register(self, plugin: object, name: str, distribution: str, version: str) -> PluginInfo:
        if name in self.plugins:
            raise DuplicateBackendError(
                f"a plugin named {name!r} ({distribution}) is already loaded from {self._dists[name]}",
                "rename one of the entry points")
        self._dists[name] = distribution
        self.pm.register(plugin, name=name)
        self.pm.check_pending()  # a misspelled hook name fails here, attributed to this plugin
        info = PluginInfo(name=name, distribution=distribution, version=version)

        def own(hook: str) -> list[Any]:
            return [i for i in getattr(self.pm.hook, hook).get_hookimpls() if i.plugin is plugin]

        for impl_hook, kind in hookspecs.HOOK_KINDS.items():
            for impl in own(impl_hook):
                info.hooks.append(impl_hook)
                records = impl.function()
                if records is None or isinstance(records, (str, bytes, Backend)) or not hasattr(records, "__iter__"):
                    raise TypeError(f"hook {impl_hook} returned {type(records).__name__}, "
                                    f"expected a list of {BACKEND_TYPES[kind].__name__}")
                for record in records:
                    self._add_backend(kind, record, name, info)

        def register(cmd: str, help: str, configure: Callable, run: Callable) -> None:
            if not isinstance(cmd, str) or not cmd.split() or not callable(configure) or not callable(run):
                raise TypeError(f"poel_commands registered {cmd!r}: expected a command name, a help text "
                                "and two callables (configure, run)")
            cmd = " ".join(cmd.split())
            taken = self.reserved | {c: v.plugin for c, v in self.commands.items()}
            other = next((o for o in taken if _clash(cmd, o)), None)
            if other is not None:
                raise self._clash_error(cmd, name, other, taken[other])
            self.commands[cmd] = Command(cmd, str(help), configure, run, name)
            info.commands.append(cmd)

        for impl in own("poel_commands"):
            info.hooks.append("poel_commands")
            impl.function(register)
        return info

    def _clash_error(self, cmd: str, plugin: str, other: str, owner: str) -> DuplicateBackendError:
        return DuplicateBackendError(
            f"command {cmd!r} of plugin {plugin!r} ({self._dists.get(plugin, '?')}) clashes with {other!r} of "
            f"{owner!r} ({self._dists.get(owner, '?')})",
            f"rename the command, or disable the plugin with {ENV_BLOCK}={plugin}")

    def _add_backend(self, kind: str, record: object, plugin: str, info: PluginInfo) -> None:
        expected = BACKEND_TYPES[kind]
        if not isinstance(record, expected):
            raise TypeError(f"hook for {kind}s returned {type(record).__name__}, expected {expected.__name__}")
        table = self._backends[kind]
        if record.name in table:
            other = table[record.name][1]
            raise DuplicateBackendError(
                f"{kind} {record.name!r} from plugin {plugin!r} ({self._dists.get(plugin, '?')}) is already "
                f"registered by plugin {other!r} ({self._dists.get(other, '?')})",
                f"rename one of them, or disable one with {ENV_BLOCK}={plugin}")
        table[record.name] = (record, plugin)
        info.backends.append(record)

    def reserve_commands(self, names: Iterable[str], owner: str = "core") -> None:
        """Reserve the core's command names (before the parser is built): a plugin with a clashing one is refused."""
        for cmd in names:
            self.reserved[" ".join(cmd.split())] = owner
        clashes: dict[str, tuple[str, str]] = {}
        for cmd, command in self.commands.items():
            other = next((o for o in self.reserved if _clash(cmd, o)), None)
            if other is not None:
                clashes.setdefault(command.plugin, (cmd, other))
        for plugin, (cmd, other) in sorted(clashes.items()):
            self.refuse(plugin, self._clash_error(cmd, plugin, other, self.reserved[other]))

    def refuse(self, plugin: str, exc: BaseException) -> None:
        """Unload a registered plugin whole and record ``exc`` as its failure (e.g. its command's set-up raised)."""
        self._unload(plugin)
        self._fail(plugin, self._dists.get(plugin, "?"), exc)

    def _unload(self, plugin: str) -> None:
        """Unregister a plugin and forget every backend and command it added."""
        if self.pm.get_plugin(plugin) is not None:
            self.pm.unregister(name=plugin)
        self.plugins.pop(plugin, None)
        for table in self._backends.values():
            for key in [k for k, (_, p) in table.items() if p == plugin]:
                del table[key]
        for key in [k for k, c in self.commands.items() if c.plugin == plugin]:
            del self.commands[key]

    def _fail(self, name: str, distribution: str, exc: BaseException) -> None:
        if self.strict:
            raise PluginLoadError(f"plugin {name!r} ({distribution}) failed to load: {exc}",
                                  f"unset {ENV_STRICT} to skip broken plugins") from exc
        detail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        self.failures.append(PluginFailure(name, distribution, f"{type(exc).__name__}: {exc}", detail))

    # ------------------------------------------------------------------ lookup
    def names(self, kind: str) -> list[str]:
        """Sorted backend names of one kind."""
        return sorted(self._table(kind))

    def backends(self, kind: str) -> list[Backend]:
        return [self._table(kind)[n][0] for n in self.names(kind)]

    def get(self, kind: str, name: str) -> Backend:
        """The backend ``name`` of ``kind``; an unknown name lists the valid ones."""
        table = self._table(kind)
        if name not in table:
            choices = ", ".join(sorted(table)) or "(none installed)"
            failed = ", ".join(f.plugin for f in self.failures)
            hint = f"failed plugins: {failed}; see 'poel plugins'" if failed else "see 'poel plugins'"
            raise UnknownBackendError(f"unknown {kind} {name!r}; choose one of: {choices}", hint)
        return table[name][0]

    def plugin_of(self, kind: str, name: str) -> str:
        self.get(kind, name)
        return self._table(kind)[name][1]

    def create(self, kind: str, name: str, **options: Any) -> Any:
        """Build backend ``name`` of ``kind``; a factory whose result lacks the kind's methods is the plugin's error."""
        built = self.get(kind, name).factory(**options)
        missing = [m for m in REQUIRED_METHODS.get(kind, ()) if not callable(getattr(built, m, None))]
        if missing:
            raise self.contract_error(kind, name, f"its factory returned {type(built).__name__}, which has no "
                                      f"{', '.join(m + '()' for m in missing)}")
        return built

    def contract_error(self, kind: str, name: str, problem: str) -> PluginContractError:
        """A one-line error that blames backend ``name``'s plugin (and its distribution) for ``problem``."""
        plugin = self._table(kind)[name][1] if name in self._table(kind) else "?"
        return PluginContractError(
            f"{kind} {name!r} of plugin {plugin!r} ({self._dists.get(plugin, '?')}) is broken: {problem}",
            f"report it to the plugin's authors, choose another {kind}, or disable it with {ENV_BLOCK}={plugin}")

    def check_interpretation(self, name: str, result: Any) -> Any:
        """``result`` of interpreter ``name``'s ``interpret()``, refused unless it is an Interpretation."""
        if not isinstance(result, Interpretation):
            raise self.contract_error("interpreter", name,
                                      f"interpret() returned {type(result).__name__}, expected an Interpretation")
        return result

    def _table(self, kind: str) -> dict[str, tuple[Backend, str]]:
        if kind not in self._backends:
            kinds = ", ".join(sorted(self._backends))
            raise UnknownBackendError(f"unknown plugin kind {kind!r}; choose one of: {kinds}")
        return self._backends[kind]

    def describe(self) -> list[dict[str, Any]]:
        """Every plugin, loaded or failed, as JSON-able rows (for ``poel plugins``)."""
        rows = [{"plugin": info.name, "distribution": info.distribution, "version": info.version, "status": "ok",
                 "backends": [{"kind": b.kind, "name": b.name, "description": b.description,
                               "capabilities": sorted(b.capabilities), "options": [o.to_dict() for o in b.options]}
                              for b in info.backends],
                 "commands": info.commands, "hooks": sorted(set(info.hooks)), "error": None}
                for info in sorted(self.plugins.values(), key=lambda i: i.name)]
        return rows + [{"plugin": f.plugin, "distribution": f.distribution, "version": None, "status": "failed",
                        "backends": [], "commands": [], "hooks": [], "error": f.error} for f in self.failures]


_REGISTRY: Registry | None = None


def get_registry(reload: bool = False) -> Registry:
    """The process-wide registry, loaded from entry points on first use."""
    global _REGISTRY
    if _REGISTRY is None or reload:
        _REGISTRY = Registry().load_entry_points()
    return _REGISTRY


def create(kind: str, name: str, **options: Any) -> Any:
    """Shortcut: build a backend from the process-wide registry."""
    return get_registry().create(kind, name, **options)


class RunHooks:
    """The run hooks of one run (a fresh plugin manager): the loaded plugins' first, then the run's callbacks."""

    def __init__(self, callbacks: Iterable[object] = (), registry: Registry | None = None) -> None:
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        reg = registry if registry is not None else get_registry()
        for name, plugin in reg.pm.list_name_plugin():
            if any(c.name in hookspecs.RUN_HOOKS for c in reg.pm.get_hookcallers(plugin) or ()):
                self.pm.register(plugin, name=name)
        for i, cb in enumerate(callbacks):
            self.pm.register(cb, name=f"run-callback-{i}-{type(cb).__name__}")
            if not self.pm.get_hookcallers(cb):
                raise TypeError(f"run callback {type(cb).__name__} implements no run hook: mark its methods with "
                                f"@hookimpl and name them after one of {', '.join(hookspecs.RUN_HOOKS)}")
        self.pm.check_pending()  # a misspelled run-hook name fails here

    def call(self, hook: str, **kwargs: Any) -> list[Any]:
        """Call ``hook`` with keyword arguments; the non-None results, first registered first."""
        return list(reversed(getattr(self.pm.hook, hook)(**kwargs)))

    def merged(self, hook: str, **kwargs: Any) -> dict[str, Any]:
        """The dict results of ``hook`` merged (a later implementation's key wins)."""
        out: dict[str, Any] = {}
        for part in self.call(hook, **kwargs):
            out.update(part)
        return out
