"""Does the achiever believe it reaches a goal? Its imagined episode beside the real one.

For each reaching, pushing and pick-and-place goal, from the home start the
evaluation uses, the achiever acts twice with its deterministic (mean) actions
for one episode:

* **real**: in the environment, as ``poel eval`` does, filtering its
  observations into the world model's posterior as it goes;
* **imagined**: open loop in the world model from the first posterior state,
  the same policy choosing each action from the imagined state.

Both are scored by the goal's own distance (end effector to cube, cube to
target, cube to box, :meth:`Goal.distance`), the imagined one on the decoded
state. Reading them together places a failure: an imagined push that gets
the cube to its target while the real cube stays put is a world model the
achiever exploits (contact it predicts wrongly); an imagined push that does
not get there either is an achiever that has not learnt to push even in its
own model (its reward or its training). ``tracked_final_m`` is the same
distance on the posterior's decoding at the real episode's end: whether the
model sees what really happened. The ``scripted_*`` numbers feed the task's
scripted controller's actions, which achieve the goal, to the model open
loop: whether the model can imagine the success at all.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .probe import EE, _cube_position

#: The goal categories whose success depends on a cube; posture goals move none.
CATEGORIES = ("reaching", "pushing", "pick_place")


def decoded_distance(goal: Any, decoded: np.ndarray, names: Sequence[str], scene: Any) -> float:
    """:meth:`Goal.distance` for a decoded state vector (D,) instead of a ground-truth state."""
    cube = decoded[_cube_position(list(names).index(goal.object))]
    if goal.category == "reaching":
        return float(np.linalg.norm(decoded[EE] - cube))
    if goal.category == "pushing":
        return float(np.linalg.norm(cube[:2] - np.asarray(goal.target_xy)))
    if goal.category == "pick_place":
        return float(np.linalg.norm(cube[:2] - np.asarray(scene.box(goal.box).position)[:2]))
    raise ValueError(f"no decoded distance for category {goal.category!r}")


def goal_episode(agent: Any, env: Any, goal: Any, goal_obs: Mapping[str, np.ndarray],
                 seed: int = 0) -> dict[str, float]:
    """One goal's real and imagined episode from home (see the module docstring)."""
    import torch

    from poel_core.state import SimState

    from .rssm import RSSM

    names = list(agent.spec.object_names)
    k = names.index(goal.object)
    rssm, wm = agent.wm.rssm, agent.wm
    obs, info = env.reset(seed=seed)
    start_state = SimState.from_dict(info["state"])
    state = None
    real_hand = [np.linalg.norm(start_state.ee_position - start_state.position(goal.object))]
    with torch.no_grad():
        for t in range(env.episode_length):
            action, state = agent.act(obs, state, mode="eval", goal=goal_obs)
            if t == 0:
                first, _, goal_vec = state  # the posterior after the first observation, before any action
                first = {key: v.clone() for key, v in first.items()}
            obs, _, _, _, info = env.step(action)
            now = SimState.from_dict(info["state"])
            real_hand.append(np.linalg.norm(now.ee_position - now.position(goal.object)))
        end_state = now
        _, (latent, _, _) = agent.act(obs, state, mode="eval", goal=goal_obs)  # the last observation filtered in
        tracked = wm.to_state(wm.decoder(RSSM.feat(latent)))[0].numpy()  # (D,)
        imag = first
        decoded = [wm.to_state(wm.decoder(RSSM.feat(imag)))[0].numpy()]
        for _ in range(env.episode_length):
            act = agent.achiever.policy(RSSM.feat(imag), goal_vec, sample=False)
            imag = rssm.img_step(imag, act, sample=False)
            decoded.append(wm.to_state(wm.decoder(RSSM.feat(imag)))[0].numpy())
    scene = env.scene
    imagined = [decoded_distance(goal, d, names, scene) for d in decoded]
    cube = _cube_position(k)
    imagined_hand = [np.linalg.norm(d[EE] - d[cube]) for d in decoded]
    real_move = np.linalg.norm(end_state.position(goal.object)[:2] - start_state.position(goal.object)[:2])
    return {"real_start_m": goal.distance(start_state, scene), "real_final_m": goal.distance(end_state, scene),
            "success": float(goal.success(end_state, scene)),
            "imagined_start_m": imagined[0], "imagined_final_m": imagined[-1], "imagined_min_m": min(imagined),
            "tracked_final_m": decoded_distance(goal, tracked, names, scene),
            "real_cube_moved_m": float(real_move),
            # the hand's closest approach to the goal's cube: does the arm go to the cube at all?
            "real_closest_hand_m": float(min(real_hand)), "imagined_closest_hand_m": float(min(imagined_hand)),
            "imagined_cube_moved_m": float(np.linalg.norm(decoded[-1][cube][:2] - decoded[0][cube][:2]))}


