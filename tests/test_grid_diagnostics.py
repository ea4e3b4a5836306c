"""``poel experiment --diagnostics``: each finished run's diagnose, probe and near-cube evaluations in its export."""

from __future__ import annotations

import json

from poel_trainer.experiment.diagnostics import commands, measure

from poel_core.cli import main


def test_commands_cover_diagnose_probe_and_one_evaluation_per_cube():
    got = commands(["blue_cube", "green_cube"], episodes=2)
    assert list(got) == ["diagnose.json", "probe.json", "eval-final.json", "eval-start-blue_cube.json",
                         "eval-start-green_cube.json"]
    assert got["eval-final.json"] == ["eval", "--episodes", "2", "--json"]
    assert got["eval-start-green_cube.json"] == ["eval", "--episodes", "2", "--start", "green_cube", "--json"]


def test_measure_writes_each_json_and_records_what_failed(tmp_path):
    run = tmp_path / "poel-blue-s0"
    assert main(["run", "--config", "smoke", "--steps", "40", "--method", "poel", "--purpose",
                 "learn to manipulate blue objects", "--seed", "0", "--logdir", str(run), "--no-progress"]) == 0
    out = tmp_path / "export" / "poel-blue-s0"
    record = measure(run, out, ["blue_cube", "pink_cube"], episodes=1)
    assert record["written"] == ["diagnose.json", "probe.json", "eval-final.json", "eval-start-blue_cube.json"]
    assert "pink_cube" in record["failed"]["eval-start-pink_cube.json"]  # the one-line error, kept
    assert json.loads((out / "diagnostics.json").read_text()) == record
    diag = json.loads((out / "diagnose.json").read_text())
    assert diag[0]["relevant"] == ["blue_cube"]
    probe = json.loads((out / "probe.json").read_text())
    assert "blue_cube" in probe["imagination"]
    final = json.loads((out / "eval-final.json").read_text())
    assert final["start"] == "home" and "reach_blue" in final["cube_moves"]
    start = json.loads((out / "eval-start-blue_cube.json").read_text())
    assert start["start"] == "blue_cube" and 0.0 <= start["categories"]["all"] <= 1.0


def test_diagnostics_needs_an_export(capsys):
    assert main(["experiment", "--only", "lexa", "--diagnostics", "--dry-run"]) == 2
    assert "add --export DIR" in capsys.readouterr().err
