"""A two-run grid on local Ray with the smoke preset: runs, skips when complete, tables and plots."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from poel_trainer.experiment import paper_grid
from poel_trainer.experiment.results import mean_se

from poel_core.cli import main


def test_paper_grid_shape():
    runs = paper_grid("/tmp/x")
    labels = [r.label for r in runs]
    assert labels.count("poel-blue") == 3 and labels.count("poel-green") == 3
    assert labels.count("alan") == 3 and labels.count("lexa") == 9
    blue = next(r for r in runs if r.label == "poel-blue")
    assert blue.spec.method == "poel" and "blue" in blue.spec.purpose
    assert len({r.spec.logdir for r in runs}) == len(runs)


def test_ablations_only_when_asked():
    default = {r.label for r in paper_grid("/tmp/x")}
    assert not any("only" in label for label in default)
    with_ablations = paper_grid("/tmp/x", ablations=True)
    labels = [r.label for r in with_ablations]
    assert labels.count("poel-blue-rewards-only") == 3 and labels.count("poel-blue-starts-only") == 3
    methods = {r.label: r.spec.method for r in with_ablations}
    assert methods["poel-blue-rewards-only"] == "poel_rewards_only"
    assert methods["poel-blue-starts-only"] == "poel_starts_only"
    picked = paper_grid("/tmp/x", only=["poel-blue-starts-only"], seeds=2)
    assert [(r.label, r.spec.seed) for r in picked] == [("poel-blue-starts-only", 0), ("poel-blue-starts-only", 1)]
    assert "blue" in picked[0].spec.purpose


def test_purpose_term_options_reach_only_the_methods_that_sum_the_term():
    from poel_trainer.methods import resolve

    from poel_core.errors import ConfigError

    shared = ["agent.explorer.reward_scale=std", "agent.explorer.reward_options.disagreement.heads=3"]
    soft = ["agent.explorer.reward_options.purpose_proximity.soft=true"]
    runs = paper_grid("/tmp/x", seeds=1, lexa_seeds=1, overrides=shared + soft, ablations=True)
    got = {r.label: r.spec.overrides for r in runs}
    for label in ("poel-blue", "poel-green", "poel-blue-rewards-only"):
        assert got[label] == shared + soft
    for label in ("lexa", "alan", "poel-blue-starts-only"):
        assert got[label] == shared
    # each run's config is valid as given (LEXA would refuse the purpose term's option as an unknown key)
    lexa = next(r for r in runs if r.label == "lexa")
    config = lambda spec: resolve(spec.agent, spec.preset, spec.method, spec.overrides, spec.purpose)  # noqa: E731
    assert config(lexa.spec)["agent"]["explorer"]["reward_scale"] == "std"
    blue = next(r for r in runs if r.label == "poel-blue")
    assert config(blue.spec)["agent"]["explorer"]["reward_options"]["purpose_proximity"]["soft"] is True
    with pytest.raises(ConfigError, match="unknown config key"):
        resolve(lexa.spec.agent, lexa.spec.preset, "lexa", shared + soft)
    # a term no method of the grid sums is a typo, not something to drop silently
    with pytest.raises(ConfigError, match="purpose_proximty.*no method of this grid"):
        paper_grid("/tmp/x", overrides=["agent.explorer.reward_options.purpose_proximty.soft=true"])
    with pytest.raises(ConfigError, match="no method of this grid"):
        paper_grid("/tmp/x", only=["lexa"], overrides=soft)


def test_unknown_entry():
    from poel_core.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown grid entries"):
        paper_grid("/tmp/x", only=["poel-red"])


def test_mean_se():
    assert mean_se([1.0, 0.0]) == (0.5, 0.5)
    assert mean_se([0.25]) == (0.25, 0.0)


def test_two_run_grid_on_local_ray(tmp_path, capsys):
    root, exp = tmp_path / "grid", tmp_path / "docs" / "grid"
    args = ["experiment", "--grid", "paper", "--only", "poel-blue,lexa", "--seeds", "1", "--lexa-seeds", "1",
            "--config", "smoke", "--steps", "40", "--root", str(root), "--parallel", "2", "--threads", "1",
            "--json"]
    assert main([*args, "--export", str(exp), "--diagnostics"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["status"] for r in out["runs"]] == ["done", "done"]
    for run in ("poel-blue-s0", "lexa-s0"):  # measured as each finished, while its checkpoint was there
        names = {"diagnose.json", "probe.json", "eval-final.json"} | {f"eval-start-{c}_cube.json"
                                                                      for c in ("red", "green", "blue")}
        assert names <= {f.name for f in (exp / run).iterdir()}, run
        assert json.loads((exp / run / "diagnostics.json").read_text())["failed"] == {}
    assert [Path(r["exported"]).name for r in out["runs"]] == ["poel-blue-s0", "lexa-s0"]  # exported as they finished
    for name in ("results.md", "results.csv", "results.json", "figure2.png", "focus.png"):
        assert (exp / name).stat().st_size > 0, name
    table = json.loads((exp / "results.json").read_text())
    assert {row["method"] for row in table} == {"poel [blue_cube]", "lexa"}
    assert all(row["steps"] == 40 for row in table)
    diffs = json.loads((exp / "results_vs_lexa.json").read_text())  # the report's POEL - LEXA numbers
    assert {(d["method"], d["group"]) for d in diffs} == {("poel [blue_cube]", f"{c}/blue")
                                                         for c in ("reaching", "pushing", "pick_place")}
    purpose = json.loads((exp / "poel-blue-s0" / "purpose.json").read_text())
    assert purpose["interpretation"]["relevant"] == ["blue_cube"]
    assert (root / "lexa-s0" / "replay").is_dir() and not (exp / "lexa-s0" / "replay").exists()

    assert main(args) == 0  # a second call skips the complete runs
    again = json.loads(capsys.readouterr().out)
    assert [r["status"] for r in again["runs"]] == ["complete (skipped)"] * 2
    assert (root / "results.json").exists()  # without --export, the tables go to the root

    fig = tmp_path / "fig.png"
    assert main(["plot", str(root / "poel-blue-s0"), str(root / "lexa-s0"), "-o", str(fig), "--focus",
                 str(tmp_path / "focus.png"), "--table", str(tmp_path / "t")]) == 0
    assert fig.stat().st_size > 0 and (tmp_path / "t.md").exists()
    # the exported runs' probe.json carries the achiever's goal episodes: the imagination table
    assert "pushing/blue_cube" in json.loads((exp / "lexa-s0" / "probe.json").read_text())["goal_imagination"]
    assert main(["plot", str(exp / "poel-blue-s0"), str(exp / "lexa-s0"), "-o", str(fig), "--table",
                 str(tmp_path / "e")]) == 0
    rows = json.loads((tmp_path / "e_imagination.json").read_text())
    assert {(r["method"], r["group"]) for r in rows} >= {("lexa", "pushing/blue"), ("lexa", "pushing/green")}


def test_plot_rejects_non_run_dir(tmp_path):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "poel_core", "plot", str(tmp_path), "-o", str(tmp_path / "f.png")],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "is not a run directory" in res.stderr
