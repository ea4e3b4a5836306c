"""Does the world model see a cube move when the arm pushes it? The probe's ``cube_motion`` section.

Pushing and pick-and-place can only be learned in imagination if the world
model predicts that a cube moves when the arm drives into it: the achiever's
actor gets its gradient through the model's imagined states. On replayed
windows in which a cube really moved (more than ``MIN_MOVE`` in the table
plane between the window's first and last step), this compares three
answers for where the cube is at the last step:

* **static**: the cube where it was at the first step (a model that never
  moves cubes); its error is the true displacement;
* **posterior**: the model's decoding of its filtered state, which has seen
  every observation of the window (does the model represent the new place?);
* **open loop**: the model's decoding after imagining the window from its
  first state with the recorded actions only (does it predict the push?).

``fraction_of_move`` is the open-loop displacement projected on the true
one, divided by its length (1: the whole push predicted, 0: the cube kept
still). Over a whole window the imagined arm drifts (tens of centimetres),
so it may miss the cube in imagination and a model that knows contact would
still keep the cube still; the ``short_*`` numbers take that away: the
open loop starts from the posterior one step before the cube's first move
(``ONSET``) and imagines ``SHORT`` steps, so the arm is where it really was
when contact began. The end effector's open-loop error over the same windows is given
beside it, with how far the end effector really moved, for scale, and the control: the posterior's error for cubes in
windows where none moved. A window can also hold a cube that fell or was put
back on the table (the env resets cubes that leave it); those are moves too,
and the model should see them in its posterior.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: A cube "moved" in a window when its centre went further than this in the table plane (m).
MIN_MOVE = 0.02
#: A cube is "still" in a window when it moved at most this far (m): the control windows.
STILL = 0.005
#: At most this many moving windows are probed (the first found in the most recent episodes).
LIMIT = 256
#: A cube starts moving at the first step on which it goes further than this in the table plane (m).
ONSET = 0.005
#: Steps imagined from just before a cube's first move (the ``short_*`` numbers).
SHORT = 4


def moving_windows(eps: Sequence[dict[str, np.ndarray]], length: int, min_move: float = MIN_MOVE,
                   limit: int = LIMIT, still: bool = False) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Windows (n, T, ...) in which a cube moved, and that cube's index (n,); empty when none did.

    ``still``: instead, windows in which no cube moved more than ``STILL`` (the control), with the
    index of a cube chosen in turn.
    """
    picks: list[tuple[dict[str, np.ndarray], int, int]] = []
    for ep in reversed(eps):  # the most recent episodes first: the model was trained on their like
        pos = ep["object_positions"]  # (T_ep, K, 3)
        for o in range(0, len(pos) - length + 1, length):  # non-overlapping, so no push is counted twice
            if ep["is_first"][o + 1:o + length].any():
                continue
            move = np.linalg.norm(pos[o + length - 1, :, :2] - pos[o, :, :2], axis=-1)  # (K,)
            if still and move.max() <= STILL:
                picks.append((ep, o, len(picks) % len(move)))
            elif not still and move.max() > min_move:
                picks.append((ep, o, int(move.argmax())))
        if len(picks) >= limit:
            break
    picks = picks[:limit]
    if not picks:
        return {}, np.zeros(0, dtype=int)
    data = {k: np.stack([e[k][o:o + length] for e, o, _ in picks]) for k in eps[0]}
    return data, np.array([k for _, _, k in picks])


