"""The plugin's commands through the real ``poel`` entry point."""

from __future__ import annotations

import json

from poel_core.cli import main


def test_dataset_command(tmp_path, capsys):
    out = tmp_path / "data"
    assert main(["detector", "dataset", "--sim", "pybullet", "-n", "3", "-o", str(out), "--size", "64"]) == 0
    meta = json.loads(capsys.readouterr().out)
    assert meta["images"] == 3 and meta["simulators"] == ["pybullet"]
    assert len(list((out / "images" / "train").glob("*.png"))) == 2


def test_eval_command_scores_the_oracle_perfectly(capsys):
    assert main(["detector", "eval", "--sim", "pybullet", "--detector", "oracle", "-n", "4", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["detector"] == "oracle" and result["images"] == 4 and result["size"] == 64
    for name in ("red_cube", "green_cube", "blue_cube"):
        assert result["classes"][name]["mAP50"] == 1.0
    assert result["position_error"]["cubes"]["p95_m"] < 1e-6
    assert 0 < result["lifting_error_true_boxes"]["cubes"]["median_m"] < 0.03


def test_eval_text_output(capsys):
    assert main(["detector", "eval", "--detector", "oracle", "-n", "2", "--size", "96"]) == 0
    text = capsys.readouterr().out
    assert "mAP50" in text and "3D error cubes" in text and "96 px" in text


def test_bench_command(capsys):
    assert main(["bench", "detector", "--detectors", "oracle", "--frames", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["env_step_ms"] > 0
    oracle = result["detectors"]["oracle"]
    assert oracle["ms_median"] > 0 and oracle["every_k"] >= 1


def test_user_errors_exit_2(tmp_path, capsys):
    assert main(["detector", "train", "--data", str(tmp_path / "missing")]) == 2
    assert "no dataset" in capsys.readouterr().err
    assert main(["detector", "train", "--data", str(tmp_path), "--imgsz", "100"]) == 2
    assert main(["detector", "eval", "-n", "0"]) == 2
    assert main(["detector", "dataset", "--sim", "", "-o", str(tmp_path)]) == 2
    assert main(["bench", "detector", "--frames", "0"]) == 2
