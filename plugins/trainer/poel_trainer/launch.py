"""One training run from names: method + purpose pipeline + callbacks + the run loop.

``poel run`` and every task of ``poel experiment`` call :func:`launch`, so a
run started by hand and a run of a grid are the same thing: the purpose is
interpreted once (detector on the first frame, then the interpreter), the
relevant and detected objects go into the config, and ``purpose.json`` in
the run directory records what was detected, selected and why. A
``--resume`` with another purpose interprets it on the scene and switches
the rewards' objects and the episode starts from the resumed step on;
``purpose.json`` keeps every purpose with that step
(:mod:`poel_trainer.purpose_run`). Every other config change is still refused.
The task is named by ``--task`` (default ``tabletop``); a resume without one
continues on the task its run.json records.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from poel_core.errors import ConfigError
from poel_core.options import BackendOptions, resolve_all, set_only, split
from poel_core.task import DEFAULT_TASK, Task, get_task

from .methods import FocusMetrics, InitialPositions, get_method, resolve
from .purpose_run import PurposeFile, PurposeLabels


@dataclass
class LaunchSpec:
    """Everything that names a run (JSON-able, so Ray tasks can carry it)."""

    sim: str = "pybullet"
    agent: str = "lexa"
    preset: str = "smoke"
    method: str | None = None
    purpose: str = ""
    purpose_audio: str = ""
    speech: str = "whisper"  # the CLI default: the speech benchmark's best (README, spoken purposes)
    detector: str = "oracle"
    interpreter: str = "rule"
    steps: int | None = None
    seed: int = 0
    logdir: str = ""
    resume: bool = False
    overrides: list[str] = field(default_factory=list)  # config keys and backend options (sim.*, detector.*, ...)
    device: str = "cpu"
    progress: bool = True
    task: str | None = None  # None: the resumed run's recorded task, else DEFAULT_TASK

    def default_logdir(self) -> str:
        tag = self.method or "custom"
        return f"runs/{self.agent}-{tag}-{self.preset}-{self.sim}-s{self.seed}"

    def backends(self) -> dict[str, str]:
        """The backend of each option section (``--set sim.*`` goes to ``self.sim``, and so on)."""
        return {"sim": self.sim, "detector": self.detector, "interpreter": self.interpreter, "speech": self.speech}

    def recorded(self) -> dict[str, Any]:
        """The run.json of the run a ``--resume`` continues ({} for a new run, or one the run loop reports)."""
        run_file = Path(self.logdir or self.default_logdir()) / "run.json"
        if not self.resume or not run_file.exists():
            return {}
        try:
            recorded = json.loads(run_file.read_text())
        except (OSError, ValueError):
            return {}  # the run loop reports a broken run.json
        return recorded if isinstance(recorded, dict) else {}

    def task_name(self) -> str:
        """``--task``, else the resumed run's recorded task; a run.json without one (older runs) means tabletop."""
        return self.task or self.recorded().get("task") or DEFAULT_TASK

    def backend_options(self) -> BackendOptions:
        """The ``--set`` backend options, checked against the records; a resume starts from the saved ones."""
        sets, _ = split(self.overrides)
        return resolve_all(sets, self.backends(), saved=self.recorded().get("options"))


def _pipeline(spec: LaunchSpec, task: Task, needs_purpose: bool, log: Any, options: BackendOptions) -> dict[str, Any]:
    """Detections (and, for purpose methods, the interpretation) on the first frame of the task's scene."""
    from poel_core.registry import get_registry

    from .pipeline import run_pipeline, transcribe

    scene = task.scene
    text, source = spec.purpose, "text"
    if spec.purpose_audio:
        if spec.purpose:
            raise ConfigError("both --purpose and --purpose-audio given", "pass only one of them")
        text, source = transcribe(spec.purpose_audio, scene.objects, spec.speech, options=options["speech"]), "speech"
        log(f"heard purpose: {text!r}")
    if needs_purpose and not text:
        raise ConfigError(f"method {spec.method!r} needs a purpose",
                          'pass --purpose "learn to manipulate blue objects" (or --purpose-audio FILE)')
    registry = get_registry()
    sim = registry.create("simulator", spec.sim, scene=scene, **options["sim"])
    try:
        sim.reset(seed=spec.seed)
        if text:
            result = run_pipeline(text, sim, spec.detector, spec.interpreter, source, registry,
                                  interpreter_options=options["interpreter"], detector_options=options["detector"])
            detections, interpretation = result.detections, result.interpretation.to_dict()
        else:
            frame = sim.render(depth=True, segmentation=True)
            detections = registry.create("detector", spec.detector, **options["detector"]).detect(frame, simulator=sim)
            interpretation = None
    finally:
        sim.close()
    record = {"purpose": text, "source": source, "detector": spec.detector, "interpreter": spec.interpreter,
              "detections": [d.to_dict() for d in detections], "interpretation": interpretation}
    log("detected: " + (", ".join(f"{d.label} ({d.score:.2f})" for d in detections) or "nothing"))
    if interpretation is not None:
        log(f"relevant: {', '.join(interpretation['relevant'])} ({interpretation['rationale']})")
    return record


def launch(spec: LaunchSpec, log: Any = print) -> dict[str, Any]:
    """Resolve, interpret the purpose, and run (or resume) one training run; returns the final evaluation."""
    from .run import RunOptions, run

    options = spec.backend_options()  # every --set checked before any work
    task_name = spec.task_name()
    task = get_task(task_name)  # an unknown --task is a one-line error naming the installed tasks
    cfg = resolve(spec.agent, spec.preset, spec.method, split(spec.overrides)[1], spec.purpose)
    cubes = tuple(c.name for c in task.scene.cubes)
    relevant: list[str] = []
    detected: list[str] = []
    callbacks: list[Any] = [InitialPositions(cubes), FocusMetrics(cubes)]
    init = cfg["env"]["init"]
    needs_purpose = spec.method is not None and get_method(spec.method).purpose
    if needs_purpose or init != "home" or spec.purpose or spec.purpose_audio:
        record = _pipeline(spec, task, needs_purpose or init == "near_relevant", log, options)
        detected = [d["label"] for d in record["detections"]]
        if record["interpretation"] is not None:
            relevant = list(record["interpretation"]["relevant"])
        callbacks += [PurposeFile(record, log), PurposeLabels([n for n in relevant if n in cubes])]
        cfg = copy.deepcopy(cfg)
        cfg.setdefault("method", {"name": spec.method or "custom"})
        cfg["method"].update({"purpose": record["purpose"], "detector": spec.detector,
                              "interpreter": spec.interpreter, "relevant": relevant, "detected": detected})
        movable = [n for n in relevant if n in cubes]
        if init == "near_relevant" and not movable:
            raise ConfigError(f"the purpose selects {', '.join(relevant)}, none of which is a movable object to "
                              "start episodes near", "name a cube in the purpose, or set env.init=home")
    steps = spec.steps if spec.steps is not None else int(cfg["run"]["steps"])
    opts = RunOptions(sim=spec.sim, agent=spec.agent, preset=spec.preset, steps=steps, seed=spec.seed,
                      logdir=spec.logdir or spec.default_logdir(), resume=spec.resume, device=spec.device,
                      progress=spec.progress, config=cfg, callbacks=callbacks, options=set_only(options),
                      relevant=[n for n in relevant if n in cubes], detected=[n for n in detected if n in cubes],
                      task=task_name)
    return run(opts)