def cube_motion(agent: Any, eps: Sequence[dict[str, np.ndarray]], length: int, cube_slice: Any,
                ee_slice: slice) -> dict[str, Any]:
    """The section's numbers (medians over the moving windows); ``{"windows": 0}`` when no cube moved.

    ``cube_slice(k)``: the slice of cube ``k``'s position in the decoded state vector.
    """
    import torch

    from .rssm import RSSM

    data, which = moving_windows(eps, length)
    if not len(which):
        return {"windows": 0}
    still, still_which = moving_windows(eps, length, still=True)
    with torch.no_grad():
        batch = tensors(data)
        post, posterior = _posterior(agent, batch)
        state = {k: v[:, 0] for k, v in post.items()}
        for t in range(1, length):  # action[:, t] led to observation t
            state = agent.wm.rssm.img_step(state, batch["action"][:, t], sample=False)
        open_loop = agent.wm.to_state(agent.wm.decoder(RSSM.feat(state))).numpy()  # (n, 29)
    rows = np.arange(len(which))
    true = data["object_positions"][rows, :, which]  # (n, T, 3): the moving cube's true positions
    first, last = true[:, 0, :2], true[:, -1, :2]
    post_xy, open_xy = _xy(posterior, which, cube_slice), _xy(open_loop, which, cube_slice)
    moved = last - first  # (n, 2)
    fraction = ((open_xy - first) * moved).sum(-1) / (moved ** 2).sum(-1)
    ee_true = data["ee_position"][:, -1]
    med = lambda x: float(np.median(x))  # noqa: E731
    return {"windows": int(len(which)), "window_steps": int(length), "min_move_m": MIN_MOVE,
            "moved_m": med(np.linalg.norm(moved, axis=-1)),  # also the static answer's error
            "posterior_error_m": med(np.linalg.norm(post_xy - last, axis=-1)),
            "open_loop_error_m": med(np.linalg.norm(open_xy - last, axis=-1)),
            "fraction_of_move": med(fraction),
            "ee_open_loop_error_m": med(np.linalg.norm(open_loop[:, ee_slice] - ee_true, axis=-1)),
            "ee_moved_m": med(np.linalg.norm(ee_true - data["ee_position"][:, 0], axis=-1)),  # its error's scale
            "still_posterior_error_m": _still_error(agent, still, still_which, cube_slice)} | \
        _short_open_loop(agent, batch, post, data, which, cube_slice, ee_slice) | \
        _short_free_arm(agent, still, ee_slice)


def _short_open_loop(agent: Any, batch: dict[str, Any], post: dict[str, Any], data: dict[str, np.ndarray],
                     which: np.ndarray, cube_slice: Any, ee_slice: slice) -> dict[str, Any]:
    """``SHORT`` imagined steps from the posterior one step before each moving cube's first move.

    The arm starts where it really was, so a model that has learnt contact should move the cube.
    """
    import torch

    from .rssm import RSSM

    rows = np.arange(len(which))
    true = data["object_positions"][rows, :, which]  # (n, T, 3)
    step = np.linalg.norm(np.diff(true[:, :, :2], axis=1), axis=-1)  # (n, T - 1): obs t -> t + 1
    onset = np.where((step > ONSET).any(1), (step > ONSET).argmax(1), -1)  # the last still observation
    start = onset - 1  # windows whose cube moves from their first step show no approach: left out
    keep = (start >= 0) & (start + SHORT <= true.shape[1] - 1)
    if not keep.any():
        return {"short_windows": 0}
    rows, start, which = rows[keep], start[keep], which[keep]
    with torch.no_grad():
        r, s0 = torch.as_tensor(rows), torch.as_tensor(start)
        state = {k: v[r, s0] for k, v in post.items()}
        for t in range(1, SHORT + 1):  # action[:, t] led to observation t
            state = agent.wm.rssm.img_step(state, batch["action"][r, s0 + t], sample=False)
        decoded = agent.wm.to_state(agent.wm.decoder(RSSM.feat(state))).numpy()  # (m, D)
    first, last = true[rows, start, :2], true[rows, start + SHORT, :2]
    moved = last - first
    pred = _xy(decoded, which, cube_slice)
    fraction = ((pred - first) * moved).sum(-1) / np.maximum((moved ** 2).sum(-1), 1e-12)
    ee = data["ee_position"]
    med = lambda x: float(np.median(x))  # noqa: E731
    return {"short_windows": int(len(rows)), "short_steps": SHORT, "short_onset_m": ONSET,
            "short_moved_m": med(np.linalg.norm(moved, axis=-1)),
            "short_open_loop_error_m": med(np.linalg.norm(pred - last, axis=-1)),
            "short_fraction_of_move": med(fraction),
            "short_ee_open_loop_error_m": med(np.linalg.norm(decoded[:, ee_slice] - ee[rows, start + SHORT], axis=-1)),
            "short_ee_moved_m": med(np.linalg.norm(ee[rows, start + SHORT] - ee[rows, start], axis=-1))}


