"""Why might POEL not beat LEXA? Measured from a run directory, not guessed.

POEL's two changes act through the replay: the episode starts put the
gripper near the purpose cube, and the proximity and lifting heads learn
from the labels of stored steps. If the labels never fire, the heads have
nothing to predict and the rewards are zero; if the explorer leaves the
cube right after a near start, the start bias buys little. This module
reads the replay chunks on disk (the fields that
:func:`poel_trainer.run.loop._record` writes: ``explore``, ``ee_position``,
``object_positions`` (N, 3), ``initial_heights`` (N,)) and reports, per
object and per kind of episode (random prefill, explorer, achiever):

* how often each episode started with the end effector near the object
  (the proximity label on the reset row: the start bias);
* the fraction of steps taken (reset rows excluded) on which the proximity
  and lifting labels fire, computed with the same functions the reward
  heads are trained with (the run's task's ``labels``, e.g. :mod:`poel_task_tabletop.labels`);
* the same for "any relevant object" (what POEL's reward terms reward);
* the fraction of episodes in which the object moved more than ``MOVED`` in
  the table plane between the episode's first and last row: how often the
  data holds a push at all (a cube the env put back on the table counts);

plus the whole-run focus metrics of the explorer (from ``metrics.jsonl``,
combined across resumes), the purpose heads' positive rate and accuracy in
their last updates, and the final evaluation.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import PoelError

#: Kinds of stored episodes: random actions before training, the explorer, the goal-conditioned achiever.
MODES = ("prefill", "explorer", "achiever")

#: Replay fields read (one .npy file each per episode chunk).
FIELDS = ("explore", "ee_position", "object_positions", "initial_heights")

#: An object "moved" in an episode when its centre ended further than this from its start, in the table plane (m).
MOVED = 0.02

#: Trailing logged updates averaged for the heads' positive rate and accuracy.
HEAD_ROWS = 10


def _chunks(run: Path) -> list[Path]:
    chunks = sorted(p for p in (run / "replay").glob("ep_*") if p.is_dir()) if (run / "replay").is_dir() else []
    if not chunks:
        raise PoelError(f"{run} has no replay on disk (no {run / 'replay'}/ep_*)",
                        "diagnose the live run directory that 'poel run' or 'poel experiment' wrote; "
                        "exports and copies without replay/ cannot be diagnosed")
    return chunks


def _load(chunk: Path) -> dict[str, np.ndarray]:
    try:
        return {k: np.load(chunk / f"{k}.npy", allow_pickle=False) for k in FIELDS}
    except (OSError, ValueError) as exc:
        raise PoelError(f"replay chunk {chunk} cannot be read: {exc}",
                        "diagnose a run directory written by the current 'poel run'") from None


def _empty(n: int) -> dict[str, Any]:
    return {"episodes": 0, "steps": 0, "start_near": np.zeros(n), "proximity": np.zeros(n), "lifting": np.zeros(n),
            "moved": np.zeros(n), "rel_start": 0.0, "rel_proximity": 0.0, "rel_lifting": 0.0, "rel_moved": 0.0}


def _head_stats(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Mean positive rate and accuracy of each purpose head over its last ``HEAD_ROWS`` logged updates."""
    out: dict[str, dict[str, float]] = {}
    for head in ("purpose_proximity", "purpose_lifting"):
        stats = {}
        for stat in ("positive_rate", "accuracy"):
            values = [float(r[f"{head}/{stat}"]) for r in rows if f"{head}/{stat}" in r][-HEAD_ROWS:]
            if values:
                stats[stat] = float(np.mean(values))
        if stats:
            out[head] = stats
    return out


