"""The single-simulator kit of the kernel, plus the tabletop's environment check (gymnasium's own checker)."""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from poel_core.testing import SimulatorConformance as _KernelSimulatorConformance
from poel_core.testing import check_simulator as _check_protocol


def check_simulator(sim: Any, capabilities: Collection[str] = ()) -> None:
    """The kernel's protocol checks, then ``poel/Tabletop-v0`` over ``sim`` through gymnasium's checker."""
    _check_protocol(sim, capabilities)
    check_gymnasium_env(sim)
    assert len(sim.scene.cubes) == 3


def check_gymnasium_env(sim: Any) -> None:
    """``poel/Tabletop-v0`` on this simulator passes gymnasium's own checker in both obs modes.

    The environment wraps the given instance, so the kit checks the backend a
    user will train on (observation spaces, dtypes, seeding, render) without
    building a second copy; the caller keeps ownership and closes it.
    """
    from gymnasium.utils.env_checker import check_env
    from gymnasium.utils.passive_env_checker import env_render_passive_checker

    from ..env import TabletopEnv

    cam = sim.scene.camera
    for obs_mode in ("pixels", "state"):
        env = TabletopEnv(sim, obs_mode=obs_mode, render_mode="rgb_array")
        # check_env holds reset's and step's observations to observation_space, which the env builds
        # from the scene's camera; its render check would build a second env by name, so it is skipped
        check_env(env, skip_render_check=True)
        env_render_passive_checker(env)
        image = env.render()
        assert image.shape == (cam.height, cam.width, 3), f"render() gave {image.shape}"


class SimulatorConformance(_KernelSimulatorConformance):
    """The kernel's ``SimulatorConformance`` and the tabletop environment over the ``simulator`` fixture."""

    def test_gymnasium_env(self, simulator):
        check_gymnasium_env(simulator)
