"""Choosing MuJoCo's headless OpenGL backend before ``mujoco`` is imported.

MuJoCo binds its GL context type (and PyOpenGL its platform) when the
module is first imported, so a failed EGL context cannot be swapped for
OSMesa in the same process. When the user has not set ``MUJOCO_GL``, each
candidate is therefore tried once in a short child process (about half a
second) and the first that creates a context is written to ``MUJOCO_GL``,
which child processes then inherit. When none works, rendering is disabled
and :func:`require` raises a :class:`PoelError` that says what failed, while
physics-only use (``obs_mode="state"``) keeps working.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Sequence

from poel_core.errors import PoelError

CANDIDATES = ("egl", "osmesa")
_PROBE = "import mujoco\nc = mujoco.GLContext(8, 8)\nc.make_current()\nc.free()\n"
_HINT = (
    "install Mesa's EGL or OSMesa (apt-get install libegl1 libosmesa6) or set MUJOCO_GL to a backend "
    "that works here; physics without rendering still works with obs_mode='state'"
)

#: backend -> error text of the candidates that failed in this process
failures: dict[str, str] = {}
_chosen: str | None = None


def probe(backend: str, timeout: float = 60.0) -> str | None:
    """Try to create an 8x8 context with ``MUJOCO_GL=backend`` in a child process; None on success."""
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=timeout
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}"
    if done.returncode == 0:
        return None
    lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit code {done.returncode}"


def select(
    candidates: Sequence[str] = CANDIDATES, probe_fn: Callable[[str], str | None] = probe
) -> str:
    """Set ``MUJOCO_GL`` (if the user did not) to the first candidate that works; returns the backend.

    Returns ``"disable"`` when no candidate works; :func:`require` then
    explains why at the first render.
    """
    global _chosen
    if _chosen is not None:
        return _chosen
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user or "mujoco" in sys.modules:  # the user's choice, or too late to choose
        _chosen = user or "default"
        return _chosen
    for backend in candidates:
        error = probe_fn(backend)
        if error is None:
            _chosen = backend
            break
        failures[backend] = error
    else:
        _chosen = "disable"
    os.environ["MUJOCO_GL"] = _chosen
    return _chosen


def unusable() -> PoelError | None:
    """Why rendering cannot even be tried in this process (None when it can).

    Checked before MuJoCo makes a context, because a half-made renderer can
    abort the interpreter when it is freed.
    """
    backend = os.environ.get("MUJOCO_GL", "").strip().lower()
    if backend in ("disable", "disabled", "off", "false", "0"):
        return require()
    windowed = backend in ("", "glfw", "glx", "enable", "enabled", "on", "true", "1")
    if windowed and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return PoelError(
            f"MuJoCo was imported with a windowed OpenGL backend (MUJOCO_GL={backend or 'unset'}) and there is no "
            "display",
            "set MUJOCO_GL=egl (or osmesa) before anything imports mujoco, or create the simulator first",
        )
    return None


def require(error: BaseException | None = None) -> PoelError:
    """The error to raise when no GL context can be made for rendering."""
    backend = os.environ.get("MUJOCO_GL", "") or "default"
    tried = "; ".join(f"{k}: {v}" for k, v in failures.items())
    detail = tried or (f"{type(error).__name__}: {error}" if error is not None else "unknown error")
    return PoelError(f"MuJoCo cannot render headless here (MUJOCO_GL={backend}; {detail})", _HINT)


def load_llvm_users_first() -> None:
    """Import triton (torch's GPU compiler, bundled with CUDA builds of torch) before mujoco loads Mesa.

    Mesa's software renderer (llvmpipe, behind EGL and OSMesa here) and
    triton each carry their own LLVM. Importing triton after Mesa is loaded
    (OSMesa: when mujoco is imported; EGL: at the first context) crashes the
    process (segmentation fault inside triton's import),
    and torch imports triton lazily, e.g. when an optimiser is built. Loading
    triton first avoids the clash; without triton installed this does nothing.
    """
    import importlib.util

    if importlib.util.find_spec("triton") is None:
        return
    try:
        import triton  # noqa: F401
    except Exception:  # a broken triton is torch's problem, not the renderer's
        pass

