"""Choose MuJoCo's headless GL backend before any test module imports mujoco."""

from poel_sim_mujoco import gl

gl.select()
