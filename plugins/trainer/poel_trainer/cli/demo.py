"""``poel demo``: the main job with offline defaults (what ``make demo`` runs)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from poel_core.cli import output
from poel_core.registry import Command


def commands() -> list[Command]:
    return [Command("demo", "the main job with offline defaults (what 'make demo' runs)", _demo_args, _demo,
                    "trainer")]


def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--purpose", default="learn to manipulate blue objects", help="the purpose sentence")
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--detector", default="oracle", help="detector backend (default: oracle)")
    p.add_argument("--interpreter", default="rule", help="interpreter backend (default: rule)")
    p.add_argument("--config", default="cpu", help="agent preset (default: cpu)")
    p.add_argument("--steps", type=int, default=2000, help="env steps of the training run (default: 2000)")
    p.add_argument("--logdir", default="runs/demo", help="run directory (default: runs/demo; resumed if present)")
    p.add_argument("--trained-dir", default="runs/demo-trained",
                   help="where the shipped trained agent's evaluation and videos go (default: runs/demo-trained)")
    p.add_argument("--no-trained", action="store_true", help="skip the shipped trained agent; only the short run")


def _demo(args: argparse.Namespace) -> int:
    """POEL end to end: purpose -> detector -> interpreter -> short training run -> evaluation table and plot."""
    from pathlib import Path

    from poel_trainer.experiment.plots import figure2, focus_plot
    from poel_trainer.experiment.results import collect, results_table, table_markdown, write_tables
    from poel_trainer.launch import LaunchSpec, launch

    if not args.no_trained:
        _demo_trained(args.config, Path(args.trained_dir))
    print(f"POEL demo{'' if args.no_trained else ', part 2 (the pipeline)'}: purpose {args.purpose!r}, {args.sim} + "
          f"{args.detector} detector + {args.interpreter} interpreter, {args.steps} env steps of the "
          f"{args.config!r} preset -> {args.logdir}")
    spec = LaunchSpec(sim=args.sim, agent="lexa", preset=args.config, method="poel", purpose=args.purpose,
                      detector=args.detector, interpreter=args.interpreter, steps=args.steps, logdir=args.logdir,
                      resume=(Path(args.logdir) / "run.json").exists(),
                      overrides=[f"run.eval_every={max(args.steps // 2, 1)}", "run.eval_episodes=1",
                                 "run.checkpoint_every=500"])
    launch(spec)
    groups = collect([args.logdir])
    rows = results_table(groups)
    files = write_tables(rows, Path(args.logdir) / "results")
    figs = [figure2(groups, Path(args.logdir) / "figure2.png"), focus_plot(groups, Path(args.logdir) / "focus.png")]
    print()
    print(table_markdown(rows))
    print("\nwrote: " + ", ".join(str(f) for f in files + figs))
    if not args.no_trained:
        print(f"({args.steps} env steps show the pipeline, not learning: the trained agent's table is part 1, "
              f"in {args.trained_dir})")
    print("the reproduction of the paper at 100,000 steps, POEL against LEXA, with the measured reasons: "
          "docs/results.md")
    return 0


def _demo_trained(preset: str, out: Path) -> None:
    """The trained agent the lexa plugin ships for ``preset``, on the 24 goals: table, JSON and per-goal videos.

    This is the table a newcomer should see first: the short demo run only shows the pipeline (2000 steps
    train nothing yet), while the shipped agent had 100,000 steps (see docs/results.md).
    """
    from poel_trainer.report import video
    from poel_trainer.run import evaluate_run
    from poel_trainer.run.agentfile import read, trained_agent

    path = trained_agent("lexa", preset)
    if path is None:
        print(f"(the lexa plugin ships no trained agent for the {preset!r} preset; skipping that part)")
        return
    shipped = read(path)
    print(f"POEL demo, part 1: the shipped trained LEXA agent ({shipped.step:,} env steps of the {preset!r} preset "
          f"on {shipped.sim}; {path.name}) on the 24 goals, 1 episode each -> {out}")
    recorder = video.MediaRecorder(size=128) if video.encoder_available() else None
    result = evaluate_run(path, episodes=1, recorder=recorder)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eval.json").write_text(json.dumps(result, indent=2))
    rows = [[goal, f"{value:.2f}"] for goal, value in result["goals"].items()]
    print(output.table(["goal", "success"], rows))
    print()
    print(output.table(["category", "success"], [[k, f"{v:.2f}"] for k, v in result["categories"].items()]))
    if shipped.evaluation is not None:
        print(f"(its evaluation in training, {shipped.evaluation['episodes']} episodes per goal: all "
              f"{shipped.evaluation['categories']['all']:.2f}; 'poel eval {path} --episodes 3' repeats it)")
    if recorder is not None:
        manifest = video.save(out / "videos", recorder.episodes, "mp4",
                              {k: result[k] for k in ("run", "checkpoint", "step", "sim", "agent", "start")})
        print(f"wrote {out / 'eval.json'} and {len(recorder.episodes)} videos, one per goal, in {manifest.parent}")
    else:
        print(f"wrote {out / 'eval.json'} (no videos: install imageio and imageio-ffmpeg for them)")
    print()
