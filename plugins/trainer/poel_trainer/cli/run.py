"""``poel run``, ``poel eval`` and ``poel config show``: generic over agent and simulator plugins."""

from __future__ import annotations

import argparse
import json

from poel_core.cli import output
from poel_core.registry import Command


def commands() -> list[Command]:
    return [
        Command("run", "train an agent (or continue a run with --resume)", _run_args, _run, "trainer"),
        Command("eval", "evaluate a run's latest checkpoint (or an agent file) on the 24 goals", _eval_args, _eval,
                "trainer"),
        Command("config show", "print an agent preset as key=value lines", _show_args, _show, "trainer"),
    ]


def _run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--task", default=None, help="task backend ('poel plugins' lists them; default: tabletop, or "
                   "with --resume the task the run recorded)")
    p.add_argument("--agent", default="lexa", help="agent backend (default: lexa)")
    p.add_argument("--config", default="smoke", help="preset of the agent: smoke, cpu, paper (default: smoke)")
    p.add_argument("--steps", type=int, default=None, help="total env steps (default: the preset's run.steps)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--logdir", default=None, help="run directory (default: runs/<agent>-<config>-<sim>-s<seed>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --logdir")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key, or set a backend option: sim.KEY, detector.KEY, interpreter.KEY, "
                   "speech.KEY ('poel plugins' lists them)")
    p.add_argument("--device", default="cpu", help="cpu or cuda (default: cpu)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the final evaluation as JSON")
    p.add_argument("--method", choices=None, default=None,
                   help="lexa | alan | poel | poel_rewards_only | poel_starts_only: the explorer's reward "
                   "terms and episode start together")
    p.add_argument("--purpose", default="", help='the purpose, e.g. "learn to manipulate blue objects"')
    p.add_argument("--purpose-audio", default="", help="a WAV file with the spoken purpose (speech plugin)")
    p.add_argument("--speech", default="whisper", help="speech backend for --purpose-audio (default: whisper)")
    p.add_argument("--detector", default="oracle", help="detector backend for the first frame (default: oracle)")
    p.add_argument("--interpreter", default="rule", help="purpose interpreter backend (default: rule)")


def _run(args: argparse.Namespace) -> int:
    from ..launch import LaunchSpec, launch

    spec = LaunchSpec(sim=args.sim, agent=args.agent, preset=args.config, method=args.method,
                      purpose=args.purpose, purpose_audio=args.purpose_audio, speech=args.speech,
                      detector=args.detector, interpreter=args.interpreter, steps=args.steps, seed=args.seed,
                      logdir=args.logdir or "", resume=args.resume, overrides=list(args.set), device=args.device,
                      progress=not args.no_progress, task=args.task)
    logdir = spec.logdir or spec.default_logdir()
    spec.logdir = logdir
    result = launch(spec)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"run directory: {logdir}")
        _print_eval(result)
    return 0


def _print_eval(result: dict) -> None:
    cats = result.get("categories", {})
    if not cats:
        print("no evaluation yet")
        return
    dist = result.get("category_distances", {})
    if not dist:
        print(output.table(["category", "success"], [[k, f"{v:.2f}"] for k, v in cats.items()]))
        return
    # the final distance's unit is the success test's: rad for posture, m for the rest
    arm = result.get("category_arm_distances", {})
    rows = [[k, f"{v:.2f}", f"{dist[k]:.3f}" if k in dist else "", f"{arm[k]:.2f}" if k in arm else ""]
            for k, v in cats.items()]
    print(output.table(["category", "success", "final distance (posture: rad, else m)", "arm error (rad)"], rows))
    print("per goal (JSON: distances, start_distances, closest_distances): poel eval RUN --json")


def _eval_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", help="a run directory written by 'poel run', or an agent file (.safetensors) "
                   "written by 'poel export-agent'")
    p.add_argument("--set", action="append", default=[], metavar="sim.KEY=VALUE",
                   help="change a simulator option of the run (run.json's are used otherwise; repeatable)")
    p.add_argument("--task", default=None, help="evaluate on this task's goals (default: the task the run recorded)")
    p.add_argument("--episodes", type=int, default=1, help="episodes per goal (default: 1)")
    p.add_argument("--start", default=None, metavar="OBJECT",
                   help="start every episode near this cube (e.g. blue_cube) instead of home, to measure what "
                        "near-object training starts do to the achiever")
    p.add_argument("--device", default="cpu")
    p.add_argument("--video", default=None, metavar="DIR",
                   help="write one video per goal episode here (goal image beside the frames, outcome marked), "
                        "with the goal images, final frames and videos.json; 'poel report' shows RUN/videos")
    p.add_argument("--video-format", default="mp4", choices=["mp4", "gif"], help="video format (default: mp4)")
    p.add_argument("--video-size", type=int, default=128, help="frame side in pixels (default: 128)")
    p.add_argument("--json", action="store_true", help="print JSON")


def _eval(args: argparse.Namespace) -> int:
    from ..run import evaluate_run

    recorder = None
    if args.video is not None:
        from poel_core.errors import ConfigError

        from ..report import video

        if not video.encoder_available():
            raise ConfigError("--video needs imageio and imageio-ffmpeg", "pip install 'poel-core[media]'")
        if not 16 <= args.video_size <= 1024:
            raise ConfigError(f"--video-size {args.video_size} is out of range", "give 16 to 1024 pixels")
        video.prepare_dir(args.video)
        recorder = video.MediaRecorder(size=args.video_size)
    result = evaluate_run(args.run_dir, episodes=args.episodes, device=args.device, start=args.start,
                          recorder=recorder, sets=args.set, task=args.task)
    if recorder is not None:
        manifest = video.save(args.video, recorder.episodes, args.video_format,
                              {k: result[k] for k in ("run", "checkpoint", "step", "sim", "agent", "start")})
        result["videos"] = str(manifest)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{result['run']}: {result['agent']} on {result['sim']} ({result['task']}), {result['checkpoint']} "
          f"(env step {result['step']}), {result['episodes']} episode(s) per goal from {result['start']}")
    print(output.table(["goal", "success"], [[k, f"{v:.2f}"] for k, v in result["goals"].items()]))
    print()
    _print_eval(result)
    if recorder is not None:
        print(f"\nwrote {len(recorder.episodes)} videos and {result['videos']}")
    return 0


def _show_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--agent", default="lexa")
    p.add_argument("--config", default="smoke")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")


def _show(args: argparse.Namespace) -> int:
    from poel_core.config import flatten

    from ..run import resolve_config

    cfg = resolve_config(args.agent, args.config, args.set)
    if args.json:
        print(json.dumps(cfg, indent=2))
    else:
        for k, v in flatten(cfg).items():
            print(f"{k}={json.dumps(v)}")
    return 0
