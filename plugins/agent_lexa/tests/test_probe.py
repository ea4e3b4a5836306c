"""``poel probe``: head quality numbers and a probe of a real (smoke-sized) POEL run."""

import json
import subprocess
import sys

import numpy as np
import pytest
from poel_agent_lexa.probe import head_quality

POEL = [sys.executable, "-m", "poel_core"]


def test_head_quality_separates_ranking_from_thresholded_accuracy():
    rng = np.random.default_rng(0)
    y = rng.random(5000) < 0.03
    perfect = head_quality(y, np.where(y, 0.9, 0.1))
    assert perfect["auc"] == pytest.approx(1.0) and perfect["precision"] == 1.0 and perfect["recall"] == 1.0
    assert head_quality(y, np.where(y, 0.1, 0.9))["auc"] == pytest.approx(0.0)
    # a head trained with positives weighted up: ranks perfectly, fires on 3x too many states
    eager = np.where(y, 0.9, np.where(rng.random(5000) < 0.06, 0.7, 0.1))
    q = head_quality(y, eager)
    assert q["auc"] > 0.95 and q["recall"] == 1.0 and q["precision"] < 0.5
    assert q["accuracy"] < q["always_no_accuracy"]  # below the always-"no" baseline, yet the better ranker


@pytest.fixture(scope="module")
def poel_run(tmp_path_factory):
    rd = tmp_path_factory.mktemp("probe") / "poel"
    out = subprocess.run([*POEL, "run", "--sim", "pybullet", "--agent", "lexa", "--config", "smoke", "--method", "poel",
                          "--purpose", "learn to manipulate blue objects", "--detector", "oracle", "--interpreter",
                          "rule", "--logdir", str(rd), "--no-progress", "--set", 'run.eval_goals=["posture_home"]'],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return rd


def test_probe_of_a_poel_run_reports_heads_imagination_and_disagreement(poel_run):
    out = subprocess.run([*POEL, "probe", str(poel_run), "--windows", "32", "--json"], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["method"] == "poel" and res["relevant"] == ["blue_cube"]
    blue = res["heads"]["purpose_proximity"]["blue_cube"]
    assert blue["positive_rate"] > 0  # POEL's episodes start near the blue cube, so the label fires
    assert blue["always_no_accuracy"] == pytest.approx(1 - blue["positive_rate"])
    imagined = res["imagination"]["blue_cube"]
    assert all(0.0 <= imagined[f"near_t{t}"] <= 1.0 for t in (0, 5))
    d = res["disagreement"]
    assert d["p10"] <= d["p50"] <= d["p90"]
    for name in ("explorer", "achiever"):
        v = res["values"][name]
        assert np.isfinite(v["mean"]) and v["std_over_starts"] >= 0 and v["slope"] >= 0
    assert res["values"]["achiever"]["reward_slope"] > 0  # the observation reward varies along the features
    imagined = res["goal_imagination"]
    assert {"reaching/blue_cube", "pushing/blue_cube", "pick_place/green_cube"} <= set(imagined)
    assert imagined["pushing/blue_cube"]["goals"] == 4 and imagined["reaching/blue_cube"]["goals"] == 1
    assert all(np.isfinite(v["imagined_final_m"]) and 0.0 <= v["success"] <= 1.0 for v in imagined.values())
    parts = res["recon_parts"]
    for group in ("arm", "cube_position", "cube_orientation"):
        assert parts[f"{group}_nats"] > 0 and 0 < parts[f"{group}_error"] < 10


def test_probe_reads_an_earlier_checkpoint_and_refuses_a_wrong_one(poel_run, tmp_path):
    first = sorted((poel_run / "checkpoints").glob("ckpt_*"))[0]
    out = subprocess.run([*POEL, "probe", str(poel_run), "--windows", "32", "--checkpoint", str(first), "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["checkpoint"] == first.name and res["step"] == int(first.name.split("_")[1])
    bad = subprocess.run([*POEL, "probe", str(poel_run), "--checkpoint", str(tmp_path)], capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode == 2 and "is not a checkpoint directory" in bad.stderr, bad.stderr


def test_probe_refuses_a_directory_without_a_run(tmp_path):
    out = subprocess.run([*POEL, "probe", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.count("\n") <= 2, out.stderr


def test_moving_windows_finds_the_cube_that_moved_and_only_whole_windows():
    from poel_agent_lexa.cube_motion import moving_windows

    t, length = 50, 10
    still = {"object_positions": np.zeros((t, 3, 3), np.float32), "is_first": np.eye(1, t, dtype=bool)[0],
             "action": np.zeros((t, 5), np.float32)}
    pushed = {k: v.copy() for k, v in still.items()}
    pushed["object_positions"][25:, 2, 0] = np.linspace(0.0, 0.1, t - 25)  # the blue cube slides 10 cm
    data, which = moving_windows([still, pushed], length)
    assert len(which) >= 1 and set(which.tolist()) == {2}
    assert data["object_positions"].shape == (len(which), length, 3, 3)
    assert moving_windows([still], length)[1].size == 0


def test_probe_measures_whether_the_model_predicts_a_moved_cube(poel_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(poel_run, run)
    last = sorted(p for p in (run / "replay").glob("ep_*") if p.is_dir())[-1]
    moved = run / "replay" / (last.name + "_moved")  # sorts last: the most recent episode
    shutil.copytree(last, moved)
    pos = np.load(moved / "object_positions.npy")
    pos[:, 2, 0] += np.linspace(0.0, 0.1, len(pos))  # the blue cube slides 10 cm over the episode
    np.save(moved / "object_positions.npy", pos)
    out = subprocess.run([*POEL, "probe", str(run), "--windows", "32", "--json"], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    m = json.loads(out.stdout)["cube_motion"]
    assert m["windows"] >= 1 and m["moved_m"] > 0.02
    assert all(np.isfinite(m[k]) and m[k] >= 0 for k in ("open_loop_error_m", "posterior_error_m",
                                                          "ee_open_loop_error_m", "ee_moved_m"))
    assert np.isfinite(m["fraction_of_move"])
    assert m["still_posterior_error_m"] >= 0  # the control: windows of the run in which no cube moved


def _with_moved_episodes(poel_run, tmp_path, copies: int = 12):
    """A copy of the run whose replay gains ``copies`` episodes, every other one with the blue cube sliding."""
    import shutil

    run = tmp_path / "run"
    shutil.copytree(poel_run, run)
    last = sorted(p for p in (run / "replay").glob("ep_*") if p.is_dir())[-1]
    for i in range(copies):
        copy = run / "replay" / f"{last.name}_{i:02d}"
        shutil.copytree(last, copy)
        if i % 2:
            pos = np.load(copy / "object_positions.npy")
            pos[:, 2, 0] += np.linspace(0.0, 0.1, len(pos))
            np.save(copy / "object_positions.npy", pos)
    return run


def test_model_fit_trains_a_fresh_model_and_measures_held_out_pushes(poel_run, tmp_path):
    run = _with_moved_episodes(poel_run, tmp_path)
    out = subprocess.run([*POEL, "model-fit", str(run), "--updates", "6", "--every", "3", "--set",
                          "replay.moving=0.5", "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["moving"] == 0.5 and res["overrides"] == ["replay.moving=0.5"]
    assert res["heldout_episodes"] >= 1 and res["train_episodes"] > res["heldout_episodes"]
    assert [r["updates"] for r in res["rows"]] == [3, 6]
    for r in res["rows"]:
        assert r["train_recon"] > 0 and r["heldout_recon"] > 0
        assert r["cube_windows"] >= 1 and r["cube_moved_m"] > 0.02  # the held-out episodes' slides
        assert np.isfinite(r["cube_open_loop_error_m"]) and np.isfinite(r["cube_fraction_of_move"])
        assert r["heldout_arm_nats"] > 0 and r["heldout_cube_orientation_nats"] > 0 and r["heldout_arm_error"] > 0
    table = subprocess.run([*POEL, "model-fit", str(run), "--updates", "2", "--every", "2"], capture_output=True,
                           text=True, timeout=300)
    assert table.returncode == 0 and "open-loop m" in table.stdout and "arm err" in table.stdout


def test_model_fit_refuses_a_bad_override_with_exit_2(poel_run, tmp_path):
    run = _with_moved_episodes(poel_run, tmp_path, copies=2)
    bad = subprocess.run([*POEL, "model-fit", str(run), "--set", "replay.moving=2"], capture_output=True, text=True,
                         timeout=300)
    assert bad.returncode == 2 and "replay.moving" in bad.stderr
    typo = subprocess.run([*POEL, "model-fit", str(run), "--set", "replay.movin=0.2"], capture_output=True,
                          text=True, timeout=300)
    assert typo.returncode == 2 and "replay.moving" in typo.stderr  # "did you mean"


def test_short_open_loop_starts_just_before_the_cube_first_moves():
    """The short open loop is measured from the step before the push begins, over the push's own steps."""
    import torch
    from poel_agent_lexa.agent import LexaAgent
    from poel_agent_lexa.cube_motion import ONSET, SHORT, cube_motion
    from poel_agent_lexa.probe import EE, _cube_position
    from poel_trainer.run.config import resolve_config

    from poel_core.agent import EnvSpec

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    t, length = 40, 10  # the last window, [30, 40), keeps every cube still: the control
    ep = {"object_positions": np.zeros((t, 3, 3), np.float32), "is_first": np.eye(1, t, dtype=bool)[0],
          "action": rng.uniform(-1, 1, (t, 5)).astype(np.float32), "proprio": np.zeros((t, 8), np.float32),
          "objects": np.zeros((t, 3, 7), np.float32), "ee_position": np.zeros((t, 3), np.float32)}
    ep["object_positions"][16:30, 2, 0] = 0.02 * np.arange(1, 15)  # still to step 15, then 2 cm a step
    ep["object_positions"][30:, 2, 0] = 0.02 * 14
    ep["objects"][:, :, :3] = ep["object_positions"]
    cfg = resolve_config("lexa", "smoke", [])
    spec = EnvSpec("state", {"proprio": ((8,), "float32"), "objects": ((3, 7), "float32")}, 5, 50,
                   ("red_cube", "green_cube", "blue_cube"))
    m = cube_motion(LexaAgent(spec, cfg, seed=0), [ep], length, _cube_position, EE)
    assert 0.02 > ONSET and m["windows"] == 2  # windows [10, 20) and [20, 30): the cube moves in both
    # only the first window holds the onset (the cube moves from its first step in the second): from
    # observation 14 (one before the last still one, 15) the cube goes to 0.02 * (14 + SHORT - 15)
    assert m["short_windows"] == 1 and m["short_steps"] == SHORT
    assert m["short_moved_m"] == pytest.approx(0.02 * (SHORT - 1), abs=1e-6)
    assert np.isfinite(m["short_fraction_of_move"]) and m["short_open_loop_error_m"] >= 0
    assert m["short_ee_moved_m"] == 0.0
    # the control over windows where no cube moved: the arm never moves in this episode
    assert m["short_free_ee_moved_m"] == 0.0
    assert m["short_free_ee_open_loop_error_m"] >= 0 and m["short_free_ee_posterior_error_m"] >= 0
    assert m["short_free_joint_posterior_error_rad"] >= 0