def _short_free_arm(agent: Any, data: dict[str, np.ndarray], ee_slice: slice) -> dict[str, Any]:
    """The control of the short open loop: the arm's ``SHORT``-step error where no cube moved.

    If the arm alone is predicted well over a few steps but not at contact, the model misses
    how an object stops or deflects the arm, not the arm's own dynamics.
    """
    import torch

    from .rssm import RSSM

    if not data or data["action"].shape[1] <= SHORT:
        return {}
    s0 = (data["action"].shape[1] - SHORT) // 2  # the middle of the window: the posterior has settled
    with torch.no_grad():
        batch = tensors(data)
        _, post, _, _ = agent.wm.loss(batch)
        state = {k: v[:, s0] for k, v in post.items()}
        for t in range(1, SHORT + 1):
            state = agent.wm.rssm.img_step(state, batch["action"][:, s0 + t], sample=False)
        decoded = agent.wm.to_state(agent.wm.decoder(RSSM.feat(state))).numpy()  # (n, D)
        filtered = agent.wm.to_state(agent.wm.decoder(RSSM.feat(post)[:, s0 + SHORT])).numpy()
    true = data["ee_position"][:, s0 + SHORT]  # (n, 3)
    err = lambda x: float(np.median(np.linalg.norm(x[:, ee_slice] - true, axis=-1)))  # noqa: E731
    joints = slice(0, ee_slice.start - 1)  # proprio: the free joints, the gripper, the end effector
    joint_err = np.abs(filtered[:, joints] - data["proprio"][:, s0 + SHORT, joints])  # (n, J), rad
    return {"short_free_ee_open_loop_error_m": err(decoded), "short_free_ee_posterior_error_m": err(filtered),
            "short_free_ee_moved_m": float(np.median(np.linalg.norm(true - data["ee_position"][:, s0], axis=-1))),
            # the joint angles the end effector follows from: how precisely the posterior knows them
            "short_free_joint_posterior_error_rad": float(np.median(joint_err))}


def tensors(data: dict[str, np.ndarray]) -> dict[str, Any]:
    """Replay windows as the world model's batch: its four fields as tensors (float, is_first stays bool)."""
    import torch

    return {k: torch.as_tensor(data[k]) if data[k].dtype == bool else torch.as_tensor(data[k]).float()
            for k in ("action", "is_first", "proprio", "objects")}


def _posterior(agent: Any, batch: dict[str, Any]) -> tuple[dict[str, Any], np.ndarray]:
    """The filtered states (B, T, ...) and the decoding of each window's last one, in metres (B, D)."""
    from .rssm import RSSM

    _, post, _, _ = agent.wm.loss(batch)
    return post, agent.wm.to_state(agent.wm.decoder(RSSM.feat(post)[:, -1])).numpy()


def _xy(decoded: np.ndarray, which: np.ndarray, cube_slice: Any) -> np.ndarray:
    """Each window's chosen cube's decoded position in the table plane: (n, D) -> (n, 2)."""
    return np.stack([decoded[i, cube_slice(k)][:2] for i, k in enumerate(which)])


def _still_error(agent: Any, data: dict[str, np.ndarray], which: np.ndarray, cube_slice: Any) -> float:
    """The control: the posterior's median error (m) of a cube's place in windows where no cube moved."""
    import torch

    if not len(which):
        return float("nan")
    with torch.no_grad():
        _, decoded = _posterior(agent, tensors(data))
    true = data["object_positions"][np.arange(len(which)), -1, which, :2]  # (n, 2)
    return float(np.median(np.linalg.norm(_xy(decoded, which, cube_slice) - true, axis=-1)))
