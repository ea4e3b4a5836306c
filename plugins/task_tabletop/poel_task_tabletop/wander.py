"""Random actions from a start: what an explorer finds before it has learnt anything.

Why: POEL's explorer starts its episodes near the purpose cube and is
rewarded while the hand is within the proximity radius of it or the cube is
lifted. How long a hand that acts at random stays near a cube, and how far
it knocks the cube, is a property of the simulator's arm and contacts, not
of the method. Running the same random actions (same seed) on two backends
shows how far their dynamics differ in exactly the quantities the purpose
rewards count, so a difference between methods' focus on two simulators can
be told apart from a difference between the simulators.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from poel_core.state import SimState

from . import thresholds as T
from .env import TabletopEnv
from .success import labels

#: A cube counts as moved in an episode when it got this far (m, table plane) from where it started.
MOVED_M = 0.01
#: What the proximity share counts, for the table's caption.
PROXIMITY_NOTE = f"hand within {T.PROXIMITY_RADIUS:.2f} m (the proximity label)"


@dataclass(frozen=True)
class WanderStats:
    """Per-cube shares over every step (or episode) of random-action episodes from one kind of start."""

    sim: str
    start: str  # "home", or "near:<cube>" ("near:random" for a random cube per episode)
    episodes: int
    steps: int  # env steps in all
    near: dict[str, float] = field(default_factory=dict)  # share of steps with the hand within PROXIMITY_RADIUS
    lifted: dict[str, float] = field(default_factory=dict)  # share of steps with the cube's lifting label
    cube_moved_m: dict[str, float] = field(default_factory=dict)  # mean over episodes of the largest move
    moved_episodes: dict[str, float] = field(default_factory=dict)  # share of episodes with a move over MOVED_M
    hand_step_m: float = 0.0  # mean distance the end effector travels per env step


def wander(env: TabletopEnv, episodes: int = 30, start: str = "home", cube: str | None = None,
           seed: int = 0) -> WanderStats:
    """Run ``episodes`` of uniform random actions from ``start`` (``home`` or ``near`` ``cube``) and count.

    Episode ``k`` is reset with seed ``seed + k`` and its actions come from
    one generator seeded with ``seed``, so two backends get the same starts
    (the near start's joints come from the env's own generator) and actions.
    """
    if start not in ("home", "near"):
        raise ValueError(f"start must be 'home' or 'near', got {start!r}")
    cubes = [c.name for c in env.scene.cubes]
    rng = np.random.default_rng(seed)
    near = dict.fromkeys(cubes, 0)
    lifted = dict.fromkeys(cubes, 0)
    largest: dict[str, list[float]] = {c: [] for c in cubes}
    hand_travel, steps = 0.0, 0
    for k in range(episodes):
        options = {"init": "near", "object": cube} if start == "near" else None
        _, info = env.reset(seed=seed + k, options=options)
        state = SimState.from_dict(info["state"])
        first = {c: np.asarray(state.position(c), dtype=float)[:2] for c in cubes}
        heights = env.initial_heights
        moved = dict.fromkeys(cubes, 0.0)
        hand = np.asarray(state.ee_position, dtype=float)
        truncated = False
        while not truncated:
            action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
            _, _, _, truncated, info = env.step(action)
            state = SimState.from_dict(info["state"])
            now = labels(state, heights)
            for c in cubes:
                near[c] += now[c]["proximity"]
                lifted[c] += now[c]["lifting"]
                moved[c] = max(moved[c], float(np.linalg.norm(np.asarray(state.position(c))[:2] - first[c])))
            ee = np.asarray(state.ee_position, dtype=float)
            hand_travel += float(np.linalg.norm(ee - hand))
            hand = ee
            steps += 1
        for c in cubes:
            largest[c].append(moved[c])
    n = max(steps, 1)
    return WanderStats(
        sim=env.sim_name, start="home" if start == "home" else f"near:{cube or 'random'}", episodes=episodes,
        steps=steps, near={c: near[c] / n for c in cubes}, lifted={c: lifted[c] / n for c in cubes},
        cube_moved_m={c: float(np.mean(largest[c])) for c in cubes},
        moved_episodes={c: float(np.mean([m > MOVED_M for m in largest[c]])) for c in cubes},
        hand_step_m=hand_travel / n,
    )

