"""Agent files: ``poel export-agent`` round trip, damaged or foreign files refused, and the shipped cpu agent."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from poel_trainer.run import agentfile, checkpoint
from poel_trainer.run.evaluate import evaluate
from poel_trainer.run.loop import RunOptions, evaluate_run, make_agent, make_env, run

from poel_core.agent import EnvSpec

GOALS = 'run.eval_goals=["posture_home","reach_blue"]'


def _poel(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "poel_core", *args], capture_output=True, text=True, timeout=300)


def _leaves(tree, prefix=""):
    """(path, array) pairs of a nested state, in a fixed order."""
    if isinstance(tree, dict):
        for k in sorted(tree):
            yield from _leaves(tree[k], f"{prefix}/{k}")
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _leaves(v, f"{prefix}/{i}")
    else:
        yield prefix, tree


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    logdir = tmp_path_factory.mktemp("agentfile") / "run"
    run(RunOptions(sim="pybullet", agent="lexa", preset="smoke", steps=60, logdir=str(logdir), progress=False,
                   overrides=[GOALS]))
    return logdir


def test_export_round_trip(smoke_run, tmp_path):
    out = tmp_path / "agent.safetensors"
    done = _poel("export-agent", str(smoke_run), "-o", str(out), "--json")
    assert done.returncode == 0, done.stderr[-2000:]
    header = json.loads(done.stdout)
    assert header["format"] == agentfile.FORMAT and header["step"] == "60" and header["agent"] == "lexa"
    shipped = agentfile.read(out)
    # the networks equal the checkpoint's, with no optimiser moments, counters or RNG state
    _, _, state = checkpoint.load_latest(smoke_run / "checkpoints")
    saved = state["agent"]
    assert set(shipped.networks) == {"wm", "explorer", "achiever", "distance", "terms"}
    for name in ("wm", "explorer", "achiever", "distance"):
        got, want = list(_leaves(shipped.networks[name])), list(_leaves(saved[name]))
        assert [k for k, _ in got] == [k for k, _ in want]
        assert all(np.array_equal(a, b) for (_, a), (_, b) in zip(got, want, strict=True))
    ckpt_bytes = sum(f.stat().st_size for f in next((smoke_run / "checkpoints").iterdir()).iterdir())
    assert out.stat().st_size < ckpt_bytes / 2  # Adam keeps two moments per weight; the file keeps none
    # the file evaluates like a run directory, on the run's own goals
    result = evaluate_run(out, episodes=1)
    assert result["checkpoint"] == out.name and result["step"] == 60
    assert set(result["goals"]) == {"posture_home", "reach_blue"}


def test_damaged_or_foreign_files_are_one_line_errors(smoke_run, tmp_path):
    out = tmp_path / "agent.safetensors"
    agentfile.export(smoke_run, out)
    data = bytearray(out.read_bytes())
    data[-5] ^= 0xFF  # a tensor byte: the header still parses, the SHA-256 no longer matches
    out.write_bytes(bytes(data))
    for args, message in [(["eval", str(out)], "SHA-256"),
                          (["eval", str(tmp_path / "missing.safetensors")], "does not exist"),
                          (["export-agent", str(smoke_run), "-o", str(tmp_path / "agent.pt")], "ends in .safetensors"),
                          (["export-agent", str(tmp_path), "-o", str(out)], "not a run directory")]:
        done = _poel(*args)
        assert done.returncode == 2, (args, done.stderr[-2000:])
        assert message in done.stderr and "Traceback" not in done.stderr
    foreign = tmp_path / "other.safetensors"
    from safetensors.numpy import save_file

    save_file({"w": np.zeros(3, np.float32)}, str(foreign), metadata={"format": "someone-else"})
    with pytest.raises(agentfile.AgentFileError, match="not a POEL agent file"):
        agentfile.read(foreign)


def test_shipped_cpu_agent_is_small_trained_and_loads_into_the_cpu_preset():
    path = agentfile.trained_agent("lexa", "cpu")
    assert path is not None and path.stat().st_size < 3_000_000
    shipped = agentfile.read(path)
    assert shipped.step == 100_000 and shipped.sim == "pybullet" and shipped.config["env"]["obs_mode"] == "state"
    from poel_trainer.run import resolve_config

    preset = resolve_config("lexa", "cpu")
    # the cpu preset's networks; a key the file predates (model.object_scale) reads as the preset's value
    model = preset["agent"]["model"]
    assert set(shipped.config["agent"]["model"]) <= set(model)
    assert {**model, **shipped.config["agent"]["model"]} == model
    env = make_env("pybullet", preset)
    try:
        agent = make_agent("lexa", EnvSpec.from_env(env), preset, "cpu", 0)
        agent.load_network_state(shipped.networks)
        # three arm postures away from home: an untrained achiever does not hold them, this one does
        goals = ["posture_left", "posture_raised", "posture_forward"]
        result = evaluate(env, agent, 1, goals, seed=20_000)
    finally:
        env.close()
    assert result["categories"]["posture"] >= 2 / 3, result["goals"]
