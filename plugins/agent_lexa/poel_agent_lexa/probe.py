"""``poel probe RUN``: what a trained LEXA/POEL agent does inside its world model, measured.

``poel diagnose`` reads what happened in the environment (replay labels,
focus). This command loads the run's latest checkpoint and asks the agent
itself, on windows sampled from the run's own replay:

* **heads**: each learned object head (``purpose_proximity``,
  ``purpose_lifting``) against the true labels of the same steps, per object:
  positive rate, accuracy, the always-"no" baseline, ROC AUC, and precision
  and recall at the 0.5 threshold the binary reward uses. Accuracy alone
  misleads here: with positives weighted up in the loss a head that ranks
  states almost perfectly can still score below the always-"no" baseline.
* **imagination**: the explorer's own rollouts (``horizon`` steps from the
  windows' posterior states, as in training), decoded back to state: the
  fraction of imagined states near each relevant object at several horizon
  steps, how often the proximity head fires there, and, for starts within
  30 cm, the median distance at the first and last step. It tells whether
  the explorer heads for the purpose object in its own imagination.
* **disagreement**: the ensemble reward over those imagined states, near the
  relevant objects and away from them, and its spread. The reward terms are
  summed with equal weights, so a spread of disagreement wider than the
  binary rewards' 1 can outweigh them.
* **values**: the explorer's and the achiever's value over their imagined
  states: its mean, how much it varies over the start states, and its slope
  along the features at the rollout's last state (what the actor's gradient
  gets from the bootstrap), beside the slope of one imagined reward (the
  achiever's, for scale). A value that does not vary over states gives the
  actor nothing but the horizon's rewards; one whose slope is many times the
  rewards' decides the actor's gradient alone (docs/results.md measures both
  around the collapse every run shows at 40,000-60,000 steps).
* **cube_motion**: on replayed windows in which a cube moved, whether the
  world model predicts the move open-loop from the recorded actions
  (:mod:`poel_agent_lexa.cube_motion`); without that, no achiever can learn
  to push in imagination.
* **goal_imagination**: each reaching, pushing and pick-and-place goal's
  episode from home, real and imagined open loop by the achiever, scored by
  the goal's distance (:mod:`poel_agent_lexa.goal_imagination`): whether the
  achiever fails in its own model too, or only in the world.
* **goal_reward_parts**: for each goal category, the share of the
  achiever's observation-reward distance (decoder targets, from the home
  start to the goal's observation) that is the objects' and not the arm's,
  and the reward left when the arm matches the goal exactly. When the
  objects are a small share, an achiever that matches the arm has earned
  most of its reward without touching the cube.

``--checkpoint`` probes an earlier checkpoint of the run (``run.keep_every``
keeps them) instead of the latest.

Only ``state``-mode runs are probed (the decoder must give back positions).
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

#: Horizon steps reported for the imagined rollouts.
STEPS = (0, 5, 10, 15)
#: Starts "close" to an object for the approach statistic (metres).
CLOSE = 0.30
#: proprio = 4 free joints, gripper, end-effector position (3); then per cube position (3) + quaternion (4).
#: world_model.PROPRIO and OBJECT_WIDTH, written out so the CLI loads this module without torch.
EE, CUBE_BASE, CUBE_WIDTH = slice(5, 8), 8, 7


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", help="a run directory with its checkpoints and replay (state observations)")
    p.add_argument("--windows", type=int, default=256, help="replay windows sampled (default: 256)")
    p.add_argument("--recent", type=int, default=600, help="latest stored episodes to sample from (default: 600)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint", default=None, metavar="DIR",
                   help="a checkpoint directory of the run, e.g. RUN/checkpoints/ckpt_0000050000 (default: the latest)")
    p.add_argument("--json", action="store_true")


def _auc(y: np.ndarray, p: np.ndarray) -> float:
    """ROC AUC by ranks (ties broken by order; fine for continuous head outputs)."""
    pos = int(y.sum())
    neg = len(y) - pos
    if pos == 0 or neg == 0:
        return float("nan")
    ranks = np.empty(len(p))
    ranks[np.argsort(p, kind="stable")] = np.arange(1, len(p) + 1)
    return float((ranks[y].sum() - pos * (pos + 1) / 2) / (pos * neg))


def head_quality(y: np.ndarray, p: np.ndarray) -> dict[str, float]:
    """Labels y (M,) bool against head probabilities p (M,)."""
    fire = p > 0.5
    tp, fp, fn = int((fire & y).sum()), int((fire & ~y).sum()), int((~fire & y).sum())
    pos = float(y.mean())
    return {"positive_rate": pos, "accuracy": float((fire == y).mean()), "always_no_accuracy": 1.0 - pos,
            "auc": _auc(y, p), "precision": tp / (tp + fp) if tp + fp else float("nan"),
            "recall": tp / (tp + fn) if tp + fn else float("nan"), "fires": float(fire.mean())}


def _episodes(run: Path, recent: int) -> list[dict[str, np.ndarray]]:
    from poel_core.errors import PoelError

    chunks = sorted(p for p in (run / "replay").glob("ep_*") if p.is_dir())[-recent:]
    if not chunks:
        raise PoelError(f"{run} has no replay on disk", "probe a live run directory written by 'poel run'")
    return [{f.stem: np.load(f, allow_pickle=False) for f in c.glob("*.npy")} for c in chunks]


def _windows(eps: list[dict[str, np.ndarray]], n: int, length: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """n windows (n, T, ...) of every field, uniformly over stored episodes and offsets."""
    eps = [e for e in eps if len(e["is_first"]) >= length]
    picks = [(eps[i], int(rng.integers(0, len(eps[i]["is_first"]) - length + 1))) for i in rng.integers(0, len(eps), n)]
    return {k: np.stack([e[k][o:o + length] for e, o in picks]) for k in eps[0]}


def probe(run_dir: str | Path, windows: int = 256, recent: int = 600, seed: int = 0,
          checkpoint_dir: str | Path | None = None) -> dict[str, Any]:
    import torch
    from poel_task_tabletop import labels
    from poel_trainer.run import checkpoint
    from poel_trainer.run.loop import make_agent, make_env
    from poel_trainer.run.rundir import RunDir

    from poel_core.agent import EnvSpec
    from poel_core.errors import ConfigError
    from poel_core.reward import RewardContext

    from .cube_motion import cube_motion, tensors
    from .goal_imagination import goal_imagination
    from .recon_parts import recon_parts
    from .rssm import RSSM

    run = Path(run_dir)
    meta = RunDir(run).read()
    cfg = meta["config"]
    if cfg["env"]["obs_mode"] != "state":
        raise ConfigError(f"{run} observes {cfg['env']['obs_mode']}", "probe a run with env.obs_mode=state")
    if checkpoint_dir is None:
        path, step, state = checkpoint.require_latest(run)
    else:
        path = Path(checkpoint_dir)
        if not (path / "state.json").is_file():
            raise ConfigError(f"{path} is not a checkpoint directory",
                              f"pick one of {run / 'checkpoints'}/ckpt_* (run.keep_every keeps earlier ones)")
        step, state = checkpoint.load(path)
    env = make_env(meta["sim"], cfg)
    try:
        spec = EnvSpec.from_env(env)
        agent = make_agent(meta["agent"], spec, cfg, "cpu", int(meta["seed"]))
        agent.load_state_dict(state["agent"])
        parts = goal_reward_parts(agent, env, meta.get("task"))
        torch.manual_seed(seed)  # the real episodes' posterior is a sample
        imagined_goals = goal_imagination(agent, env, meta.get("task"))  # before the seed below: later draws unchanged
    finally:
        env.close()
    names = list(spec.object_names)
    method = cfg.get("method", {})
    relevant = [n for n in method.get("relevant", []) if n in names] or names
    ctx = RewardContext(object_names=tuple(names), relevant=tuple(relevant))
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)  # the posterior and imagined states are samples: the same seed, the same numbers
    eps = _episodes(run, recent)
    length = int(cfg["replay"]["length"])

    labels_seen: dict[str, list[np.ndarray]] = {}
    probs: dict[str, list[np.ndarray]] = {}
    dist_l, dis_l, fire_l, val_l = [], [], [], []
    for _ in range(max(windows // 32, 1)):
        data = _windows(eps, 32, length, rng)
        batch = tensors(data)
        with torch.no_grad():
            _, post, _, _ = agent.wm.loss(batch)
            feat = RSSM.feat(post)  # (B, T, F)
            truth = {"purpose_proximity": labels.proximity(data["ee_position"], data["object_positions"]),
                     "purpose_lifting": labels.lifting(data["object_positions"], data["initial_heights"])}
            for name, head in agent.terms.items():
                if name in truth:
                    probs.setdefault(name, []).append(torch.sigmoid(head.forward(feat)).reshape(-1, len(names)).numpy())
                    labels_seen.setdefault(name, []).append(truth[name].reshape(-1, len(names)))
            start = {k: v.reshape(-1, v.shape[-1]) for k, v in post.items()}
            traj = agent.explorer.imagine(agent.wm.rssm, start, None)
            dec = agent.wm.to_state(agent.wm.decoder(traj["feat"])).numpy()  # (H + 1, N, 29)
            ee = dec[..., EE]
            cubes = np.stack([dec[..., CUBE_BASE + CUBE_WIDTH * i: CUBE_BASE + CUBE_WIDTH * i + 3]
                              for i in range(len(names))], -2)  # (H + 1, N, K, 3)
            dist_l.append(np.linalg.norm(cubes - ee[..., None, :], axis=-1))  # (H + 1, N, K)
            if "disagreement" in agent.terms:
                imagined = {"features": traj["feat"][1:], "action": traj["action"]}
                dis_l.append(agent.terms["disagreement"](imagined, ctx).numpy())  # (H, N)
            if "purpose_proximity" in agent.terms:
                fire_l.append(torch.sigmoid(agent.terms["purpose_proximity"].forward(traj["feat"])).numpy() > 0.5)
        val_l.append(value_stats(agent, start, traj, batch))

    shown = Path(os.path.relpath(run.resolve())) if run.resolve().is_relative_to(Path.cwd()) else run
    out: dict[str, Any] = {"run": str(shown), "checkpoint": path.name, "step": step, "method": method.get("name", ""),
                           "relevant": relevant, "windows": windows, "heads": {}, "imagination": {}}
    for name in probs:
        y, p = np.concatenate(labels_seen[name]), np.concatenate(probs[name])
        out["heads"][name] = {n: head_quality(y[:, j], p[:, j]) for j, n in enumerate(names)}
    dist = np.concatenate(dist_l, 1)  # (H + 1, N, K)
    fire = np.concatenate(fire_l, 1) if fire_l else None
    horizon = dist.shape[0] - 1
    for n in relevant:
        j = names.index(n)
        d = dist[..., j]
        close = d[0] < CLOSE
        row: dict[str, Any] = {f"near_t{t}": float((d[t] <= 0.15).mean()) for t in STEPS if t <= horizon}
        if fire is not None:
            row |= {f"head_fires_t{t}": float(fire[t, :, j].mean()) for t in STEPS if t <= horizon}
            row["fires_where_decoded_far"] = float((fire[..., j] & (d > 0.15)).sum() / max(fire[..., j].sum(), 1))
        row["close_starts"] = int(close.sum())
        row["close_starts_median_m"] = [float(np.median(d[0][close])), float(np.median(d[horizon][close]))] \
            if close.any() else []
        out["imagination"][n] = row
    if dis_l:
        r = np.concatenate(dis_l, 1)  # (H, N)
        near = (dist[1:][..., [names.index(n) for n in relevant]] <= 0.15).any(-1)  # (H, N)
        out["disagreement"] = {"p10": float(np.percentile(r, 10)), "p50": float(np.percentile(r, 50)),
                               "p90": float(np.percentile(r, 90)), "std": float(r.std()),
                               "near_relevant_mean": float(r[near].mean()) if near.any() else float("nan"),
                               "elsewhere_mean": float(r[~near].mean())}
    out["cube_motion"] = cube_motion(agent, eps, length, _cube_position, EE)
    out["goal_reward_parts"] = parts
    out["goal_imagination"] = imagined_goals
    out["values"] = {name: {k: float(np.mean([v[name][k] for v in val_l])) for k in val_l[0][name]}
                     for name in val_l[0]}
    # last, so the numbers above keep their random draws
    out["recon_parts"] = recon_parts(agent.wm, tensors(_windows(eps, windows, length, rng)))
    return out


def goal_reward_parts(agent: Any, env: Any, task: str | None) -> dict[str, dict[str, float]]:
    """Per goal category: the objects' share of the squared start-to-goal distance, and the reward they leave.

    Uses the real observations (home start, goal state) in the decoder's target space, so it is the
    reward's make-up, not the model's accuracy.
    """
    import torch
    from poel_trainer.run.evaluate import goal_observation

    from poel_core.task import DEFAULT_TASK, get_task

    def target(obs: Mapping[str, np.ndarray]) -> np.ndarray:
        return agent.wm.target({k: torch.as_tensor(np.asarray(obs[k])).float() for k in agent.obs_keys}).numpy()

    start, _ = env.reset(seed=0)
    home = target(start)  # (D,)
    by_cat: dict[str, list[tuple[float, float]]] = {}
    for goal in get_task(task or DEFAULT_TASK).goals(env.scene):
        diff = home - target(goal_observation(env, goal))
        if agent.goal_weight is not None:
            diff = diff * agent.goal_weight.cpu().numpy()  # the reward's make-up under agent.achiever.object_weight
        total, objects = float((diff ** 2).sum()), float((diff[CUBE_BASE:] ** 2).sum())  # the arm is [:CUBE_BASE]
        left = -np.sqrt(objects) / np.sqrt(diff.size)  # the observation reward once the arm matches exactly
        by_cat.setdefault(goal.category, []).append((objects / total if total else 0.0, left))
    return {c: {"objects_share": float(np.mean([v[0] for v in vals])), "reward_left_by_objects":
                float(np.mean([v[1] for v in vals])), "goals": len(vals)} for c, vals in by_cat.items()}


def _cube_position(k: int) -> slice:
    """Cube ``k``'s position (3,) in the decoded state vector."""
    return slice(CUBE_BASE + CUBE_WIDTH * k, CUBE_BASE + CUBE_WIDTH * k + 3)