def diagnose(run_dir: str | Path) -> dict[str, Any]:
    """The measurements above for one run directory (which must still hold its replay)."""
    from poel_core.task import DEFAULT_TASK, get_task

    from ..run.metrics import read
    from ..run.rundir import RunDir
    from .results import load_run

    run = Path(run_dir)
    meta = RunDir(run).read()
    chunks = _chunks(run)
    cfg = meta["config"]
    episode_length, prefill = int(cfg["env"]["episode_length"]), int(cfg["run"]["prefill"])
    task = get_task(meta.get("task", DEFAULT_TASK))  # a run recorded without one is the tabletop's
    labels = task.labels
    names = [c.name for c in task.scene.cubes]
    summary = load_run(run)
    relevant = [n for n in summary["relevant"] if n in names]
    rel = [names.index(n) for n in relevant]
    acc = {m: _empty(len(names)) for m in MODES}
    for chunk in chunks:
        data = _load(chunk)
        if data["object_positions"].shape[1] != len(names):
            raise PoelError(f"{chunk} holds {data['object_positions'].shape[1]} objects, the scene {len(names)}",
                            "diagnose runs of the default scene")
        eid = int(chunk.name[3:])
        mode = "prefill" if eid * episode_length < prefill else ("explorer" if data["explore"][0] else "achiever")
        near = labels.proximity(data["ee_position"], data["object_positions"])  # (L + 1, N)
        lift = labels.lifting(data["object_positions"], data["initial_heights"])
        pos = data["object_positions"]  # (L + 1, N, 3)
        moved = np.linalg.norm(pos[-1, :, :2] - pos[0, :, :2], axis=-1) > MOVED  # (N,)
        a = acc[mode]
        a["moved"] += moved
        a["episodes"] += 1
        a["steps"] += len(near) - 1
        a["start_near"] += near[0]
        a["proximity"] += near[1:].sum(0)
        a["lifting"] += lift[1:].sum(0)
        if rel:
            a["rel_start"] += float(near[0, rel].any())
            a["rel_proximity"] += float(near[1:, rel].any(-1).sum())
            a["rel_lifting"] += float(lift[1:, rel].any(-1).sum())
            a["rel_moved"] += float(moved[rel].any())
    modes: dict[str, Any] = {}
    for mode, a in acc.items():
        eps, steps = max(a["episodes"], 1), max(a["steps"], 1)
        modes[mode] = {
            "episodes": a["episodes"], "steps": a["steps"],
            "objects": {n: {"start_near": a["start_near"][i] / eps, "proximity": a["proximity"][i] / steps,
                            "lifting": a["lifting"][i] / steps, "lifting_steps": int(a["lifting"][i]),
                            "moved": a["moved"][i] / eps}
                        for i, n in enumerate(names)},
        }
        if rel:
            modes[mode]["relevant"] = {"start_near": a["rel_start"] / eps, "proximity": a["rel_proximity"] / steps,
                                       "lifting": a["rel_lifting"] / steps, "lifting_steps": int(a["rel_lifting"]),
                                       "moved": a["rel_moved"] / eps}
    rows = read(run / "metrics.jsonl")
    episodes_total = int(max((r.get("episodes", 0) for r in rows), default=0)) or None
    result = {
        "run": str(run), "label": summary["label"], "method": summary["method"], "seed": summary["seed"],
        "relevant": relevant, "objects": names,
        "replay": {"episodes_on_disk": len(chunks), "episodes_total": episodes_total,
                   "steps_on_disk": sum(modes[m]["steps"] for m in MODES)},
        "modes": modes,
        "focus": {n: {k: summary["focus"][f"focus/{n}/{k}"] for k in ("near", "touch", "lifts")
                      if f"focus/{n}/{k}" in summary["focus"]} for n in names},
        "heads": _head_stats(rows),
        "final_eval": {},
    }
    if summary["curve"]:
        step, groups = summary["curve"][-1]
        result["final_eval"] = {"step": step, **groups}
    result["notes"] = notes(result)
    return result


