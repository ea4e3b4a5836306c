"""The pybullet record declares its constructor's options (``--set sim.visual=full``), and they take effect."""

from __future__ import annotations

import inspect

from poel_sim_pybullet.sim import VISUALS, PyBulletSim

from poel_core.registry import get_registry


def test_declared_options_are_the_constructor_keywords():
    record = get_registry().get("simulator", "pybullet")
    params = inspect.signature(PyBulletSim.__init__).parameters
    assert {o.name: o.default for o in record.options} == {n: params[n].default for n in ("solver_iterations",
                                                                                          "visual")}
    assert record.option("visual").choices == VISUALS


def test_an_option_reaches_the_simulator():
    from poel_sim_pybullet._pybullet import p

    sim = get_registry().create("simulator", "pybullet", solver_iterations=17)
    try:
        assert p.getPhysicsEngineParameters(physicsClientId=sim._client)["numSolverIterations"] == 17
    finally:
        sim.close()
