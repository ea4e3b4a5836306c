"""``poel bench curve``: the figure says how many episodes each evaluation had."""

from __future__ import annotations

import json
from pathlib import Path


def _run(root: Path, name: str, agent: str, episodes: list[int]) -> Path:
    from poel_trainer.run.config import resolve_config

    rd = root / name
    (rd / "eval").mkdir(parents=True)
    cfg = resolve_config(agent, "cpu", [])
    (rd / "run.json").write_text(json.dumps({"sim": "pybullet", "agent": agent, "seed": 0, "config": cfg}))
    for i, n in enumerate(episodes):
        step = 1000 * (i + 1)
        cats = {"posture": 0.5 * i, "reaching": 0.0, "pushing": 0.0, "pick_place": 0.0}
        (rd / "eval" / f"step_{step:010d}.json").write_text(json.dumps({"step": step, "episodes": n,
                                                                        "categories": cats}))
    return rd


def test_curve_title_counts_each_runs_episodes(tmp_path, monkeypatch):
    from poel_agent_lexa import curve

    learner = curve.load_curve(_run(tmp_path, "lexa", "lexa", [3, 3]))
    base = curve.load_curve(_run(tmp_path, "random", "random", [1, 3]))
    assert learner["episodes"] == [3] and base["episodes"] == [1, 3]
    assert curve._episodes(learner) == "3" and curve._episodes(base) == "1-3"
    assert learner["final"]["posture"] == 0.5 and "--config cpu" in learner["command"]
    titles = []
    import matplotlib.figure

    real = matplotlib.figure.Figure.suptitle
    monkeypatch.setattr(matplotlib.figure.Figure, "suptitle",
                        lambda self, t, **kw: titles.append(t) or real(self, t, **kw))
    out = curve.plot(learner, base, tmp_path / "fig.png")
    assert out.stat().st_size > 0
    assert "3 and 1-3" in titles[0] and "one episode" not in titles[0]
