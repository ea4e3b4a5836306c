"""``poel diagnose``: purpose labels in a run's replay per object and episode kind, from the files on disk."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from poel_trainer.experiment.diagnose import diagnose, render
from poel_trainer.experiment.export import export_run
from poel_trainer.launch import LaunchSpec, launch

from poel_core.cli import main
from poel_core.errors import PoelError

CUBES = ("red_cube", "green_cube", "blue_cube")


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    """A POEL smoke run of 100 env steps: episodes 0-1 prefill, 2 and 4 explorer, 3 achiever."""
    path = tmp_path_factory.mktemp("diag") / "poel-blue-s0"
    launch(LaunchSpec(sim="pybullet", agent="lexa", preset="smoke", method="poel", steps=100,
                      purpose="learn to manipulate blue objects", logdir=str(path),
                      overrides=['run.eval_goals=["reach_blue"]'], progress=False), log=lambda s: None)
    return path


def test_counts_per_episode_kind(run):
    d = diagnose(run)
    assert d["relevant"] == ["blue_cube"] and d["objects"] == list(CUBES)
    assert {m: d["modes"][m]["episodes"] for m in d["modes"]} == {"prefill": 2, "explorer": 2, "achiever": 1}
    assert {m: d["modes"][m]["steps"] for m in d["modes"]} == {"prefill": 40, "explorer": 40, "achiever": 20}
    assert d["modes"]["explorer"]["objects"]["blue_cube"]["start_near"] == 1.0  # POEL starts near its cube
    assert d["modes"]["explorer"]["objects"]["red_cube"]["start_near"] == 0.0
    assert d["replay"] == {"episodes_on_disk": 5, "episodes_total": 5, "steps_on_disk": 100}


def test_proximity_matches_an_independent_count(run):
    near = steps = 0
    for chunk in sorted((run / "replay").glob("ep_*")):
        if int(chunk.name[3:]) < 2 or not np.load(chunk / "explore.npy")[0]:
            continue  # prefill or achiever
        ee, obj = np.load(chunk / "ee_position.npy")[1:], np.load(chunk / "object_positions.npy")[1:, 2]
        near += int((np.sqrt(((ee - obj) ** 2).sum(-1)) <= 0.15).sum())
        steps += len(ee)
    blue = diagnose(run)["modes"]["explorer"]["objects"]["blue_cube"]
    assert blue["proximity"] == pytest.approx(near / steps)
    assert diagnose(run)["modes"]["explorer"]["relevant"]["proximity"] == pytest.approx(near / steps)


def test_lifting_from_a_written_replay_chunk(tmp_path):
    """Blue raised 6 cm on 3 of 10 steps of one explorer episode: lifting 0.3 for blue, 0 for the others."""
    cfg = {"env": {"episode_length": 10}, "run": {"prefill": 10},
           "method": {"name": "poel", "relevant": ["blue_cube"]}}
    (tmp_path / "run.json").write_text(json.dumps({"sim": "pybullet", "agent": "lexa", "seed": 0, "config": cfg}))
    chunk = tmp_path / "replay" / "ep_00000001"  # starts at env step 10: after the prefill
    chunk.mkdir(parents=True)
    objects = np.tile(np.array([[0.68, 0.0, 0.025], [0.5, 0.15, 0.025], [0.5, -0.15, 0.025]], np.float32), (11, 1, 1))
    objects[4:7, 2, 2] += 0.06
    np.save(chunk / "object_positions.npy", objects)
    np.save(chunk / "initial_heights.npy", np.full((11, 3), 0.025, np.float32))
    np.save(chunk / "ee_position.npy", np.tile(np.array([0.0, 0.0, 0.9], np.float32), (11, 1)))
    np.save(chunk / "explore.npy", np.ones(11, np.uint8))
    d = diagnose(tmp_path)
    objs = d["modes"]["explorer"]["objects"]
    assert objs["blue_cube"]["lifting"] == pytest.approx(0.3) and objs["blue_cube"]["lifting_steps"] == 3
    assert objs["red_cube"]["lifting"] == 0.0 and objs["blue_cube"]["proximity"] == 0.0
    assert d["modes"]["prefill"]["episodes"] == 0 and d["modes"]["explorer"]["episodes"] == 1
    assert not any("never lifted" in n for n in d["notes"])
    assert objs["blue_cube"]["moved"] == 0.0  # raised and put back: no move in the table plane
    slid = objects.copy()
    slid[5:, 0, 1] += 0.03  # red slides 3 cm and stays there
    np.save(chunk / "object_positions.npy", slid)
    objs = diagnose(tmp_path)["modes"]["explorer"]["objects"]
    assert objs["red_cube"]["moved"] == 1.0 and objs["green_cube"]["moved"] == 0.0
    assert diagnose(tmp_path)["modes"]["explorer"]["relevant"]["moved"] == 0.0  # blue is the relevant one
    np.save(chunk / "object_positions.npy", np.tile(objects[:1], (11, 1, 1)))  # no lift at all
    assert any("blue_cube was never lifted by the explorer" in n for n in diagnose(tmp_path)["notes"])


def test_cli_table_and_json(run, capsys):
    assert main(["diagnose", str(run)]) == 0
    text = capsys.readouterr().out
    assert "relevant (any)" in text and "purpose_proximity" in text and "achiever" in text
    assert main(["diagnose", str(run), "--json"]) == 0
    (d,) = json.loads(capsys.readouterr().out)
    assert d["modes"]["achiever"]["episodes"] == 1 and set(d["focus"]) == set(CUBES)
    assert d["focus"]["blue_cube"]["near"] > 0 and "positive_rate" in d["heads"]["purpose_proximity"]
    assert render(diagnose(run)).startswith(f"{run}: poel [blue_cube], seed 0")


def test_no_replay_is_a_one_line_error(run, tmp_path, capsys):
    exported = tmp_path / "exported"
    export_run(run, exported)
    with pytest.raises(PoelError, match="has no replay on disk"):
        diagnose(exported)
    assert main(["diagnose", str(exported)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "no replay on disk" in err and "live run directory" in err
