"""Crash consistency: a run SIGKILLed at 20+ random moments (inside replay-chunk, checkpoint, evaluation and log
writes, just after renames, and at random times), resumed after each kill, ends bit-identical to a run that was
never killed. ``POEL_CRASH_SEED`` and ``POEL_CRASH_KILLS`` draw other moments or more of them."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


def test_a_run_killed_at_random_moments_ends_bit_identical_to_an_unkilled_one(tmp_path):
    seed, kills = os.environ.get("POEL_CRASH_SEED", "0"), os.environ.get("POEL_CRASH_KILLS", "24")
    # a fresh process forks the attempts: nothing of this test process (threads, open files) is inherited
    out = subprocess.run([sys.executable, "-m", "poel_trainer.run.crashtest", "--json", "--seed", seed,
                          "--kills", kills, "--workdir", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert out.stdout.startswith("{"), out.stderr[-3000:]
    summary = json.loads(out.stdout)
    assert summary["failure"] is None, summary["failure"]
    assert summary["kills"] >= min(20, int(kills)), summary
    assert summary["kills_by_file"].get("replay", 0) >= 1 and summary["kills_by_file"].get("checkpoint", 0) >= 1
    assert set(summary["kills_by_moment"]) == {"write", "rename", "time"}
    assert summary["identical"], summary["differences"]
    assert out.returncode == 0


@pytest.mark.slow
def test_lexa_resumes_bit_exact_from_every_checkpoint(tmp_path):
    """The smallest LEXA: resumed from each of its checkpoints, weights, optimiser moments, replay, evaluations
    and logs equal the unbroken run's (about 5 CPU-minutes)."""
    from poel_trainer.run.resumecheck import resume_from_each

    rows = resume_from_each("lexa", "smoke", 160, 20, ['run.eval_goals=["posture_home"]', "run.eval_every=40"],
                            workdir=tmp_path)
    assert len(rows) == 7 and all(r["identical"] for r in rows), rows
