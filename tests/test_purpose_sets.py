"""Purposes over several objects, or all but some, through a real short run: rewards and starts over the set.

The random agent on PyBullet (the ``smoke`` preset: 20-step episodes)
keeps the run to seconds; the purpose machinery (pipeline, the reward
terms' object columns, near-object starts) is the same for every agent.
"""

from __future__ import annotations

import json
from pathlib import Path

from poel_trainer.launch import LaunchSpec, launch

CUBES = ("red_cube", "green_cube", "blue_cube")


def episode_rows(run: Path) -> list[dict]:
    """metrics.jsonl rows written at episode ends (evaluation rows hold only eval/ keys)."""
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    return [r for r in rows if "episode/length" in r]


def test_negative_purpose_selects_a_set_for_rewards_and_starts(tmp_path):
    run = tmp_path / "run"
    launch(LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="poel", steps=100, logdir=str(run),
                      progress=False, purpose="anything but the red cube"), log=lambda s: None)
    saved = json.loads((run / "purpose.json").read_text())
    assert saved["interpretation"]["relevant"] == ["green_cube", "blue_cube", "left_box", "right_box"]
    last = episode_rows(run)[-1]
    # the reward terms select the movable objects of the set (their heads have one column per cube)
    assert {c: last[f"purpose/column/{c}"] for c in CUBES} == {"red_cube": 0.0, "green_cube": 1.0, "blue_cube": 1.0}
    # one relevant cube per episode, drawn from the set and counted: 5 episodes, never near the red cube
    starts = {k.split("/", 1)[1]: v for k, v in last.items() if k.startswith("starts/")}
    assert set(starts) == {"green_cube", "blue_cube"} and sum(starts.values()) == 5
