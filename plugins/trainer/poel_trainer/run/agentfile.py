"""Agent files: a trained agent's networks alone, in one safetensors file anyone can evaluate.

A checkpoint (``RUN/checkpoints/ckpt_*``) holds everything a run needs to
continue: optimiser moments, counters, RNG states. To ship a trained agent,
or to evaluate one without its run directory, only the networks matter.
An agent file is a ``.safetensors`` file (tensors and a string header, no
code: loading one cannot run anything) whose header carries what building
the agent again needs::

    format    "poel-agent/1"
    agent     agent backend name ("lexa")
    sim       simulator it was trained on
    task      task it was trained on (absent in older files: ``tabletop``)
    seed      the run's seed
    step      env step of the checkpoint it came from
    config    the run's full configuration (JSON)
    options   the run's backend options, e.g. the simulator's (JSON; ``{}`` when it had none)
    tree      the nested structure of the networks (JSON, tensors by key)
    sha256    SHA-256 of the tensors' bytes, so a damaged file is an error
    source    the run directory and checkpoint it was exported from
    evaluation  the run's evaluation at that step (JSON), when there was one

The agent backend provides ``network_state()`` and ``load_network_state()``
(the LEXA agent does); an agent without them cannot be exported.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import PoelError
from poel_core.task import DEFAULT_TASK

from . import checkpoint
from .rundir import RunDir

FORMAT = "poel-agent/1"
SUFFIX = ".safetensors"


class AgentFileError(PoelError):
    """An agent file that cannot be written or read back as written."""


@dataclass
class AgentFile:
    """What :func:`read` returns: the header fields and the nested network state (numpy arrays)."""

    path: Path
    agent: str
    sim: str
    seed: int
    step: int
    config: dict[str, Any]
    options: dict[str, Any]
    networks: dict[str, Any]
    source: str
    evaluation: dict[str, Any] | None
    task: str = DEFAULT_TASK


def is_agent_file(path: str | os.PathLike) -> bool:
    """True for a path that names an agent file (a ``.safetensors`` file, not a run directory)."""
    p = Path(path)
    return p.suffix == SUFFIX and not p.is_dir()


def _digest(arrays: Mapping[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _safetensors_numpy() -> Any:
    try:
        from safetensors import numpy as st
    except ImportError as exc:
        raise AgentFileError(f"agent files need the 'safetensors' package, which failed to import: {exc}",
                             "install it with: pip install safetensors") from None
    return st


def export(run_dir: str | os.PathLike, out: str | os.PathLike, device: str = "cpu") -> dict[str, Any]:
    """Write the latest checkpoint of ``run_dir`` as an agent file at ``out``; returns the header written.

    The agent is built from the run's own configuration and loaded from the
    full checkpoint first, so the exported networks are exactly the ones the
    run would continue with.
    """
    from poel_core.agent import EnvSpec

    from .loop import make_agent, make_env

    out = Path(out)
    if out.suffix != SUFFIX:
        raise AgentFileError(f"-o {out}: an agent file ends in {SUFFIX}", f"write it as {out.with_suffix(SUFFIX)}")
    rd = RunDir(run_dir)
    meta = rd.read()
    ckpt, step, state = checkpoint.require_latest(rd.path)
    cfg = meta["config"]
    options = dict(meta.get("options") or {})
    task = str(meta.get("task") or DEFAULT_TASK)
    env = make_env(meta["sim"], cfg, options.get("sim"), task)
    try:
        agent = make_agent(meta["agent"], EnvSpec.from_env(env), cfg, device, int(meta["seed"]))
    finally:
        env.close()
    if not hasattr(agent, "network_state"):
        raise AgentFileError(f"agent {meta['agent']!r} cannot export its networks alone",
                             "its class needs network_state() and load_network_state()")
    agent.load_state_dict(state["agent"])
    tree, arrays = checkpoint.pack(agent.network_state())
    arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    evaluation = rd.evals / f"step_{step:010d}.json"
    header = {
        "format": FORMAT, "agent": str(meta["agent"]), "sim": str(meta["sim"]), "task": task,
        "seed": str(int(meta["seed"])),
        "step": str(step), "config": json.dumps(cfg, sort_keys=True),
        "options": json.dumps(options, sort_keys=True), "tree": json.dumps(tree),
        "sha256": _digest(arrays), "source": f"{rd.path}/{ckpt.name}",
        "evaluation": evaluation.read_text() if evaluation.exists() else "",
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    _safetensors_numpy().save_file(arrays, str(tmp), metadata=header)
    os.chmod(tmp, 0o644)  # safetensors writes 0600; a shipped file is read by everyone
    os.replace(tmp, out)  # a killed export leaves the old file or the new one, never half of one
    return header


def read(path: str | os.PathLike) -> AgentFile:
    """Read and check an agent file; anything damaged or foreign is an :class:`AgentFileError`."""
    path = Path(path)
    if not path.is_file():
        raise AgentFileError(f"agent file {path} does not exist", "check the path, or export one with "
                             "'poel export-agent RUN -o FILE.safetensors'")
    st = _safetensors_numpy()
    try:
        from safetensors import safe_open

        with safe_open(str(path), framework="numpy") as f:
            header = dict(f.metadata() or {})
        arrays = st.load_file(str(path))
    except Exception as exc:  # safetensors raises its own error types for a bad header or a short file
        raise AgentFileError(f"{path} is not a readable safetensors file: {exc}",
                             "export it again with 'poel export-agent'") from None
    if header.get("format") != FORMAT:
        raise AgentFileError(f"{path} is not a POEL agent file (format {header.get('format')!r})",
                             f"export one with 'poel export-agent RUN -o FILE{SUFFIX}'")
    if _digest(arrays) != header.get("sha256"):
        raise AgentFileError(f"{path}: the tensors do not match the recorded SHA-256 (modified or damaged)",
                             "export it again with 'poel export-agent'")
    try:
        networks = checkpoint.unpack(json.loads(header["tree"]), arrays)
        evaluation = json.loads(header["evaluation"]) if header.get("evaluation") else None
        return AgentFile(path=path, agent=header["agent"], sim=header["sim"], seed=int(header["seed"]),
                         step=int(header["step"]), config=json.loads(header["config"]),
                         options=json.loads(header.get("options") or "{}"), networks=networks,
                         source=header.get("source", ""), evaluation=evaluation,
                         task=header.get("task") or DEFAULT_TASK)
    except (KeyError, ValueError, TypeError) as exc:
        raise AgentFileError(f"{path}: the header is incomplete or malformed ({exc})",
                             "export it again with 'poel export-agent'") from None


def trained_agent(agent: str, preset: str) -> Path | None:
    """The agent file an agent plugin ships for ``preset`` (its record's ``trained``), or None."""
    from poel_core.registry import get_registry

    path = get_registry().get("agent", agent).trained.get(preset)
    return Path(path) if path is not None and Path(path).is_file() else None
