"""The report's numbers (POEL - LEXA with a bootstrap CI over seeds) and Figure 2's layout, on written run files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from poel_task_tabletop.goals import goal_suite
from poel_task_tabletop.scene import DEFAULT_SCENE
from poel_trainer.experiment.compare import bootstrap_difference, compare, compare_markdown
from poel_trainer.experiment.plots import figure2, panels
from poel_trainer.experiment.results import collect, eval_groups
from poel_trainer.run.evaluate import group_of

from poel_core.cli import main
from poel_core.errors import PoelError

GOALS = goal_suite(DEFAULT_SCENE)


def _write_run(path: Path, method: str, relevant: list[str], seed: int, success: dict[str, float],
               steps: tuple[int, ...] = (4000, 8000)) -> Path:
    """A run directory as 'poel run' leaves it (run.json + eval files), success per goal group at the last step.

    The stored ``categories`` are deliberately zero: readers must use the per-goal means.
    """
    path.mkdir(parents=True)
    cfg = {"method": {"name": method, "relevant": relevant}, "run": {"steps": steps[-1]}}
    (path / "run.json").write_text(json.dumps({"sim": "pybullet", "agent": "lexa", "seed": seed, "config": cfg}))
    (path / "eval").mkdir()
    for i, step in enumerate(steps):
        scale = (i + 1) / len(steps)
        goals = {g.name: scale * success.get(group_of(g), 0.0) for g in GOALS}
        data = {"step": step, "episodes": 3, "goals": goals, "categories": {k: 0.0 for k in ("posture", "all")}}
        (path / "eval" / f"step_{step:010d}.json").write_text(json.dumps(data))
    return path


@pytest.fixture
def grid(tmp_path) -> list[Path]:
    """POEL-blue better than LEXA on the blue cube's goals (3 seeds each), ALAN* like LEXA (2 seeds)."""
    runs = []
    for seed, (reach, push) in enumerate([(1.0, 0.5), (1.0, 0.75), (0.67, 0.5)]):
        runs.append(_write_run(tmp_path / f"poel-blue-s{seed}", "poel", ["blue_cube"], seed,
                               {"reaching/blue": reach, "pushing/blue": push, "reaching/green": 0.33}))
    for seed, reach in enumerate([0.0, 0.33, 0.0]):
        runs.append(_write_run(tmp_path / f"lexa-s{seed}", "lexa", [], seed,
                               {"reaching/blue": reach, "reaching/green": 0.67, "posture": 1.0}))
    for seed in range(2):
        runs.append(_write_run(tmp_path / f"alan-s{seed}", "alan", [], seed, {"reaching/blue": 0.33 * seed}))
    return runs


def test_eval_groups_use_the_per_goal_means():
    goals = {g.name: 0.0 for g in GOALS} | {"push_blue_0": 2 / 3, "push_blue_1": 1 / 3}  # 3 episodes per goal
    groups = eval_groups({"step": 1, "goals": goals, "categories": {"pushing/blue": 0.0}})
    assert groups["pushing/blue"] == pytest.approx(0.25)  # (2/3 + 1/3 + 0 + 0) / 4 goals
    assert groups["pushing"] == pytest.approx(0.125)
    assert eval_groups({"step": 1, "categories": {"all": 0.5}}) == {"all": 0.5}  # older files: stored groups


def test_bootstrap_difference():
    assert bootstrap_difference([1, 1, 1], [0, 0, 0]) == (1.0, 1.0, 1.0)
    diff, low, high = bootstrap_difference([0.0, 0.5, 1.0], [0.0, 0.0, 0.0])
    assert diff == 0.5 and low == 0.0 and high == 1.0  # each extreme mean has probability 1/27 > 2.5%
    assert bootstrap_difference([0.2, 0.9, 0.4], [0.1, 0.3]) == bootstrap_difference([0.2, 0.9, 0.4], [0.1, 0.3])
    rng = np.random.default_rng(5)
    a, b = rng.uniform(0.5, 1.0, 40), rng.uniform(0.0, 0.5, 40)
    diff, low, high = bootstrap_difference(a, b)
    se = np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
    assert low == pytest.approx(diff - 1.96 * se, abs=0.02) and high == pytest.approx(diff + 1.96 * se, abs=0.02)


