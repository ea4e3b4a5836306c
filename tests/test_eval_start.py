"""``poel eval --start``: goal episodes from near a cube instead of home, and bad values refused."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from poel_trainer.run.loop import RunOptions, evaluate_run, run

GOALS = 'run.eval_goals=["posture_home","reach_blue"]'


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    logdir = tmp_path_factory.mktemp("evalstart") / "run"
    run(RunOptions(sim="pybullet", agent="lexa", preset="smoke", steps=60, logdir=str(logdir), progress=False,
                   overrides=[GOALS]))
    return logdir


def test_eval_from_near_a_cube_starts_there(smoke_run, monkeypatch):
    from poel_task_tabletop import env as env_mod

    starts = []
    original = env_mod.TabletopEnv.reset

    def spy(self, *, seed=None, options=None):
        starts.append(dict(options or {}))
        return original(self, seed=seed, options=options)

    monkeypatch.setattr(env_mod.TabletopEnv, "reset", spy)
    result = evaluate_run(smoke_run, episodes=2, start="blue_cube")
    assert result["start"] == "blue_cube" and result["episodes"] == 2
    episodes = [o for o in starts if o.get("init") != "state"]  # the goal images reset into the goal state
    assert len(episodes) == 2 * 2 and all(o == {"init": "near", "object": "blue_cube"} for o in episodes)
    assert evaluate_run(smoke_run, episodes=1)["start"] == "home"


@pytest.mark.parametrize(("flags", "message"), [(["--start", "purple_cube"], "not a cube"),
                                                (["--episodes", "0"], "evaluates nothing")])
def test_eval_refuses_bad_values_with_exit_2(smoke_run, flags, message):
    out = subprocess.run([sys.executable, "-m", "poel_core", "eval", str(smoke_run), *flags, "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr[-1000:]
    assert message in out.stderr and "Traceback" not in out.stderr
    assert not out.stdout.strip() or json.loads(out.stdout) is None


@pytest.mark.parametrize("goals", ["['posture_home']", '["posture_home","reach_purple"]'])
def test_eval_goals_that_name_nothing_are_refused_not_skipped(tmp_path, goals):
    from poel_core.errors import ConfigError

    with pytest.raises(ConfigError, match="eval_goals"):
        run(RunOptions(sim="pybullet", agent="lexa", preset="smoke", steps=60, logdir=str(tmp_path / "r"),
                       progress=False, overrides=[f"run.eval_goals={goals}"]))