def value_stats(agent: Any, start: Mapping[str, Any], traj: Mapping[str, Any],
                batch: Mapping[str, Any]) -> dict[str, dict[str, float]]:
    """The explorer's and the achiever's value over imagined states (see the module docstring).

    ``start`` (N, ...) posterior states, ``traj`` the explorer's rollout from
    them; the achiever rolls out from the same starts towards goals taken from
    other states of the batch, as in training.
    """
    import torch

    from .achiever import observation_reward

    n = start["deter"].shape[0]
    perm = torch.randperm(n, generator=torch.Generator().manual_seed(0))
    embed = agent.wm.embed({k: batch[k] for k in agent.obs_keys}).reshape(n, -1)
    goal = embed[perm].detach()  # (N, E)
    target = agent.wm.target(batch).reshape(n, -1)[perm]  # (N, D): the goals' decoder targets
    with torch.no_grad():
        ach = agent.achiever.imagine(agent.wm.rssm, start, goal)
    out = {}
    for name, ac, feats, g in (("explorer", agent.explorer, traj["feat"], None), ("achiever", agent.achiever,
                                                                               ach["feat"], goal)):
        with torch.no_grad():
            value = ac.value(ac._inp(feats, g)).squeeze(-1)  # (H + 1, N)
        last = feats[-1].detach().clone().requires_grad_(True)
        (slope,) = torch.autograd.grad(ac.value(ac._inp(last, g)).sum(), last)  # (N, F)
        out[name] = {"mean": float(value.mean()), "std_over_starts": float(value[0].std()),
                     "slope": float(slope.norm(dim=-1).mean())}
    feat = ach["feat"][1:].detach().clone().requires_grad_(True)
    (slope,) = torch.autograd.grad(observation_reward(agent.wm.decoder(feat), target,
                                                       agent.goal_weight).sum(), feat)
    out["achiever"]["reward_slope"] = float(slope.norm(dim=-1).mean())  # of one step's observation reward
    return out