def test_compare_rows_per_purpose_group(grid):
    rows = compare(collect(grid), "lexa")
    poel = {r["group"]: r for r in rows if r["method"] == "poel [blue_cube]"}
    assert set(poel) == {"reaching/blue", "pushing/blue", "pick_place/blue"}  # its purpose cube only
    reach = poel["reaching/blue"]
    assert (reach["seeds"], reach["baseline_seeds"]) == (3, 3)
    assert reach["difference"] == pytest.approx((1 + 1 + 0.67) / 3 - 0.33 / 3)
    assert reach["ci_low"] > 0 and reach["excludes_zero"] is True
    assert poel["pick_place/blue"]["difference"] == 0.0 and poel["pick_place/blue"]["excludes_zero"] is False
    alan = {r["group"] for r in rows if r["method"] == "alan"}
    assert alan == {"reaching/blue", "pushing/blue", "pick_place/blue"}  # the purpose groups present
    assert all(r["resamples"] == 10_000 and r["rng_seed"] == 0 for r in rows)
    text = compare_markdown(rows)
    assert "| poel [blue_cube] | reaching/blue | 3 |" in text and "10000 resamples" in text


def test_compare_needs_the_baseline(grid):
    groups = collect(grid[:3])
    with pytest.raises(PoelError, match="no runs of the baseline 'lexa'"):
        compare(groups, "lexa")
    single = compare(collect([grid[0], grid[3]]), "lexa")
    assert single and all(r["excludes_zero"] is None for r in single)  # one seed a side: no interval to speak of


def test_plot_compare_writes_markdown_and_json(grid, tmp_path, capsys):
    stem = tmp_path / "out" / "results"
    assert main(["plot", *map(str, grid), "-o", str(tmp_path / "fig.png"), "--table", str(stem),
                 "--compare", "lexa"]) == 0
    printed = capsys.readouterr().out
    assert "difference - lexa" in printed and "episodes/goal" in printed
    saved = json.loads((tmp_path / "out" / "results_vs_lexa.json").read_text())
    assert saved == compare(collect(grid), "lexa")
    assert "95% CI" in (tmp_path / "out" / "results_vs_lexa.md").read_text()
    table = json.loads(stem.with_suffix(".json").read_text())
    poel = next(r for r in table if r["method"] == "poel [blue_cube]")
    assert poel["episodes"] == 3 and poel["reaching/blue"][0] == pytest.approx(0.89, abs=0.01)
    assert main(["plot", str(grid[0]), "-o", str(tmp_path / "f.png"), "--compare", "lexa"]) == 2


def test_plot_compares_against_each_baseline_given(grid, tmp_path, capsys):
    stem = tmp_path / "results"
    assert main(["plot", *map(str, grid), "-o", str(tmp_path / "fig.png"), "--table", str(stem),
                 "--compare", "lexa", "--compare", "alan"]) == 0
    printed = capsys.readouterr().out
    assert "difference - lexa" in printed and "difference - alan" in printed
    vs_alan = json.loads((tmp_path / "results_vs_alan.json").read_text())
    assert vs_alan == compare(collect(grid), "alan")
    assert {r["baseline"] for r in vs_alan} == {"alan"} and "lexa" in {r["method"] for r in vs_alan}
    assert json.loads((tmp_path / "results_vs_lexa.json").read_text()) == compare(collect(grid), "lexa")
    # a bad second baseline fails before any figure is written
    assert main(["plot", *map(str, grid), "-o", str(tmp_path / "g.png"), "--compare", "lexa",
                 "--compare", "nosuch"]) == 2
    assert not (tmp_path / "g.png").exists()


def test_a_named_baseline_writes_the_same_file_as_its_default_label(grid, tmp_path, capsys):
    """``--compare LEXA`` with ``--name LEXA=...`` overwrites ``poel experiment``'s results_vs_lexa.*: one
    file, not two whose names differ only by case (they collide on a case-insensitive file system)."""
    out = tmp_path / "out"
    assert main(["plot", *map(str, grid), "-o", str(tmp_path / "fig.png"), "--table", str(out / "results"),
                 "--compare", "lexa"]) == 0
    assert main(["plot", *map(str, grid), "-o", str(tmp_path / "fig.png"), "--table", str(out / "results"),
                 "--compare", "LEXA", "--name", "LEXA=lexa-s*", "--name", "POEL-blue=poel-blue-s*"]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in out.iterdir() if "_vs_" in p.name)
    assert names == ["results_vs_lexa.json", "results_vs_lexa.md"]
    rows = json.loads((out / "results_vs_lexa.json").read_text())
    assert {r["baseline"] for r in rows} == {"LEXA"} and "POEL-blue" in {r["method"] for r in rows}


