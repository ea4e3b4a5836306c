"""Purposes over several objects, and a purpose changed on resume, through real short runs.

The random agent on PyBullet (the ``smoke`` preset: 20-step episodes, a
checkpoint at the end of each call) keeps these runs to seconds; the
purpose machinery (pipeline, reward columns, near-object starts,
``purpose.json``) is the same for every agent.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from poel_trainer.launch import LaunchSpec, launch
from poel_trainer.purpose_run import changes, history

from poel_core.errors import ConfigError

CUBES = ("red_cube", "green_cube", "blue_cube")


def spec(logdir: Path, steps: int, **kw) -> LaunchSpec:
    return LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="poel", steps=steps,
                      logdir=str(logdir), progress=False, **kw)


def rows(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def episode_rows(run: Path) -> list[dict]:
    """Rows written at episode ends (evaluation rows hold only eval/ keys)."""
    return [r for r in rows(run) if "episode/length" in r]


def test_purpose_change_on_resume_switches_rewards_and_starts(tmp_path):
    from poel_stt_speech.synth import require_tools, synthesize

    run = tmp_path / "run"
    launch(spec(run, 60, purpose="learn to manipulate blue objects"), log=lambda s: None)
    require_tools()
    wav = synthesize("learn to manipulate green objects", directory=tmp_path)
    logs: list[str] = []
    launch(spec(run, 100, purpose_audio=str(wav), resume=True), log=logs.append)

    saved = json.loads((run / "purpose.json").read_text())
    assert [(e["step"], e["relevant"], e["source"]) for e in saved["history"]] == [
        (0, ["blue_cube"], "text"), (60, ["green_cube"], "speech")]
    # the old top-level fields describe the purpose in force, so older readers keep working
    assert saved["interpretation"]["relevant"] == ["green_cube"] and saved["since_step"] == 60
    assert "green" in saved["purpose"] and changes(run) == saved["history"][1:]
    assert any("purpose from env step 60 on" in line and "green_cube" in line for line in logs)
    cfg = json.loads((run / "run.json").read_text())["config"]
    assert cfg["method"]["relevant"] == ["green_cube"] and cfg["method"]["purpose"] == saved["purpose"]

    before = [r for r in episode_rows(run) if r["step"] <= 60]
    after = [r for r in episode_rows(run) if r["step"] > 60]
    assert len(before) == 3 and len(after) == 2
    for r in before:
        assert (r["purpose/column/blue_cube"], r["purpose/column/green_cube"]) == (1.0, 0.0)
    for r in after:
        assert (r["purpose/column/blue_cube"], r["purpose/column/green_cube"]) == (0.0, 1.0)
    # starts: three episodes near the blue cube, then only near the green one
    assert before[-1]["starts/blue_cube"] == 3 and "starts/green_cube" not in before[-1]
    assert after[-1]["starts/blue_cube"] == 3 and after[-1]["starts/green_cube"] == 2

    # poel plot marks the change on the curves, in the run's colour
    from poel_trainer.experiment.plots import purpose_changes
    from poel_trainer.experiment.results import collect

    from poel_core.cli.main import main

    assert purpose_changes(collect([run])) == {"random [green_cube]": [60]}
    assert main(["plot", str(run), "-o", str(tmp_path / "fig2.png")]) == 0 and (tmp_path / "fig2.png").stat().st_size

    # resuming with the same purpose adds no entry; any other config change is still refused
    launch(spec(run, 120, purpose=saved["purpose"], resume=True), log=lambda s: None)  # the words heard
    assert len(history(json.loads((run / "purpose.json").read_text()))) == 2
    with pytest.raises(ConfigError, match="different configuration: config.run.train_every"):
        launch(spec(run, 140, purpose="learn to manipulate red objects", resume=True,
                    overrides=["run.train_every=7"]), log=lambda s: None)
    assert json.loads((run / "purpose.json").read_text())["since_step"] == 60  # the refused resume changed nothing
