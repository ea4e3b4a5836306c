"""``poel experiment --sweep``: every entry once per swept value, compared with the LEXA of its own value."""

from __future__ import annotations

import json
import sys

import pytest
from poel_trainer.experiment import paper_grid
from poel_trainer.experiment.compare import compare
from poel_trainer.experiment.ray_runner import _task
from poel_trainer.experiment.results import collect
from poel_trainer.experiment.sweep import combinations, parse_sweep, short_keys

from poel_core.cli import main
from poel_core.errors import ConfigError

GOALS = 'run.eval_goals=["posture_home","reach_blue"]'  # two goals per evaluation: short runs
WEIGHT = "agent.achiever.object_weight"
SOFT = "agent.explorer.reward_options.purpose_proximity.soft"


@pytest.mark.parametrize(("items", "sets", "message"), [
    (["agent.achiever.object_weight"], [], "is not KEY=V1,V2"),
    (["=1,3"], [], "is not KEY=V1,V2"),
    ([f"{WEIGHT}=1,,3"], [], "has an empty value"),
    ([f"{WEIGHT}=1,3,1"], [], "repeats a value"),
    ([f"{WEIGHT}=1,a b"], [], "cannot name a run directory"),
    ([f"{WEIGHT}=1,3"], [f"{WEIGHT}=2"], "is also given with --set"),
    ([f"{WEIGHT}=1,3", f"{WEIGHT}=5"], [], "is given twice"),
])
def test_a_bad_sweep_is_refused_with_the_fix(items, sets, message):
    with pytest.raises(ConfigError, match=message):
        parse_sweep(items, sets)


def test_names_are_short_but_never_ambiguous():
    assert short_keys(["agent.explorer.gamma", "agent.achiever.gamma"]) == {
        "agent.explorer.gamma": "explorer.gamma", "agent.achiever.gamma": "achiever.gamma"}
    assert short_keys(["a.x.gamma", "b.x.gamma", WEIGHT]) == {
        "a.x.gamma": "a.x.gamma", "b.x.gamma": "b.x.gamma", WEIGHT: "achiever.object_weight"}
    combos = combinations(parse_sweep([f"{WEIGHT}=1,3", "agent.explorer.gamma=0.9,0.95"]))
    assert [c[0] for c in combos] == ["achiever.object_weight=1-explorer.gamma=0.9",
                                      "achiever.object_weight=1-explorer.gamma=0.95",
                                      "achiever.object_weight=3-explorer.gamma=0.9",
                                      "achiever.object_weight=3-explorer.gamma=0.95"]
    assert combos[1][1] == "achiever.object_weight=1, explorer.gamma=0.95"
    assert combos[1][2] == [f"{WEIGHT}=1", "agent.explorer.gamma=0.95"]
    assert combinations([]) == [("", "", [])]


def test_a_swept_term_option_multiplies_only_the_methods_that_sum_the_term(tmp_path):
    sweep = parse_sweep([f"{WEIGHT}=1,3", f"{SOFT}=true,false"])
    runs = paper_grid(str(tmp_path), preset="smoke", seeds=2, lexa_seeds=1, only=["lexa", "poel-blue"], sweep=sweep)
    names = [r.spec.logdir.rsplit("/", 1)[1] for r in runs]
    assert len([n for n in names if n.startswith("poel-blue")]) == 2 * 2 * 2  # 4 combinations x 2 seeds
    assert sorted(n for n in names if n.startswith("lexa")) == [  # LEXA has no purpose term: the weight only
        "lexa-achiever.object_weight=1-s0", "lexa-achiever.object_weight=3-s0"]
    blue = next(r for r in runs if r.spec.logdir.endswith("poel-blue-achiever.object_weight=3-purpose_proximity"
                                                           ".soft=false-s1"))
    assert blue.label == "poel-blue [achiever.object_weight=3, purpose_proximity.soft=false]"
    assert f"{WEIGHT}=3" in blue.spec.overrides and f"{SOFT}=false" in blue.spec.overrides
    assert paper_grid(str(tmp_path), preset="smoke", seeds=1, lexa_seeds=1, only=["lexa"])[0].spec.logdir.endswith(
        "/lexa-s0")  # no sweep: the grid's names are unchanged


def test_a_bad_swept_value_stops_the_call_before_any_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # nothing may start
    code = main(["experiment", "--config", "smoke", "--only", "lexa", "--lexa-seeds", "1", "--root",
                 str(tmp_path / "runs"), "--sweep", f"{WEIGHT}=1,heavy"])
    assert code == 2
    err = capsys.readouterr().err
    assert "expects a number, got 'heavy'" in err and not (tmp_path / "runs").exists()


def test_a_sweep_grid_compares_each_method_with_the_lexa_of_its_own_value(tmp_path, capsys, monkeypatch):
    root, exp = tmp_path / "runs", tmp_path / "export"
    args = ["experiment", "--grid", "paper", "--config", "smoke", "--steps", "40", "--only", "lexa,poel-blue",
            "--seeds", "1", "--lexa-seeds", "1", "--root", str(root), "--export", str(exp),
            "--set", GOALS, "--set", "run.eval_every=20", "--sweep", "agent.achiever.gamma=0.9,0.95", "--json"]
    runs = paper_grid(str(root), preset="smoke", steps=40, seeds=1, lexa_seeds=1, only=["lexa", "poel-blue"],
                      overrides=[GOALS, "run.eval_every=20"], sweep=parse_sweep(["agent.achiever.gamma=0.9,0.95"]))
    for run in runs:  # the runs, as the grid's Ray tasks would make them
        assert _task(run.to_dict()["spec"])["status"] == "done"
    capsys.readouterr()
    monkeypatch.setitem(sys.modules, "ray", None)  # every run is complete: the call only makes the tables
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert {r["status"] for r in out["runs"]} == {"complete (skipped)"}
    groups = collect(sorted(str(p) for p in exp.iterdir() if (p / "run.json").exists()))
    assert set(groups) == {"lexa [achiever.gamma=0.9]", "lexa [achiever.gamma=0.95]",
                           "poel [blue_cube; achiever.gamma=0.9]", "poel [blue_cube; achiever.gamma=0.95]"}
    rows = json.loads((exp / "results_vs_lexa.json").read_text())
    pairs = {(r["method"], r["baseline"]) for r in rows}
    assert pairs == {("poel [blue_cube; achiever.gamma=0.9]", "lexa [achiever.gamma=0.9]"),
                     ("poel [blue_cube; achiever.gamma=0.95]", "lexa [achiever.gamma=0.95]")}
    assert rows == compare(groups, "lexa")
    assert "| baseline |" in (exp / "results_vs_lexa.md").read_text()  # each row names its own baseline
