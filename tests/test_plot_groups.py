"""``poel plot`` never pools runs of one method trained with different settings into one group of seeds."""

from __future__ import annotations

import json

import pytest
from poel_trainer.experiment.compare import compare
from poel_trainer.experiment.results import apply_names, collect, parse_names
from poel_trainer.run.config import resolve_config

from poel_core.errors import ConfigError, PoelError


def _run(path, seed, overrides=(), drop=()):
    cfg = resolve_config("lexa", "cpu", list(overrides))
    cfg["method"] = {"name": "lexa"}
    for key in drop:  # a run.json written before the key existed
        section, name = key.rsplit(".", 1)
        node = cfg
        for part in section.split("."):
            node = node[part]
        del node[name]
    path.mkdir(parents=True)
    (path / "run.json").write_text(json.dumps({"sim": "pybullet", "agent": "lexa", "seed": seed, "config": cfg}))
    (path / "eval").mkdir()
    (path / "eval" / "step_0000010000.json").write_text(json.dumps(
        {"step": 10000, "episodes": 3, "categories": {"posture": 1.0, "reaching/blue": seed % 2}}))
    (path / "metrics.jsonl").write_text("")
    return path


def test_changed_settings_split_the_group_and_bookkeeping_does_not(tmp_path):
    runs = [_run(tmp_path / "a0", 0), _run(tmp_path / "a1", 1, ["run.keep_every=10000", "agent.threads=2"]),
            _run(tmp_path / "b0", 0, ["agent.achiever.gamma=0.9"]),
            _run(tmp_path / "old", 2, drop=["agent.explorer.reward_scale"])]  # absent = the preset's default
    groups = collect(runs)
    assert sorted(groups) == ["lexa [achiever.gamma=0.95]", "lexa [achiever.gamma=0.9]"]
    assert len(groups["lexa [achiever.gamma=0.95]"]) == 3 and len(groups["lexa [achiever.gamma=0.9]"]) == 1
    assert list(collect(runs[:2])) == ["lexa"]  # one configuration: the plain label
    with pytest.raises(PoelError, match="matches several methods"):
        compare(groups, "lexa")


def test_a_key_set_away_from_its_default_splits_even_when_older_runs_lack_it(tmp_path):
    runs = [_run(tmp_path / "old", 0, drop=["agent.explorer.reward_scale"]),
            _run(tmp_path / "new", 0, ["agent.explorer.reward_scale=std"])]
    assert sorted(collect(runs)) == ['lexa [explorer.reward_scale="none"]', 'lexa [explorer.reward_scale="std"]']


def test_names_relabel_groups_and_compare_takes_them(tmp_path):
    runs = [_run(tmp_path / "g" / "a0", 0), _run(tmp_path / "g" / "a1", 1),
            _run(tmp_path / "h" / "b0", 0, ["agent.achiever.gamma=0.9"]),
            _run(tmp_path / "h" / "b1", 1, ["agent.achiever.gamma=0.9"])]
    names = parse_names([f"LEXA={tmp_path}/g/a*", "low discount=b*"])  # path glob, then a directory-name glob
    groups = apply_names(collect(runs), names)
    assert {k: len(v) for k, v in groups.items()} == {"LEXA": 2, "low discount": 2}
    assert [row["baseline"] for row in compare(groups, "LEXA")] == ["LEXA"]
    assert list(apply_names(collect(runs[:2]), [])) == ["lexa"]  # no names: the automatic labels
    # the legend and tables follow the order of the names, unnamed groups after them
    assert list(apply_names(collect(runs), parse_names(["low discount=b*"]))) == ["low discount",
                                                                           "lexa [achiever.gamma=0.95]"]
    assert list(apply_names(collect(runs), parse_names(["B=b*", "A=a*"]))) == ["B", "A"]


def test_a_name_never_pools_two_conditions_and_a_typo_is_reported(tmp_path):
    runs = [_run(tmp_path / "a0", 0), _run(tmp_path / "b0", 0, ["agent.achiever.gamma=0.9"])]
    with pytest.raises(PoelError, match="would pool runs of two conditions"):
        apply_names(collect(runs), parse_names(["all=*"]))
    with pytest.raises(ConfigError, match="matched no run directory: x=lexa-s\\*"):
        apply_names(collect(runs), parse_names(["A=a0", "x=lexa-s*"]))
    with pytest.raises(ConfigError, match="is not NAME=GLOB"):
        parse_names(["LEXA"])


def test_plot_cli_names_reach_the_tables(tmp_path, capsys):
    from poel_core.cli.main import main

    runs = [str(_run(tmp_path / "a0", 0)), str(_run(tmp_path / "a1", 1))]
    assert main(["plot", *runs, "-o", str(tmp_path / "f.png"), "--table", str(tmp_path / "t"),
                 "--name", "LEXA (q1)=a*"]) == 0
    assert "| LEXA (q1) | 2 |" in (tmp_path / "t.md").read_text()
    assert main(["plot", *runs, "-o", str(tmp_path / "f.png"), "--name", "broken"]) == 2
    assert "is not NAME=GLOB" in capsys.readouterr().err


def test_several_lexa_groups_pair_each_method_with_the_lexa_of_its_own_settings(tmp_path):
    """A sweep read by ``poel plot --compare lexa``: no row holds a method against another setting's LEXA."""
    runs = []
    for gamma in ("0.9", "0.95", "0.8"):
        for seed in (0, 1):
            if gamma != "0.8":
                runs.append(_run(tmp_path / f"lexa-{gamma}-s{seed}", seed, [f"agent.achiever.gamma={gamma}"]))
            alan = _run(tmp_path / f"alan-{gamma}-s{seed}", seed, [f"agent.achiever.gamma={gamma}"])
            meta = json.loads((alan / "run.json").read_text())
            meta["config"]["method"] = {"name": "alan"}
            (alan / "run.json").write_text(json.dumps(meta))
            runs.append(alan)
    groups = collect(runs)
    pairs = {(row["method"], row["baseline"]) for row in compare(groups, "lexa")}
    assert pairs == {("alan [achiever.gamma=0.9]", "lexa [achiever.gamma=0.9]"),
                     ("alan [achiever.gamma=0.95]", "lexa [achiever.gamma=0.95]")}  # ALAN* at 0.8 has no LEXA
