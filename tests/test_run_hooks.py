"""The run loop's declared hooks: start, per step, per episode, end; open to installed plugins and run callbacks."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
from poel_trainer.run import RunOptions, run

from poel_core import hookimpl
from poel_core.hookspecs import RUN_HOOKS
from poel_core.registry import Registry, RunHooks, get_registry

QUICK = {"run": {"eval_goals": ["posture_home"]}}


class Recorder:
    """A run callback that implements every run hook and records what it was given."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, dict]] = []

    @hookimpl
    def poel_run_start(self, rundir, step, resumed):
        self.calls.append(("start", {"path": rundir.path, "step": step, "resumed": resumed}))

    @hookimpl
    def poel_step_fields(self, info):
        return {"ee_height": np.float32(info["ee_position"][2])}

    @hookimpl
    def poel_episode_end(self, summary, step):
        self.calls.append(("episode", {"length": summary["episode/length"], "step": step}))
        return {"hooks/episode_step": float(step)}

    @hookimpl
    def poel_run_end(self, step, result):
        self.calls.append(("end", {"step": step, "categories": sorted((result or {}).get("categories", {}))}))


def _config():
    from poel_trainer.run.config import merge, resolve_config

    return merge(resolve_config("random", "smoke"), QUICK)


def test_a_run_calls_every_hook_in_order(tmp_path):
    rec = Recorder()
    logdir = tmp_path / "run"
    run(RunOptions(sim="pybullet", agent="random", steps=40, logdir=str(logdir), progress=False, config=_config(),
                   callbacks=[rec]))
    kinds = [k for k, _ in rec.calls]
    assert kinds == ["start", "episode", "episode", "end"]  # 40 steps of 20-step episodes
    assert rec.calls[0][1] == {"path": logdir, "step": 0, "resumed": False}
    assert [c["step"] for k, c in rec.calls if k == "episode"] == [20, 40]
    assert rec.calls[-1][1] == {"step": 40, "categories": ["all", "posture"]}
    heights = np.load(next((logdir / "replay").glob("ep_*")) / "ee_height.npy")
    assert heights.shape == (21,) and heights.dtype == np.float32 and np.all(heights > 0)  # reset + 20 steps
    rows = [json.loads(line) for line in (logdir / "metrics.jsonl").read_text().splitlines()]
    assert any(r.get("hooks/episode_step") == 40.0 for r in rows)

    again = Recorder()
    run(RunOptions(sim="pybullet", agent="random", steps=60, logdir=str(logdir), progress=False, config=_config(),
                   callbacks=[again], resume=True))
    assert again.calls[0] == ("start", {"path": logdir, "step": 40, "resumed": True})


def test_installed_plugins_implement_run_hooks_too():
    seen: list[str] = []
    plugin = types.ModuleType("hook_plugin")
    plugin.poel_episode_end = hookimpl(lambda summary: seen.append("plugin") or {"a": 1.0, "b": 1.0})
    reg = Registry(strict=False)
    assert reg.add_plugin(plugin, "hook_plugin")

    class Later:
        @hookimpl
        def poel_episode_end(self):
            seen.append("callback")
            return {"b": 2.0}

    hooks = RunHooks([Later()], reg)
    assert hooks.merged("poel_episode_end", summary={}, step=1) == {"a": 1.0, "b": 2.0}  # the callback's b wins
    assert seen == ["callback", "plugin"]  # pluggy calls the later registration first; results are re-ordered
    assert hooks.call("poel_run_end", rundir=None, step=1, result=None) == []


def test_bad_callbacks_fail_before_the_run():
    class Nothing:
        pass

    class Misspelled:
        @hookimpl
        def poel_step_field(self, info):
            return {}

    with pytest.raises(TypeError, match="implements no run hook"):
        RunHooks([Nothing()], Registry(strict=False))
    with pytest.raises(Exception, match="poel_step_field"):
        RunHooks([Misspelled()], Registry(strict=False))


def test_undeclared_methods_are_not_hooks():
    """The loop has one extension mechanism: a callback with the old duck-typed method names is refused."""

    class Old:
        def step_fields(self, info, plan):
            return {"x": np.zeros(2)}

    with pytest.raises(TypeError, match="Old implements no run hook: mark its methods with @hookimpl"):
        RunHooks([Old()], Registry(strict=False))


def test_run_hooks_are_declared_and_documented():
    import poel_core.hookspecs as specs

    for name in RUN_HOOKS:
        doc = getattr(specs, name).__doc__
        assert doc and "Example" in doc and "@hookimpl" in doc, name
    assert get_registry()  # the installed plugins load with the run hooks declared
