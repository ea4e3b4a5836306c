"""docs/plugins.md cannot rot: every Python example in it runs, in order, as written."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import pytest

import poel_core.registry as registry_module
from poel_core.hookspecs import HOOK_KINDS, RUN_HOOKS

DOC = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def examples() -> list[str]:
    return BLOCK.findall(DOC.read_text())


def test_every_hook_has_an_example():
    text = "\n".join(examples())
    for hook in [*HOOK_KINDS, "poel_commands", *RUN_HOOKS]:
        assert f"def {hook}(" in text, f"docs/plugins.md has no example of {hook}"


def test_the_examples_run(tmp_path, monkeypatch, capsys):
    # a fresh process-wide registry, so the examples' plugins do not reach other tests
    monkeypatch.setattr(registry_module, "_REGISTRY", registry_module.Registry().load_entry_points())
    monkeypatch.chdir(tmp_path)
    for i, code in enumerate(examples()):
        name = f"poel_plugins_doc_example_{i}"
        module = types.ModuleType(name)
        module.__file__ = str(DOC)
        monkeypatch.setitem(sys.modules, name, module)
        try:
            exec(compile(code, f"{DOC.name} example {i + 1}", "exec"), module.__dict__)
        except BaseException as exc:  # noqa: BLE001 - any failure is the doc's, shown with the example
            pytest.fail(f"example {i + 1} of docs/plugins.md failed: {type(exc).__name__}: {exc}\n\n{code}")
    out = capsys.readouterr().out
    assert "hello hello" in out  # the command example ran through the CLI
    assert '"relevant": [\n    "blue_cube"\n  ]' in out  # the interpreter example answered through poel purpose
