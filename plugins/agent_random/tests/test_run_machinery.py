"""The run machinery with the random agent on PyBullet: run dir, checkpoints, resume, logs, evaluation."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from poel_trainer.run import RunOptions, evaluate_run, run
from poel_trainer.run import checkpoint as ckpt
from poel_trainer.run.config import resolve_config
from poel_trainer.run.metrics import read
from poel_trainer.run.replay import Replay

from poel_core import AgentBackend, hookimpl
from poel_core.errors import ConfigError
from poel_core.registry import get_registry

POEL = [sys.executable, "-m", "poel_core"]


def tb_steps(tb_dir: Path) -> dict[str, list[int]]:
    """Tag -> steps of every scalar, as TensorBoard's own reader (EventAccumulator) sees the run's files."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(tb_dir), size_guidance={"scalars": 0, "images": 0})
    acc.Reload()
    return {tag: [e.step for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def opts(logdir: Path, steps: int = 60, **kw) -> RunOptions:
    return RunOptions(sim="pybullet", agent="random", preset="smoke", steps=steps, logdir=str(logdir),
                      progress=False, **kw)


# ------------------------------------------------------------------ checkpoints
def test_pack_unpack_is_exact():
    state = {"a": np.arange(6, dtype=np.float32).reshape(2, 3), "n": 3, "nested": [{"b": np.ones(2)}, "x"],
             1: "int key", "rng": np.random.default_rng(5).bit_generator.state}
    skeleton, arrays = ckpt.pack(state)
    json.dumps(skeleton)  # plain JSON
    back = ckpt.unpack(json.loads(json.dumps(skeleton)), arrays)
    np.testing.assert_array_equal(back["a"], state["a"])
    assert back[1] == "int key" and back["n"] == 3 and back["nested"][1] == "x"
    assert back["rng"] == state["rng"]


def test_damaged_checkpoint_is_a_clear_error_and_the_previous_one_stays(tmp_path):
    ckpt.save(tmp_path, 10, {"w": np.zeros(100)})
    newest = ckpt.save(tmp_path, 20, {"w": np.ones(100)})
    data = (newest / "arrays.npz").read_bytes()
    (newest / "arrays.npz").write_bytes(data[: len(data) // 2])  # truncated
    with pytest.raises(ckpt.CheckpointError, match="damaged") as err:
        ckpt.load_latest(tmp_path)
    assert "ckpt_0000000010" in str(err.value)
    step, state = ckpt.load(tmp_path / "ckpt_0000000010")
    assert step == 10 and np.all(state["w"] == 0)
    # tampered: same length, one byte changed
    good = ckpt.save(tmp_path, 30, {"w": np.ones(100)})
    raw = bytearray((good / "arrays.npz").read_bytes())
    raw[-40] ^= 0xFF
    (good / "arrays.npz").write_bytes(bytes(raw))
    with pytest.raises(ckpt.CheckpointError, match="SHA-256"):
        ckpt.load(good)


def test_a_half_written_checkpoint_is_ignored(tmp_path):
    ckpt.save(tmp_path, 10, {"w": np.zeros(3)})
    (tmp_path / ".tmp_killed").mkdir()  # what a SIGKILL mid-write leaves
    (tmp_path / ".tmp_killed" / "arrays.npz").write_bytes(b"PK")
    path, step, _ = ckpt.load_latest(tmp_path)
    assert step == 10 and path.name == "ckpt_0000000010"


# ------------------------------------------------------------------ replay
def _episode(replay: Replay, n: int, value: float) -> None:
    for t in range(n):
        replay.add({"proprio": np.full(8, value + t, np.float32), "is_first": np.bool_(t == 0),
                    "image": np.full((4, 4, 3), t, np.uint8)})
    replay.end_episode()


def test_replay_samples_windows_within_episodes_and_is_bounded(tmp_path):
    replay = Replay(tmp_path, capacity=25)
    for e in range(4):
        _episode(replay, 10, 100.0 * e)
    assert replay.num_steps <= 25 and replay.num_episodes == 2  # oldest dropped
    batch = replay.sample(16, 5, np.random.default_rng(0))
    assert batch["proprio"].shape == (16, 5, 8) and batch["image"].dtype == np.uint8
    steps = np.diff(batch["proprio"][..., 0], axis=1)
    assert np.all(steps == 1.0)  # consecutive steps of one episode
    assert set((batch["proprio"][:, 0, 0] // 100).astype(int)) <= {2, 3}


def test_replay_restore_reloads_exactly_and_drops_later_chunks(tmp_path):
    replay = Replay(tmp_path, capacity=1000)
    for e in range(3):
        _episode(replay, 6, 10.0 * e)
    state = replay.state()
    _episode(replay, 6, 99.0)  # written after the "checkpoint"
    again = Replay(tmp_path, capacity=1000, on_disk=True)
    again.restore(state)
    assert (tmp_path / "ep_00000003").exists()  # a reader never deletes
    again.restore(state, prune=True)
    assert list(again.episodes) == [0, 1, 2] and again.next_id == 3
    for i in range(3):
        for k in replay.episodes[i]:
            np.testing.assert_array_equal(again.episodes[i][k], replay.episodes[i][k])
    assert not (tmp_path / "ep_00000003").exists()


# ------------------------------------------------------------------ runs
def test_smoke_run_writes_logs_eval_and_checkpoint(tmp_path):
    result = run(opts(tmp_path / "r"))
    rd = tmp_path / "r"
    assert set(result["goals"]) and len(result["goals"]) == 24
    assert {"posture", "reaching/blue", "pick_place/green", "all"} <= set(result["categories"])
    rows = read(rd / "metrics.jsonl")
    assert [r["step"] for r in rows if "episodes" in r] == [20, 40, 60]
    assert any("eval/all" in r for r in rows)
    tags = tb_steps(rd / "tb")
    assert tags["eval/posture"] == [60] and tags["episode/length"] == [20, 40, 60]
    assert json.loads((rd / "run.json").read_text())["agent"] == "random"
    assert ckpt.load_latest(rd / "checkpoints")[1] == 60


def _replay_contents(rd: Path) -> dict[int, dict[str, np.ndarray]]:
    _, _, state = ckpt.load_latest(rd / "checkpoints")
    replay = Replay(rd / "replay", capacity=10**9)
    replay.restore(state["replay"])
    return {i: {k: np.array(v) for k, v in e.items()} for i, e in replay.episodes.items()}


def test_resume_continues_with_identical_replay_and_counters(tmp_path):
    keep = ["run.keep_checkpoints=5"]
    run(opts(tmp_path / "straight", steps=100, overrides=keep))
    shutil.copytree(tmp_path / "straight", tmp_path / "split")
    for later in ("ckpt_0000000080", "ckpt_0000000100"):  # as if killed just after step 40's checkpoint
        shutil.rmtree(tmp_path / "split" / "checkpoints" / later)
    run(opts(tmp_path / "split", steps=100, overrides=keep, resume=True))
    a, b = _replay_contents(tmp_path / "straight"), _replay_contents(tmp_path / "split")
    assert list(a) == list(b) == [0, 1, 2, 3, 4]
    for i in a:
        for k in a[i]:
            np.testing.assert_array_equal(a[i][k], b[i][k], err_msg=f"episode {i} field {k}")
    ca = ckpt.load_latest(tmp_path / "straight" / "checkpoints")[2]["counters"]
    cb = ckpt.load_latest(tmp_path / "split" / "checkpoints")[2]["counters"]
    assert {k: ca[k] for k in ("step", "episode", "updates")} == {k: cb[k] for k in ("step", "episode", "updates")}
    steps = [r["step"] for r in read(tmp_path / "split" / "metrics.jsonl") if "episodes" in r]
    assert steps == [20, 40, 60, 80, 100]  # rows after the checkpoint were dropped, then written again
    # TensorBoard events after the checkpoint were trimmed too: each step once, as in the straight run
    split, straight = tb_steps(tmp_path / "split" / "tb"), tb_steps(tmp_path / "straight" / "tb")
    assert split["episode/length"] == [20, 40, 60, 80, 100]
    assert split == straight


def test_reusing_a_run_directory_needs_resume_and_the_same_config(tmp_path):
    run(opts(tmp_path / "r", steps=40))
    with pytest.raises(ConfigError, match="--resume"):
        run(opts(tmp_path / "r", steps=40))
    with pytest.raises(ConfigError, match=r"run\.log_every: 20 -> 10"):
        run(opts(tmp_path / "r", steps=40, resume=True, overrides=["run.log_every=10"]))
    with pytest.raises(ConfigError, match="seed"):
        run(opts(tmp_path / "r", steps=40, resume=True, seed=3))


def test_unknown_config_key_names_the_key():
    with pytest.raises(ConfigError, match="'run.log_evry'") as err:
        resolve_config("random", "smoke", ["run.log_evry=5"])
    assert "log_every" in err.value.hint


class _NanAgent:
    def __init__(self, spec, config=None, device="cpu", seed=0):
        from poel_agent_random import RandomAgent

        self.inner = RandomAgent(spec, config, device, seed)
        self.calls = 0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def update(self, replay, context):
        self.calls += 1
        return {"loss": float("nan") if self.calls > 3 else 1.0}


class _NanPlugin:
    @hookimpl
    def poel_agents(self):
        def make(**kw):
            return _NanAgent(**kw)

        return [AgentBackend("nan_test", make, "returns NaN after three updates",
                             presets={"smoke": resolve_config("random", "smoke")})]


def test_non_finite_loss_stops_with_a_message_and_keeps_the_last_good_checkpoint(tmp_path):
    registry = get_registry()
    if "nan_test" not in registry.names("agent"):
        assert registry.add_plugin(_NanPlugin(), "nan_test_plugin")
    from poel_trainer.run.loop import NonFiniteLoss

    o = opts(tmp_path / "r", steps=200, overrides=["run.train_every=1"])
    o.agent = "nan_test"
    with pytest.raises(NonFiniteLoss, match="non-finite loss") as err:
        run(o)
    assert "ckpt_0000000040" in str(err.value)
    assert ckpt.load_latest(tmp_path / "r" / "checkpoints")[1] == 40


def test_sigkill_at_any_moment_loses_at_most_the_work_since_the_checkpoint(tmp_path):
    rd = tmp_path / "r"
    cmd = [*POEL, "run", "--sim", "pybullet", "--agent", "random", "--config", "smoke", "--steps", "2000",
           "--logdir", str(rd), "--no-progress", "--set", "run.eval_every=0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(ckpt.list_checkpoints(rd / "checkpoints")) < 2:
        time.sleep(0.05)
    time.sleep(0.13)  # somewhere mid-episode or mid-write
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    path, step, state = ckpt.load_latest(rd / "checkpoints")  # never corrupt
    assert step >= 40 and state["counters"]["step"] == step
    done = subprocess.run([*cmd[:-2], "--steps", str(step + 40), "--resume", "--set", "run.eval_every=0"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert ckpt.load_latest(rd / "checkpoints")[1] == step + 40


def test_eval_cli_json_on_a_random_run(tmp_path):
    run(opts(tmp_path / "r", steps=40))
    out = subprocess.run([*POEL, "eval", str(tmp_path / "r"), "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["agent"] == "random" and result["step"] == 40 and len(result["goals"]) == 24
    assert all(0.0 <= v <= 1.0 for v in result["categories"].values())
    direct = evaluate_run(tmp_path / "r")
    assert direct["checkpoint"] == result["checkpoint"]