def scripted_episode(agent: Any, env: Any, goal: Any) -> dict[str, float]:
    """The task's scripted controller's episode for ``goal``, real and replayed open loop in the model.

    The actions that do achieve the goal, fed to the world model from the
    first posterior state: whether the model could imagine the success at
    all, given the right actions (the arm's own open-loop drift included,
    ``scripted_imagined_ee_error_m``).
    """
    import torch
    from poel_task_tabletop.scripted import ScriptedController, plan_for

    from poel_core.state import SimState

    from .rssm import RSSM

    names, wm = list(agent.spec.object_names), agent.wm
    obs, info = env.reset(seed=0)
    state = SimState.from_dict(info["state"])
    controller = ScriptedController(env, plan_for(goal, state, env))
    controller.start(state)
    actions, hand = [], [state.ee_position]
    for _ in range(env.episode_length):
        actions.append(np.asarray(controller.act(state), dtype=np.float32))
        _, _, _, _, info = env.step(actions[-1])
        state = SimState.from_dict(info["state"])
        hand.append(state.ee_position)
    with torch.no_grad():
        embed = wm.embed({k: v.unsqueeze(0) for k, v in agent._obs(obs).items()})
        prev = torch.zeros(1, agent.spec.action_dim)
        imag, _ = wm.rssm.obs_step(wm.rssm.initial(1, "cpu"), prev, embed, sample=False)
        horizon, at_horizon = agent.achiever.horizon, None
        for t, a in enumerate(actions, 1):
            imag = wm.rssm.img_step(imag, torch.as_tensor(a)[None], sample=False)
            if t == horizon:
                at_horizon = wm.to_state(wm.decoder(RSSM.feat(imag)))[0].numpy()[EE]
        decoded = wm.to_state(wm.decoder(RSSM.feat(imag)))[0].numpy()  # (D,)
    out = {"scripted_real_final_m": goal.distance(state, env.scene),
           "scripted_imagined_final_m": decoded_distance(goal, decoded, names, env.scene),
           "scripted_imagined_ee_error_m": float(np.linalg.norm(decoded[EE] - state.ee_position))}
    if at_horizon is not None:  # the hand after the imagination horizon the achiever trains on
        out["scripted_imagined_ee_error_horizon_m"] = float(np.linalg.norm(at_horizon - hand[horizon]))
    return out


def goal_imagination(agent: Any, env: Any, task: str | None) -> dict[str, dict[str, float]]:
    """Per category and cube (``pushing/blue_cube``): the mean over its goals of each number of
    :func:`goal_episode`, and ``goals``."""
    from poel_trainer.run.evaluate import goal_observation

    from poel_core.task import DEFAULT_TASK, get_task

    rows: dict[str, list[dict[str, float]]] = {}
    for goal in get_task(task or DEFAULT_TASK).goals(env.scene):
        if goal.category in CATEGORIES and goal.object in agent.spec.object_names:
            row = goal_episode(agent, env, goal, goal_observation(env, goal)) | scripted_episode(agent, env, goal)
            rows.setdefault(f"{goal.category}/{goal.object}", []).append(row)
    return {c: {key: float(np.mean([r[key] for r in rs])) for key in rs[0]} | {"goals": len(rs)}
            for c, rs in rows.items()}
