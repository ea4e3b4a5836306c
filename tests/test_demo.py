"""``poel demo`` as a newcomer runs it: the shipped trained agent first (table, JSON, one video per goal), then
the pipeline's short run (here 2 steps, so one episode and its evaluation)."""

from __future__ import annotations

import json
import subprocess
import sys

from poel_trainer.report import video


def test_demo_shows_the_trained_agent_then_the_pipeline(tmp_path):
    trained, logdir = tmp_path / "trained", tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "poel_core", "demo", "--steps", "2", "--logdir", str(logdir),
                           "--trained-dir", str(trained)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    out = done.stdout
    assert out.index("part 1") < out.index("part 2")  # the trained table comes first
    result = json.loads((trained / "eval.json").read_text())
    assert result["step"] == 100_000 and len(result["goals"]) == 24
    assert result["categories"]["posture"] >= 0.5  # trained: an untrained achiever holds no posture
    assert f"posture           {result['categories']['posture']:.2f}" in out
    if video.encoder_available():
        manifest = json.loads((trained / "videos" / "videos.json").read_text())
        assert len(manifest["episodes"]) == 24
        assert all((trained / "videos" / e["video"]).stat().st_size > 0 for e in manifest["episodes"])
    assert (logdir / "results.md").exists() and (logdir / "figure2.png").exists()