def _table(res: dict[str, Any]) -> str:
    relevant = ", ".join(res["relevant"])
    lines = [f"{res['run']} ({res['checkpoint']}, method {res['method'] or '?'}, relevant {relevant})"]
    for head, per in res["heads"].items():
        lines.append(f"  {head}: object  positive  accuracy  always-no  AUC    precision  recall")
        for n, q in per.items():
            lines.append(f"    {n:12s} {q['positive_rate']:8.4f}  {q['accuracy']:8.4f}  {q['always_no_accuracy']:9.4f}"
                         f"  {q['auc']:5.3f}  {q['precision']:9.3f}  {q['recall']:6.3f}")
    for n, row in res["imagination"].items():
        near = ", ".join(f"t{t} {row[f'near_t{t}']:.4f}" for t in STEPS if f"near_t{t}" in row)
        lines.append(f"  imagined near {n}: {near}; close starts {row['close_starts']}, median distance "
                     + " -> ".join(f"{x:.2f} m" for x in row["close_starts_median_m"]))
    if "disagreement" in res:
        d = res["disagreement"]
        lines.append(f"  disagreement reward: p10 {d['p10']:.2f}, p50 {d['p50']:.2f}, p90 {d['p90']:.2f}; "
                     f"near relevant {d['near_relevant_mean']:.2f}, elsewhere {d['elsewhere_mean']:.2f}")
    m = res.get("cube_motion", {})
    if m.get("windows"):
        lines.append(f"  cube motion ({m['windows']} windows of {m['window_steps']} steps in which a cube moved a "
                     f"median {m['moved_m']:.3f} m): open-loop error {m['open_loop_error_m']:.3f} m, posterior "
                     f"{m['posterior_error_m']:.3f} m, fraction of the move predicted {m['fraction_of_move']:.2f}; "
                     f"end effector open-loop error {m['ee_open_loop_error_m']:.3f} m; a still cube's posterior "
                     f"error {m['still_posterior_error_m']:.3f} m")
    elif m:
        lines.append("  cube motion: no replayed window in which a cube moved")
    for cat, v in res.get("goal_reward_parts", {}).items():
        lines.append(f"  achiever reward from home, {cat}: objects {v['objects_share']:.0%} of the squared distance; "
                     f"reward left with the arm matched {v['reward_left_by_objects']:.2f}")
    for key, v in res.get("goal_imagination", {}).items():
        lines.append(f"  achiever from home, {key} ({v['goals']} goals): goal distance real {v['real_start_m']:.3f} -> "
                     f"{v['real_final_m']:.3f} m (success {v['success']:.2f}), imagined {v['imagined_start_m']:.3f} -> "
                     f"{v['imagined_final_m']:.3f} m, posterior at the end {v['tracked_final_m']:.3f} m; cube moved "
                     f"{v['real_cube_moved_m']:.3f} m real, {v['imagined_cube_moved_m']:.3f} m imagined; hand at "
                     f"its closest {v['real_closest_hand_m']:.3f} m real, "
                     f"{v['imagined_closest_hand_m']:.3f} m imagined; scripted actions: real "
                     f"{v['scripted_real_final_m']:.3f} m, "
                     f"imagined {v['scripted_imagined_final_m']:.3f} m "
                     f"(hand {v['scripted_imagined_ee_error_m']:.3f} m off at the end, "
                     f"{v.get('scripted_imagined_ee_error_horizon_m', float('nan')):.3f} m after the horizon)")
    for name, v in res.get("values", {}).items():
        extra = f", one step's reward slope {v['reward_slope']:.3f}" if "reward_slope" in v else ""
        lines.append(f"  {name} value: mean {v['mean']:.1f}, std over starts {v['std_over_starts']:.2f}, "
                     f"slope at the horizon {v['slope']:.3f}{extra}")
    if "recon_parts" in res:
        r = res["recon_parts"]
        lines.append("  reconstruction loss by part: " + ", ".join(
            f"{g.replace('_', ' ')} {r[f'{g}_nats']:.2f} nats (median error {r[f'{g}_error']:.3f})"
            for g in ("arm", "cube_position", "cube_orientation")))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    res = probe(args.run, args.windows, args.recent, args.seed, args.checkpoint)
    print(json.dumps(res, indent=2) if args.json else _table(res))
    return 0
