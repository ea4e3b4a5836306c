"""The goal and benchmark commands on the PyBullet backend, through the real CLI entry point."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image
from poel_task_tabletop.goals import goal_suite

from poel_core.cli import main


def test_goals_render_writes_every_goal_and_a_sheet(tmp_path, capsys):
    assert main(["goals", "render", "--sim", "pybullet", "-o", str(tmp_path), "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert len(listing["images"]) == 24
    images = {g.name: np.asarray(Image.open(tmp_path / f"{g.name}.png")) for g in goal_suite()}
    assert all(img.shape == (64, 64, 3) for img in images.values())
    # the goal states differ, so their images do (pushes move a cube, postures move the arm)
    assert not np.array_equal(images["push_green_0"], images["push_green_1"])
    assert not np.array_equal(images["posture_home"], images["posture_left"])
    sheet = Image.open(listing["contact_sheet"])
    assert sheet.width >= 6 * 64 * 3 and sheet.height >= 4 * 64 * 3


def test_goals_verify_json(capsys):
    code = main(["goals", "verify", "--sim", "pybullet", "--goal", "reach_green", "--goal", "posture_left", "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [r["goal"] for r in rows] == ["reach_green", "posture_left"]
    assert all(set(r) == {"goal", "category", "object", "success"} and r["success"] for r in rows)


def test_bench_sim_json(capsys):
    assert main(["bench", "sim", "--sim", "pybullet", "--steps", "30", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("env_steps_per_s", "physics_steps_per_s", "render_ms", "overhead_ratio", "env_steps_per_cpu_s"):
        assert out[key] > 0
    assert out["substeps_per_step"] == 24 and out["image"] == [64, 64]


def test_bench_sim_scripted_times_contact_and_counts_plans(capsys):
    argv = ["bench", "sim", "--sim", "pybullet", "--policy", "scripted", "--set", "sim.solver_iterations=30", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["policy"] == "scripted" and out["sim_options"] == {"solver_iterations": 30}
    assert out["scripted_goals"] == 24 and out["steps"] == 24 * out["episode_length"]
    # physics and render are parts of the env step, timed inside it
    assert 0 < out["physics_step_ms"] and 0 < out["render_ms"]
    assert out["physics_step_ms"] + out["render_ms"] < out["env_step_ms"]
    assert out["scripted_successes"] == 24 - len(out["scripted_failed"])
    assert sum(int(v.split("/")[1]) for v in out["scripted_by_category"].values()) == 24


def test_bench_sim_refuses_a_bad_option(capsys):
    assert main(["bench", "sim", "--policy", "scripted", "--set", "sim.solver_iteration=5"]) == 2
    err = capsys.readouterr().err
    assert "no option 'solver_iteration'" in err and "solver_iterations" in err
    assert main(["bench", "sim", "--set", "agent.units=5"]) == 2
    assert "not a simulator option" in capsys.readouterr().err


def test_unknown_simulator_is_one_line(tmp_path, capsys):
    assert main(["goals", "render", "--sim", "nosuchsim", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown simulator 'nosuchsim'" in err[0]
