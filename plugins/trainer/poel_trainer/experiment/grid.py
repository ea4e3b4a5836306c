"""The paper's comparison as a list of runs, each run resumable and skipped when complete.

Grid ``paper``: POEL with "learn to manipulate blue objects", POEL with
"... green objects", ALAN* and LEXA, ``seeds`` seeds each and
``lexa_seeds`` for LEXA (the paper's 3 and 9). Two ablations of POEL-blue,
``poel-blue-rewards-only`` and ``poel-blue-starts-only`` (``seeds`` seeds
each), are part of the grid but run only when asked for (``ablations=True``
or by name in ``only``), so the paper's comparison stays the default.
Every entry is a :class:`poel_trainer.launch.LaunchSpec`, so a grid run and a
hand-started ``poel run`` with the same names write the same run directory.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from poel_core.errors import ConfigError

from ..launch import LaunchSpec
from ..methods import get_method
from .sweep import combinations

#: Overrides of one reward term's options; they reach only the entries whose method sums that term.
_TERM_OPTION = "agent.explorer.reward_options."


@dataclass(frozen=True)
class GridRun:
    """One run of a grid: ``label`` groups seeds into one line of the plots."""

    label: str
    spec: LaunchSpec

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label, "spec": asdict(self.spec)}


ENTRIES: dict[str, dict[str, Any]] = {
    "poel-blue": {"method": "poel", "purpose": "learn to manipulate blue objects"},
    "poel-green": {"method": "poel", "purpose": "learn to manipulate green objects"},
    "alan": {"method": "alan", "purpose": ""},
    "lexa": {"method": "lexa", "purpose": ""},
}

#: Entries that run only when asked for (``--ablations``, or named in ``--only``).
ABLATIONS: dict[str, dict[str, Any]] = {
    "poel-blue-rewards-only": {"method": "poel_rewards_only", "purpose": "learn to manipulate blue objects"},
    "poel-blue-starts-only": {"method": "poel_starts_only", "purpose": "learn to manipulate blue objects"},
}


def paper_grid(root: str, sim: str = "pybullet", preset: str = "cpu", steps: int | None = None,
               seeds: int = 3, lexa_seeds: int = 9, only: Sequence[str] = (), overrides: Sequence[str] = (),
               detector: str = "oracle", interpreter: str = "rule", agent: str = "lexa",
               device: str = "cpu", ablations: bool = False,
               sweep: Sequence[tuple[str, list[str]]] = ()) -> list[GridRun]:
    """The runs of the paper's comparison under ``root``.

    ``only`` picks entries by label (ablations included), otherwise every
    main entry runs; ``ablations`` adds both ablations to either selection.
    ``sweep`` (:func:`poel_trainer.experiment.sweep.parse_sweep`): each entry
    runs once per combination of the swept values, in directories named
    ``<entry>-<key>=<value>-s<seed>``; a swept option of a reward term reaches
    only the entries whose method sums that term (the others run once).
    """
    known = ENTRIES | ABLATIONS
    unknown = [o for o in only if o not in known]
    if unknown:
        raise ConfigError(f"unknown grid entries {unknown}", f"choose from: {', '.join(known)}")
    chosen = [label for label in known if (label in only if only else label in ENTRIES)
              or (ablations and label in ABLATIONS)]
    methods = {label: known[label]["method"] for label in chosen}
    runs = []
    for label in chosen:
        entry = known[label]
        own = for_method(overrides, entry["method"], methods.values())
        swept = [(k, v) for k, v in sweep if for_method([f"{k}={v[0]}"], entry["method"], methods.values())]
        for tag, shown, extra in combinations(swept):
            name = f"{label}-{tag}" if tag else label
            for seed in range(lexa_seeds if label == "lexa" else seeds):
                spec = LaunchSpec(sim=sim, agent=agent, preset=preset, method=entry["method"],
                                  purpose=entry["purpose"], detector=detector, interpreter=interpreter, steps=steps,
                                  seed=seed, logdir=str(Path(root) / f"{name}-s{seed}"), overrides=own + extra,
                                  device=device, progress=False)
                runs.append(GridRun(f"{label} [{shown}]" if shown else label, spec))
    return runs


def _term_of(override: str) -> str | None:
    """The reward term an ``agent.explorer.reward_options.<term>.<key>=V`` override configures, else None."""
    key = override.split("=", 1)[0]
    if not key.startswith(_TERM_OPTION):
        return None
    return key[len(_TERM_OPTION):].split(".", 1)[0]


def for_method(overrides: Sequence[str], method: str, grid_methods: Iterable[str]) -> list[str]:
    """The overrides one entry's runs get: every one, except options of reward terms its method does not sum.

    Why: a grid compares methods under the same settings, and an option of
    POEL's purpose terms (``...purpose_proximity.soft=true``) means nothing to
    LEXA, whose config has no such term (a run would refuse it as an unknown
    key). An option of a term that no method of the grid sums is still
    refused here, so a misspelt term is not silently dropped.
    """
    used = {name: set(get_method(name).rewards) for name in {method, *grid_methods}}
    everywhere = set().union(*used.values())
    out = []
    for override in overrides:
        term = _term_of(override)
        if term is not None and term not in everywhere:
            raise ConfigError(f"{override!r} configures reward term {term!r}, which no method of this grid uses",
                              f"use one of: {', '.join(sorted(everywhere))}")
        if term is None or term in used[method]:
            out.append(override)
    return out


GRIDS: dict[str, Callable[..., list[GridRun]]] = {"paper": paper_grid}


def final_step(run: GridRun, path: Path) -> int:
    """The env step a complete run ends at: the grid's ``steps``, else the recorded config's ``run.steps``."""
    if run.spec.steps is not None:
        return int(run.spec.steps)
    return int(json.loads((path / "run.json").read_text())["config"]["run"]["steps"])


def _stopped_by_time_limit(path: Path) -> int | None:
    """The env step a run ended at because ``run.time_limit`` ran out (None when it did not).

    Such a run is finished although it never reached its steps: resuming it
    would only add an episode and an evaluation per call. The loop's last
    training row logs ``perf/wall_s`` (summed over resumes) at the step of
    its final evaluation.
    """
    from ..run.metrics import read

    limit = float(json.loads((path / "run.json").read_text())["config"]["run"].get("time_limit", 0) or 0)
    if limit <= 0:
        return None
    rows = [r for r in read(path / "metrics.jsonl") if "perf/wall_s" in r]
    if rows and float(rows[-1]["perf/wall_s"]) >= limit:
        return int(rows[-1]["step"])
    return None


def _complete_live(run: GridRun, path: Path) -> bool:
    """A live run is complete only with its completion record, at its final step or stopped by its time limit.

    The loop writes the final evaluation, then the final checkpoint, then
    the record: a run killed between the first two has an evaluation at its
    final step but must still be resumed.
    """
    from ..run.rundir import RunDir

    record = RunDir(path).completion() if (path / "run.json").exists() else None
    if record is None:
        return False
    at_end = record["step"] >= final_step(run, path) or record.get("reason") == "time_limit"
    return at_end and (path / "eval" / f"step_{record['step']:010d}.json").exists()


def _complete_export(run: GridRun, path: Path) -> bool:
    """An export is complete when it holds the evaluation at the run's final step (or at its time limit).

    An export holds results, not checkpoints: its final evaluation is the
    result whether or not the live run's last checkpoint was written, so the
    committed exports of finished runs count without a completion record.
    """
    if not (path / "run.json").exists():
        return False
    if (path / "eval" / f"step_{final_step(run, path):010d}.json").exists():
        return True
    stopped = _stopped_by_time_limit(path)
    return stopped is not None and (path / "eval" / f"step_{stopped:010d}.json").exists()


def export_dir(run: GridRun, export: str | Path) -> Path:
    """Where ``--export DIR`` keeps this run's results: ``DIR/<run directory name>``, e.g. ``DIR/lexa-s0``."""
    return Path(export) / Path(run.spec.logdir).name


def completed_in(run: GridRun, export: str | Path | None = None) -> str | None:
    """``"live"`` or ``"export"``: where an evaluation at the run's final step exists; None when nowhere."""
    if _complete_live(run, Path(run.spec.logdir)):
        return "live"
    if export is not None and _complete_export(run, export_dir(run, export)):
        return "export"
    return None


def is_complete(run: GridRun, export: str | Path | None = None) -> bool:
    """A run is complete when its directory holds its completion record, or its export its final evaluation.

    The final step is the run's steps, or the step at which ``run.time_limit`` stopped it.
    """
    return completed_in(run, export) is not None
