"""``poel purpose --interpreter llava`` with ``--set interpreter.KEY=V``, and ``poel bench interpreter``."""

from __future__ import annotations

import json

from poel_core.cli.main import main

OBJECT_NAMES = {"red_cube", "green_cube", "blue_cube", "left_box", "right_box"}


def test_purpose_in_process(smollm2, threads, capsys):
    code = main(["purpose", "learn to manipulate blue objects", "--interpreter", "llava",
                 "--set", f"interpreter.model={smollm2}", "--option", f"n_threads={threads}", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == (0 if out["matched"] else 1)
    assert out["interpreter"] == "llava" and out["model"] == smollm2.name
    raw = json.loads(out["raw"])["rationale"]  # the interpreter keeps it with its whitespace collapsed
    assert set(out["relevant"]) <= OBJECT_NAMES and " ".join(raw.split()) == " ".join(out["rationale"].split())


def test_purpose_through_ollama_options(ollama, capsys):
    code = main(["purpose", "learn to lift the red cube", "--interpreter", "llava", "--set",
                 f"interpreter.server={ollama.url}", "--set", "interpreter.api=ollama",
                 "--set", "interpreter.model=llava:7b-v1.5-q4_0"])
    out = capsys.readouterr().out
    assert code == 0
    assert "interpreter: llava (llava:7b-v1.5-q4_0)" in out and "relevant:    red_cube  [matched]" in out


def test_purpose_environment_variables(ollama, monkeypatch, capsys):
    monkeypatch.setenv("POEL_LLAVA_SERVER", ollama.url)
    monkeypatch.setenv("POEL_LLAVA_API", "ollama")
    assert main(["purpose", "learn to lift the green cube", "--interpreter", "llava", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["relevant"] == ["green_cube"]


def test_errors_are_one_line_exit_2(tmp_path, capsys):
    missing = tmp_path / "llava-v1.5-7b-Q4_K.gguf"
    assert main(["purpose", "x", "--interpreter", "llava", "--set", f"interpreter.model={missing}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: model file") and "interpreter.mmproj=PATH" in err[-1]
    assert main(["purpose", "x", "--interpreter", "llava", "--set", "interpreter.server=http://127.0.0.1:9",
                 "--set", "interpreter.api=ollama", "--option", "timeout=3"]) == 2
    assert "cannot reach the Ollama server" in capsys.readouterr().err
    assert main(["purpose", "x", "--set", "interpreter.model=m.gguf"]) == 2  # the rule interpreter takes no model
    assert "interpreter 'rule' takes no options" in capsys.readouterr().err
    assert main(["purpose", "x", "--interpreter", "llava", "--set", "interpreter.timeout=soon"]) == 2
    assert "interpreter.timeout expects a number, got 'soon'" in capsys.readouterr().err
    assert main(["purpose", "x", "--interpreter", "llava", "--model", "m.gguf"]) == 2  # the old flag is gone
    assert "unrecognized arguments: --model" in capsys.readouterr().err


def test_declared_options_match_the_settings():
    """Every field of Settings is a declared option with the same default, so the record cannot drift."""
    import dataclasses

    from poel_llm_llava.settings import ENV, Settings

    from poel_core.registry import get_registry

    record = get_registry().get("interpreter", "llava")
    fields = {f.name: f.default for f in dataclasses.fields(Settings)}
    assert {o.name: o.default for o in record.options} == fields
    assert {o.name: o.env for o in record.options if o.env} == ENV
    assert record.option("api").choices == ("ollama", "openai")


def test_run_takes_the_interpreter_options(ollama, tmp_path, monkeypatch, capsys):
    """``poel run --interpreter llava --set interpreter.KEY=V``: no environment variable; run.json keeps them.

    The model server is the Ollama stand-in (an in-process GGUF takes the same path: ``model`` is one more
    option, see test_purpose_in_process); a resume reads the options back from run.json.
    """
    for var in ("POEL_LLAVA_MODEL", "POEL_LLAVA_MMPROJ", "POEL_LLAVA_SERVER", "POEL_LLAVA_API"):
        monkeypatch.delenv(var, raising=False)
    logdir = tmp_path / "run"
    args = ["run", "--agent", "random", "--config", "smoke", "--method", "poel", "--purpose",
            "learn to lift the red cube", "--interpreter", "llava", "--set", 'run.eval_goals=["posture_home"]',
            "--logdir", str(logdir), "--no-progress", "--json"]
    options = [f"interpreter.server={ollama.url}", "interpreter.api=ollama", "interpreter.model=llava:7b-v1.5-q4_0"]
    assert main(args + ["--steps", "40"] + [x for o in options for x in ("--set", o)]) == 0, capsys.readouterr().err
    meta = json.loads((logdir / "run.json").read_text())
    assert meta["options"] == {"interpreter": {"server": ollama.url, "api": "ollama", "model": "llava:7b-v1.5-q4_0"}}
    purpose = json.loads((logdir / "purpose.json").read_text())
    assert purpose["interpretation"]["model"] == "llava:7b-v1.5-q4_0"
    assert purpose["interpretation"]["relevant"] == ["red_cube"]
    assert main(args + ["--steps", "60", "--resume"]) == 0, capsys.readouterr().err  # options from run.json


def test_bench_interpreter(ollama, threads, capsys):
    """One purpose of each kind; the Ollama stand-in answers with the colour words it finds, so its score is known."""
    code = main(["bench", "interpreter", "--json", "--per-kind", "1", "--set", f"interpreter.server={ollama.url}",
                 "--set", "interpreter.api=ollama", "--threads", str(threads)])
    rows = json.loads(capsys.readouterr().out)
    assert code == 0 and [r["kind"] for r in rows] == ["rule", "local", "ollama"]
    for row in rows:
        assert "error" not in row, row
        assert row["interpretations"] == 3 and row["well_formed"] == 3
        assert set(row["accuracy"]) == {"all", "rule", "paraphrase", "multi"}
        assert 0 <= row["load_s"] and 0 <= row["min_s"] <= row["median_s"] <= row["max_s"]
        assert row["attempts"] >= 3 and row["retries"] == row["attempts"] - 3
        assert len(row["wrong"]) == 3 - round(row["accuracy"]["all"] * 3)
    assert rows[0]["correct"] == {"rule": "1/1", "paraphrase": "1/1", "multi": "1/1"}
    # "crimson brick" names no colour word the stand-in looks for
    assert rows[2]["correct"] == {"rule": "1/1", "paraphrase": "0/1", "multi": "1/1"}
    assert [w["purpose"] for w in rows[2]["wrong"]] == ["get good at handling the crimson brick"]
    assert "small stand-in" in rows[1]["backend"] and rows[1]["model"].startswith("SmolLM2")
    assert rows[1]["completion_tokens_per_s"] > 0
    assert rows[2]["model"] == "llava:7b-v1.5-q4_0" and rows[2]["takes_images"] is True


def test_bench_purpose_set_and_rule_scores():
    """At least 40 purposes, every kind well represented, expected names from the scene; the rule row on all of them."""
    from poel_llm_llava.bench import measure
    from poel_llm_llava.benchset import CASES, KINDS
    from poel_task_tabletop.scene import DEFAULT_SCENE

    from poel_core.registry import create

    names = {o.name for o in DEFAULT_SCENE.objects}
    assert len(CASES) >= 40 and len({c.purpose for c in CASES}) == len(CASES)
    assert all(sum(c.kind == k for c in CASES) >= 13 for k in KINDS)
    assert all(c.expected and set(c.expected) <= names for c in CASES)
    row = measure("rule", lambda: create("interpreter", "rule"), CASES)
    assert row["accuracy"]["rule"] == 1.0 and row["accuracy"]["multi"] == 1.0
    # keyword rules cannot read "coloured like the sky": the paraphrases are where a language model must help
    assert 0.5 < row["accuracy"]["paraphrase"] < 1.0
    assert {w["kind"] for w in row["wrong"]} == {"paraphrase"}


def test_bench_reports_a_broken_backend(capsys):
    code = main(["bench", "interpreter", "--no-smollm2", "--no-rule", "--set", "interpreter.server=http://127.0.0.1:9",
                 "--set", "interpreter.api=openai", "--option", "timeout=3"])
    out = capsys.readouterr().out
    assert code == 1 and "error: cannot reach the OpenAI-compatible server" in out
