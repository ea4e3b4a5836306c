"""The kernel stays a kernel: no heavy engine on import, no task or trainer inside, and small.

``poel_core`` is what every plugin depends on; a plugin that needs only the
kernel (the rule interpreter, ``make test-isolated``) must not pay for torch,
a physics engine or matplotlib, and the kernel must not reach into the task
or trainer packages (they are plugins, found through entry points).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

KERNEL = Path(__file__).resolve().parents[1] / "poel_core"
HEAVY = ("torch", "pybullet", "mujoco", "matplotlib")
PLUGIN_PACKAGES = ("poel_task_tabletop", "poel_trainer")
#: ``find poel_core -name '*.py' | xargs wc -l``, docstrings, comments and blank lines included: about 2,100
#: (2,841 before the purpose command and pipeline moved to the trainer); the kernel grew past 9,000 once
MAX_LINES = 2100


def kernel_modules() -> list[str]:
    """Every module of ``poel_core`` (but ``__main__``, which runs the CLI)."""
    names = []
    for path in sorted(KERNEL.rglob("*.py")):
        parts = path.relative_to(KERNEL.parent).with_suffix("").parts
        if parts[-1] == "__main__":
            continue
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_importing_every_kernel_module_loads_no_heavy_engine_and_no_plugin_package():
    code = ("import importlib, json, sys\n"
            f"for name in {kernel_modules()!r}:\n"
            "    importlib.import_module(name)\n"
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          cwd=KERNEL.parent)
    assert done.returncode == 0, done.stderr[-2000:]
    loaded = set(json.loads(done.stdout.strip().splitlines()[-1]))
    assert not loaded & set(HEAVY), f"importing poel_core loads {sorted(loaded & set(HEAVY))}"
    plugins = sorted(loaded & set(PLUGIN_PACKAGES))
    assert not plugins, f"poel_core imports the plugin packages {plugins}"
    assert "poel_core.testing" in kernel_modules() and "poel_core.cli.main" in kernel_modules()


def test_the_kernel_names_no_plugin_package_and_holds_no_scene():
    for path in KERNEL.rglob("*.py"):
        text = path.read_text()
        code = [line for line in text.splitlines() if line.lstrip().startswith(("import ", "from "))]
        for package in PLUGIN_PACKAGES:
            assert not [line for line in code if package in line], f"{path} imports {package}"
        assert "DEFAULT_SCENE" not in text, f"{path} names DEFAULT_SCENE: the task's scene comes from the registry"


def test_the_kernel_is_small():
    lines = sum(len(p.read_text().splitlines()) for p in KERNEL.rglob("*.py"))  # what wc -l counts
    assert lines <= MAX_LINES, f"poel_core has {lines} lines (at most {MAX_LINES}): move task or trainer code out"


def test_a_plugin_refused_for_a_taken_name_leaves_the_first_one_whole():
    from poel_core import InterpreterBackend, hookimpl
    from poel_core.registry import Registry

    def plugin(backend: str) -> object:
        class Plugin:
            @hookimpl
            def poel_interpreters(self):
                return [InterpreterBackend(backend, dict, "an interpreter")]

        return Plugin()

    reg = Registry(strict=False)
    assert reg.add_plugin(plugin("first"), "same", "dist-a")
    assert not reg.add_plugin(plugin("second"), "same", "dist-b")
    assert reg.names("interpreter") == ["first"] and list(reg.plugins) == ["same"]
    assert "a plugin named 'same' (dist-b) is already loaded from dist-a" in reg.failures[0].error
