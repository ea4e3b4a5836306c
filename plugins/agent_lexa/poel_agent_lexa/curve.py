"""``poel bench curve``: a run's learning curve (success per category vs env steps) against a baseline run.

Reads only the run directories' JSON (run.json, eval/step_*.json), writes
``OUT.png`` and ``OUT.json`` (curves, final numbers, the margins over the
baseline, the command that made each run and the machine it ran on).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path
from typing import Any

CATEGORIES = ("posture", "reaching", "pushing", "pick_place")


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", help="the learning run's directory")
    p.add_argument("--baseline", required=True, help="the baseline run's directory (e.g. the random agent)")
    p.add_argument("-o", "--output", required=True, help="output stem: writes STEM.png and STEM.json")
    p.add_argument("--final-episodes", type=int, default=0,
                   help="also evaluate both runs' latest checkpoints with this many episodes per goal")
    p.add_argument("--json", action="store_true", help="print the JSON")


def command_of(meta: dict[str, Any], rd: Path, steps: int) -> str:
    """The ``poel run`` line that reproduces a run (its config is given as the preset plus overrides)."""
    from poel_trainer.run.config import agent_presets

    from poel_core.config import flatten

    cfg = meta["config"]
    preset_name, base = "custom", {}
    for name, preset in agent_presets(meta["agent"]).items():
        diff = {k for k, v in flatten(cfg).items() if flatten(preset).get(k, object()) != v}
        if not base or len(diff) < len(base["diff"]):
            preset_name, base = name, {"diff": diff}
    sets = " ".join(f"--set {k}={json.dumps(flatten(cfg)[k])}" for k in sorted(base.get("diff", ())))
    return (f"poel run --sim {meta['sim']} --agent {meta['agent']} --config {preset_name} --steps {steps} "
            f"--seed {meta['seed']} --logdir {rd} {sets}").strip()


def load_curve(rd: Path) -> dict[str, Any]:
    meta = json.loads((rd / "run.json").read_text())
    evals = [json.loads(p.read_text()) for p in sorted((rd / "eval").glob("step_*.json"))]
    rows = [{"step": e["step"], **e["categories"]} for e in evals]
    episodes = sorted({int(e.get("episodes", 1)) for e in evals})  # per goal, as each evaluation recorded it
    steps = max((r["step"] for r in rows), default=0)
    wall = None
    metrics = rd / "metrics.jsonl"
    if metrics.exists():
        walls = [json.loads(line).get("perf/wall_s") for line in metrics.read_text().splitlines() if line.strip()]
        walls = [w for w in walls if w is not None]
        wall = max(walls) if walls else None
    return {"dir": str(rd), "sim": meta["sim"], "agent": meta["agent"], "seed": meta["seed"],
            "command": command_of(meta, rd, steps), "wall_s": wall, "evals": rows, "episodes": episodes,
            "final": rows[-1] if rows else {}}


def _episodes(curve: dict[str, Any]) -> str:
    """``3``, or ``1-3`` where a run's evaluations differ (the title must not claim one episode for three)."""
    eps = curve.get("episodes") or [1]
    return str(eps[0]) if len(eps) == 1 else f"{eps[0]}-{eps[-1]}"


def plot(run: dict[str, Any], base: dict[str, Any], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6), sharey=True)
    for ax, cat in zip(axes, CATEGORIES, strict=True):
        for curve, style, label in ((run, "-o", run["agent"]), (base, "--s", base["agent"])):
            xs = [r["step"] for r in curve["evals"]]
            ys = [r.get(cat, 0.0) for r in curve["evals"]]
            ax.plot(xs, ys, style, label=label, markersize=4)
        ax.set_title(cat.replace("_", " and "))
        ax.set_xlabel("env steps")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success at the final step")
    axes[0].legend()
    fig.suptitle(f"{run['agent']} vs {base['agent']} on {run['sim']} (24 goals; episodes per goal and evaluation: "
                 f"{_episodes(run)} and {_episodes(base)})")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def run(args: argparse.Namespace) -> int:
    learner, base = load_curve(Path(args.run)), load_curve(Path(args.baseline))
    if args.final_episodes > 0:  # a fresh evaluation of the latest checkpoints
        from poel_trainer.run import evaluate_run

        for curve in (learner, base):
            result = evaluate_run(curve["dir"], episodes=args.final_episodes)
            curve["final_eval"] = {"episodes": args.final_episodes, "step": result["step"],
                                   "goals": result["goals"], "categories": result["categories"]}
            curve["final"] = {"step": result["step"], **result["categories"]}
    margins = {c: learner["final"].get(c, 0.0) - base["final"].get(c, 0.0) for c in CATEGORIES}
    stem = Path(args.output)
    png = plot(learner, base, stem.with_suffix(".png"))
    payload = {"run": learner, "baseline": base, "margin_over_baseline": margins,
               "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                           "processor": platform.processor() or platform.machine()},
               "figure": str(png)}
    stem.with_suffix(".json").write_text(json.dumps(payload, indent=2))
    if args.json:
        print(json.dumps(payload, indent=2))
    else:
        print(f"wrote {png} and {stem.with_suffix('.json')}")
        for c in CATEGORIES:
            print(f"{c:12s} {learner['final'].get(c, 0.0):.2f} vs {base['final'].get(c, 0.0):.2f}"
                  f" ({margins[c]:+.2f})")
    return 0