def test_figure2_panels_purpose_cube_against_the_other(grid, tmp_path):
    groups = collect(grid)
    purposes, lines = panels(groups)
    assert purposes == ["blue"]
    assert sorted(lines) == [("blue", c) for c in ("pick_place", "posture", "pushing", "reaching")]
    push = lines[("blue", "pushing")]
    assert ("poel [blue_cube]", "pushing/blue", "-") in push and ("poel [blue_cube]", "pushing/green", "--") in push
    assert ("lexa", "pushing/blue", "-") in push and ("alan", "pushing/green", "--") in push
    assert lines[("blue", "posture")] == [(label, "posture", "-") for label in groups]
    one = figure2(groups, tmp_path / "one.png")
    green = _write_run(tmp_path / "poel-green-s0", "poel", ["green_cube"], 0, {"reaching/green": 1.0})
    two_groups = collect([*grid, green])
    purposes, lines = panels(two_groups)
    assert purposes == ["blue", "green"]
    assert not any(label == "poel [green_cube]" for label, _, _ in lines[("blue", "reaching")])
    assert ("poel [green_cube]", "reaching/green", "-") in lines[("green", "reaching")]
    two = figure2(two_groups, tmp_path / "two.png")
    (w1, h1), (w2, h2) = Image.open(one).size, Image.open(two).size
    assert w1 == w2 and h2 > 1.5 * h1  # a row per purpose, four panels each


def test_a_run_named_twice_counts_as_one_seed(grid):
    twice = collect([grid[0], grid[0], Path(str(grid[0]) + "/"), *grid[1:]])  # overlapping globs name it again
    assert sum(len(runs) for runs in twice.values()) == len(grid)
    assert {k: len(v) for k, v in twice.items()} == {k: len(v) for k, v in collect(grid).items()}


def _one_push_run(path: Path, method: str, relevant: list[str], seed: int, push_blue_1: float) -> Path:
    """A run whose only pushing success is ``push_blue_1`` (the push the posture alone solves) at every step."""
    run = _write_run(path, method, relevant, seed, {})
    for f in (run / "eval").glob("step_*.json"):
        data = json.loads(f.read_text())
        data["goals"]["push_blue_1"] = push_blue_1
        f.write_text(json.dumps(data))
    return run


def test_exclude_goal_leaves_it_out_of_every_group_and_says_so(tmp_path):
    runs = [_one_push_run(tmp_path / f"poel-s{s}", "poel", ["blue_cube"], s, 0.5 + 0.1 * s) for s in range(2)]
    runs += [_one_push_run(tmp_path / f"lexa-s{s}", "lexa", [], s, 0.0) for s in range(2)]
    kept = {r["group"]: r for r in compare(collect(runs), "lexa")}
    assert kept["pushing/blue"]["difference"] == pytest.approx(0.55 / 4) and kept["pushing/blue"]["ci_low"] > 0
    left = {r["group"]: r for r in compare(collect(runs, ["push_blue_1"]), "lexa")}
    assert left["pushing/blue"]["difference"] == 0.0 and left["pushing/blue"]["excluded_goals"] == ["push_blue_1"]
    assert "Goals left out of every group: push_blue_1." in compare_markdown(list(left.values()))
    out = tmp_path / "out"
    assert main(["plot", *map(str, runs), "-o", str(out / "f.png"), "--table", str(out / "t"), "--compare", "lexa",
                 "--exclude-goal", "push_blue_1"]) == 0
    assert "Goals left out of every group: push_blue_1." in (out / "t.md").read_text()
    assert json.loads((out / "t_vs_lexa.json").read_text())[0]["excluded_goals"] == ["push_blue_1"]
    per_goal = json.loads((out / "t_goals.json").read_text())
    assert per_goal[0]["goals"]["push_blue_1"]["runs_with_success"] == 2  # the per-goal table keeps every goal


def test_exclude_goal_refuses_a_typo_and_old_files(tmp_path, capsys):
    run = _write_run(tmp_path / "lexa-s0", "lexa", [], 0, {"posture": 1.0})
    assert main(["plot", str(run), "-o", str(tmp_path / "f.png"), "--exclude-goal", "push_blu_1"]) == 2
    assert "push_blu_1" in capsys.readouterr().err
    old = _write_run(tmp_path / "old-s0", "lexa", [], 0, {})
    for f in (old / "eval").glob("step_*.json"):
        f.write_text(json.dumps({"step": int(f.stem[5:]), "categories": {"all": 0.0}}))  # before per-goal results
    with pytest.raises(PoelError, match="no per-goal results"):
        collect([old], ["push_blue_1"])
    assert collect([old])  # without the option the stored groups still read


def test_exclude_goal_refuses_goals_of_another_scene():
    goals = {g.name: 0.0 for g in GOALS} | {"push_purple_0": 1.0}  # a goal this task does not have
    data = {"step": 7, "goals": goals, "categories": {"pushing/blue": 0.5}}
    assert eval_groups(data) == {"pushing/blue": 0.5}  # without the option: the stored groups
    with pytest.raises(PoelError, match="no per-goal results"):
        eval_groups(data, exclude=["push_blue_1"])
