"""``--task NAME`` on run, experiment and eval: recorded in run.json, used by eval and resume, checked by name.

A second task is registered in-process (the tabletop under another name, so
its runs are short and real); runs recorded before run.json named a task
(no ``task`` key) still evaluate and resume as the tabletop's.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from poel_task_tabletop.task import TabletopTask
from poel_trainer.launch import LaunchSpec

import poel_core.registry as registry_module
from poel_core import TaskBackend, hookimpl
from poel_core.cli.main import main
from poel_core.task import DEFAULT_TASK, get_task

TRAINER = Path(__file__).resolve().parents[1] / "plugins" / "trainer" / "poel_trainer"
#: a short random-agent run: one 20-step episode of prefill, then one goal evaluated once
RUN = ["run", "--agent", "random", "--config", "smoke", "--steps", "20", "--no-progress", "--json",
       "--set", 'run.eval_goals=["reach_blue"]']


class OtherTabletop(TabletopTask):
    """The tabletop under a second name: what a second task package would register."""

    name = "tabletop2"


class OtherTaskPlugin:
    @hookimpl
    def poel_tasks(self):
        return [TaskBackend("tabletop2", OtherTabletop, "the tabletop again, as a second task")]


@pytest.fixture
def two_tasks(monkeypatch):
    """The process-wide registry with the installed plugins and ``tabletop2`` (restored afterwards)."""
    reg = registry_module.Registry().load_entry_points()
    assert reg.add_plugin(OtherTaskPlugin(), "test-second-task")
    monkeypatch.setattr(registry_module, "_REGISTRY", reg)
    return reg


def _meta(run: Path) -> dict:
    return json.loads((run / "run.json").read_text())


def test_run_records_its_task_and_eval_and_resume_use_it(two_tasks, tmp_path, capsys):
    run = tmp_path / "r"
    assert main([*RUN, "--task", "tabletop2", "--logdir", str(run)]) == 0
    assert _meta(run)["task"] == "tabletop2"
    capsys.readouterr()
    assert main(["eval", str(run), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["task"] == "tabletop2"  # the recorded task, not the default
    assert main(["eval", str(run), "--json", "--task", "tabletop"]) == 0  # another task's goals, on request
    assert json.loads(capsys.readouterr().out)["task"] == "tabletop"
    # a resume without --task continues on the recorded task; another task is a different configuration
    assert main([*RUN[:6], "40", *RUN[7:], "--logdir", str(run), "--resume"]) == 0
    assert _meta(run)["task"] == "tabletop2"
    capsys.readouterr()
    assert main([*RUN[:6], "60", *RUN[7:], "--logdir", str(run), "--resume", "--task", "tabletop"]) == 2
    err = capsys.readouterr().err
    assert "different configuration: task: 'tabletop2' -> 'tabletop'" in err and len(err.strip().splitlines()) == 1


def test_a_run_recorded_without_a_task_is_the_tabletops(tmp_path, capsys):
    run = tmp_path / "old"
    assert main([*RUN, "--logdir", str(run)]) == 0
    meta = _meta(run)
    assert meta["task"] == DEFAULT_TASK
    del meta["task"]  # as every run.json written before runs named their task (docs/results/ hold such runs)
    (run / "run.json").write_text(json.dumps(meta, indent=2))
    capsys.readouterr()
    assert main(["eval", str(run), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["task"] == "tabletop"
    assert main([*RUN[:6], "40", *RUN[7:], "--logdir", str(run), "--resume"]) == 0
    assert _meta(run)["task"] == "tabletop"  # run.json rewritten to describe the run


@pytest.mark.parametrize("argv", [
    [*RUN, "--task", "shelf"],
    ["experiment", "--task", "shelf", "--dry-run", "--only", "lexa"],
])
def test_an_unknown_task_is_one_line_naming_the_installed_ones(argv, tmp_path, capsys):
    where = ["--logdir", str(tmp_path / "r")] if argv[0] == "run" else ["--root", str(tmp_path / "g")]
    assert main([*argv, *where]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: unknown task 'shelf'; choose one of:") and "tabletop" in err
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "r" / "run.json").exists()  # nothing written before the check


def test_eval_with_an_unknown_task_is_one_line(tmp_path, capsys):
    run = tmp_path / "r"
    assert main([*RUN, "--logdir", str(run)]) == 0
    capsys.readouterr()
    assert main(["eval", str(run), "--task", "shelf"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: unknown task 'shelf'; choose one of:") and len(err.splitlines()) == 1


def test_launch_spec_takes_the_task_from_the_flag_then_the_resumed_run(tmp_path):
    run = tmp_path / "r"
    run.mkdir()
    assert LaunchSpec(logdir=str(run)).task_name() == DEFAULT_TASK
    (run / "run.json").write_text(json.dumps({"task": "tabletop2"}))
    assert LaunchSpec(logdir=str(run), resume=True).task_name() == "tabletop2"
    assert LaunchSpec(logdir=str(run), resume=True, task="tabletop").task_name() == "tabletop"
    assert LaunchSpec(logdir=str(run)).task_name() == DEFAULT_TASK  # a new run never reads an old run.json
    (run / "run.json").write_text(json.dumps({"sim": "pybullet"}))  # recorded before runs named their task
    assert LaunchSpec(logdir=str(run), resume=True).task_name() == DEFAULT_TASK


def test_the_trainer_reaches_labels_and_goal_images_through_the_task():
    for module in (TRAINER / "experiment" / "diagnose.py", TRAINER / "report" / "page.py"):
        imports = [line for line in module.read_text().splitlines() if line.lstrip().startswith(("import ", "from "))]
        assert not [line for line in imports if "poel_task_tabletop" in line], module
    task = get_task()
    near = task.labels.proximity([[0.5, 0.15, 0.05]], [[[0.5, 0.15, 0.025], [0.5, -0.15, 0.025]]])  # (1, 2)
    assert near.tolist() == [[True, False]]
    sim = registry_module.get_registry().create("simulator", "pybullet", scene=task.scene)
    try:
        goals = task.goals(sim.scene)[:2]
        images = task.goal_images(sim, goals, 32)
    finally:
        sim.close()
    assert list(images) == [g.name for g in goals]
    assert all(im.shape == (32, 32, 3) and im.dtype.name == "uint8" and im.std() > 1 for im in images.values())