def notes(d: dict[str, Any]) -> list[str]:
    """Plain statements of what the numbers say about the purpose objects (no thresholds tuned to a verdict)."""
    out = []
    explorer = d["modes"]["explorer"]
    for name in d["relevant"]:
        o = explorer["objects"][name]
        if explorer["episodes"]:
            out.append(f"{name}: {o['start_near']:.0%} of explorer episodes started near it; the end effector was "
                       f"near it on {o['proximity']:.1%} of their steps and it was lifted on {o['lifting']:.1%} "
                       f"({o['lifting_steps']} step{'' if o['lifting_steps'] == 1 else 's'})")
        if o["lifting_steps"] == 0 and explorer["episodes"]:
            out.append(f"{name} was never lifted by the explorer: purpose_lifting has no positive explorer steps "
                       "to learn from, so its reward can only come from other episodes")
    achiever = d["modes"]["achiever"]
    if achiever["episodes"] and "relevant" in achiever and achiever["relevant"]["start_near"] > 0:
        out.append(f"{achiever['relevant']['start_near']:.0%} of achiever training episodes started near a relevant "
                   "object; evaluation episodes start from home")
    heads = d["heads"]
    for head, stats in heads.items():
        if "positive_rate" in stats and "accuracy" in stats:
            out.append(f"{head}: {stats['positive_rate']:.1%} positive labels in its last training batches, "
                       f"accuracy {stats['accuracy']:.1%} (predicting all-negative would score "
                       f"{1 - stats['positive_rate']:.1%})")
    if d["replay"]["episodes_total"] and d["replay"]["episodes_on_disk"] < d["replay"]["episodes_total"]:
        out.append(f"only {d['replay']['episodes_on_disk']} of {d['replay']['episodes_total']} episodes are on disk "
                   "(replay capacity): the label fractions cover those")
    return out


def render(d: dict[str, Any]) -> str:
    """The diagnosis as plain-text tables."""
    from poel_core.cli import output

    rep = d["replay"]
    total = f" of {rep['episodes_total']}" if rep["episodes_total"] else ""
    lines = [f"{d['run']}: {d['label']}, seed {d['seed']}; replay on disk: {rep['episodes_on_disk']}{total} episodes, "
             f"{rep['steps_on_disk']} steps", ""]
    lines.append("purpose labels in the replay (start near, moved: fraction of episodes; proximity, lifting: "
                 f"fraction of steps taken, reset rows excluded; moved: more than {MOVED * 100:.0f} cm in the plane)")
    rows = []
    for mode in MODES:
        m = d["modes"][mode]
        if not m["episodes"]:
            continue
        entries = list(m["objects"].items()) + ([("relevant (any)", m["relevant"])] if "relevant" in m else [])
        for name, o in entries:
            rows.append([mode, name, m["episodes"], m["steps"], f"{o['start_near']:.3f}", f"{o['proximity']:.3f}",
                         f"{o['lifting']:.3f}", f"{o.get('moved', float('nan')):.3f}"])
    lines.append(output.table(["episodes", "object", "count", "steps", "start near", "proximity", "lifting", "moved"],
                              rows))
    if any(d["focus"].values()):
        lines += ["", "explorer focus over the whole run (metrics.jsonl: near = within 15 cm, touch = within 6 cm, "
                  "lifts = lifts started)"]
        lines.append(output.table(["object", "near", "touch", "lifts"],
                                  [[n, f"{f.get('near', float('nan')):.3f}", f"{f.get('touch', float('nan')):.3f}",
                                    f"{f.get('lifts', float('nan')):.0f}"] for n, f in d["focus"].items()]))
    if d["heads"]:
        lines += ["", f"purpose heads (mean of their last {HEAD_ROWS} logged updates)"]
        lines.append(output.table(["head", "positive rate", "accuracy"],
                                  [[h, f"{s.get('positive_rate', float('nan')):.4f}",
                                    f"{s.get('accuracy', float('nan')):.4f}"] for h, s in d["heads"].items()]))
    if d["final_eval"]:
        ev = d["final_eval"]
        lines += ["", f"final evaluation (env step {ev['step']}): "
                  + ", ".join(f"{k} {v:.2f}" for k, v in ev.items() if k != "step")]
    if d["notes"]:
        lines += [""] + [f"- {n}" for n in d["notes"]]
    return "\n".join(lines)
