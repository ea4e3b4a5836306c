"""Headless OpenGL selection, run in child processes (MuJoCo binds its GL backend at import)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

BROKEN_EGL = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"}

RENDER = """
import json, os
from poel_core.errors import PoelError
from poel_core.registry import create
sim = create("simulator", "mujoco")
out = {"gl": os.environ.get("MUJOCO_GL"), "joints": len(sim.reset().joints)}
sim.step(24)
try:
    out["std"] = float(sim.render().rgb.std())
except PoelError as exc:
    out["error"], out["hint"] = exc.message, exc.hint
print(json.dumps(out))
"""


def _run(code: str, **env: str) -> dict:
    base = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    base["POEL_PLUGINS"] = "mujoco"  # the child loads only this plugin
    done = subprocess.run([sys.executable, "-c", code], env={**base, **env}, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_egl_is_the_default():
    out = _run(RENDER)
    assert out["gl"] == "egl" and out["std"] > 5


def test_falls_back_to_osmesa_when_egl_fails():
    out = _run(RENDER, **BROKEN_EGL)
    assert out["gl"] == "osmesa", out
    assert out["std"] > 5


def test_the_users_choice_is_kept_and_a_failure_is_explained():
    out = _run(RENDER, MUJOCO_GL="egl", **BROKEN_EGL)
    assert out["gl"] == "egl"
    assert "cannot render headless" in out["error"] and "libosmesa6" in out["hint"]
    assert out["joints"] == 7  # physics still works without a GL context


def test_no_backend_at_all_disables_rendering_with_a_clear_error():
    code = (
        "from poel_sim_mujoco import gl\n"
        "gl.select(probe_fn=lambda backend: f'no {backend} here')\n" + RENDER
    )
    out = _run(code)
    assert out["gl"] == "disable"
    assert "egl: no egl here" in out["error"] and "osmesa: no osmesa here" in out["error"]
    assert out["joints"] == 7


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_probe_reports_success_as_none(backend):
    from poel_sim_mujoco import gl

    assert gl.probe(backend) is None


def test_torch_optimiser_after_rendering_does_not_crash():
    """Mesa's LLVM and triton's LLVM in one process: rendering first, then torch importing triton."""
    import subprocess
    import sys

    code = (
        "from poel_core.registry import create\n"
        "s = create('simulator', 'mujoco'); s.reset(); s.render()\n"
        "import torch\n"
        "torch.optim.Adam([torch.zeros(1, requires_grad=True)])\n"
        "print('ok')\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "ok" in res.stdout, f"rc={res.returncode}: {res.stderr[-2000:]}"
