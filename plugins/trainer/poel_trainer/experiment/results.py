"""Read run directories back into curves and tables (mean +- standard error across seeds)."""

from __future__ import annotations

import csv
import fnmatch
import io
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import ConfigError, PoelError

#: Objects of the focus columns: fraction of explorer steps with the end effector within 15 cm.
FOCUS_OBJECTS = ("red_cube", "green_cube", "blue_cube")

#: The columns of the results table (the paper's goal groups).
TABLE_GROUPS = ("posture", "reaching/blue", "reaching/green", "pushing/blue", "pushing/green",
                "pick_place/blue", "pick_place/green", "all")

#: The columns of the final-distance table (every group but "all", whose units would mix).
DISTANCE_GROUPS = TABLE_GROUPS[:-1]

DISTANCE_NOTE = ("Final distance to the goal, lower is better (posture: the largest joint error, rad; reaching: end "
                 "effector to cube, m; pushing: cube to target, m; pick_place: cube to box centre, m); '-': runs "
                 "evaluated before evaluations recorded distances.")


def run_label(meta: dict[str, Any]) -> str:
    """``poel [blue_cube]``, ``alan``, ``lexa``: method plus relevant objects."""
    method = meta["config"].get("method", {})
    name = method.get("name") or meta.get("agent", "run")
    if meta.get("agent") == "random":
        name = "random"
    relevant = method.get("relevant") or []
    return f"{name} [{', '.join(relevant)}]" if relevant else name


def eval_groups(data: dict[str, Any], task: str | None = None, exclude: Sequence[str] = ()) -> dict[str, float]:
    """Success per goal group of one evaluation file, as means of its per-goal means.

    An evaluation with several episodes per goal stores each goal's mean;
    the groups are recomputed from those (not from single episodes), so a run
    evaluated with ``run.eval_episodes=3`` weighs every goal equally. Files
    without per-goal results (or naming goals this scene lacks) keep their
    stored ``categories``. ``task``: the run's (None: the default task).
    ``exclude``: goals left out of every group (a shortcut goal, see ``poel
    goals blind``); the caller checks that the file has per-goal results.
    """
    from poel_core.task import DEFAULT_TASK, get_task

    from ..run.evaluate import summarise

    goals = data.get("goals") or {}
    spec = get_task(task or DEFAULT_TASK)
    suite = spec.goals()
    if not goals or not set(goals) <= {g.name for g in suite}:
        if exclude:  # the stored groups hold every goal: leaving one out is impossible here
            raise PoelError(f"no per-goal results of the {task or DEFAULT_TASK!r} task's goals, so "
                            "--exclude-goal cannot leave goals out of its groups",
                            "re-evaluate the run's checkpoints with 'poel eval', or drop --exclude-goal")
        return dict(data["categories"])
    return summarise({k: float(v) for k, v in goals.items() if k not in exclude}, suite, spec)


def check_excluded(exclude: Sequence[str], task: str | None = None) -> None:
    """Every goal to leave out must be one of the task's goals: a typo would silently leave nothing out."""
    from poel_core.task import DEFAULT_TASK, get_task

    names = {g.name for g in get_task(task or DEFAULT_TASK).goals()}
    unknown = sorted(set(exclude) - names)
    if unknown:
        raise ConfigError(f"--exclude-goal names no goal of the {task or DEFAULT_TASK!r} task: {', '.join(unknown)}",
                          "'poel goals list' names the goals")


def focus_segments(rows: Sequence[dict[str, Any]]) -> list[int]:
    """Indices of the rows that end a focus-counting segment of a metrics log.

    :class:`poel_trainer.methods.FocusMetrics` counts from the start of its
    process, so a resumed run starts counting again from zero; the rows where
    ``focus/explorer_steps`` drops mark a resume. The last row of each
    segment holds that segment's totals.
    """
    ends: list[int] = []
    last: tuple[int, float] | None = None
    for i, row in enumerate(rows):
        steps = row.get("focus/explorer_steps")
        if steps is None:
            continue
        if last is not None and steps < last[1]:
            ends.append(last[0])
        last = (i, float(steps))
    if last is not None:
        ends.append(last[0])
    return ends


def focus_rows(rows: Sequence[dict[str, Any]]) -> list[int]:
    """Indices of every row the whole-run focus metrics depend on.

    Per segment: the latest row holding each ``focus/`` key (what
    :func:`focus_from_rows` reads) and the first row holding
    ``focus/explorer_steps`` (the drop that marks the segment's start).
    A log reduced to a superset of these rows yields the same focus metrics.
    """
    keep: set[int] = set()
    start = 0
    for end in focus_segments(rows):
        latest: dict[str, int] = {}
        first = None
        for i in range(start, end + 1):
            for key in rows[i]:
                if key.startswith("focus/"):
                    latest[key] = i
            if first is None and "focus/explorer_steps" in rows[i]:
                first = i
        keep |= set(latest.values()) | ({first} if first is not None else set())
        start = end + 1
    return sorted(keep)


def focus_from_rows(rows: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Whole-run focus metrics from a metrics log, across resumes.

    Fractions (``near``, ``touch``) are combined weighted by each segment's
    explorer steps, counts (``lifts``, ``explorer_steps``) are summed, and
    ``near_episode`` is the latest value. A segment's last row may lack a
    fraction when its last episode was an achiever one; the latest earlier
    value of that segment is used, which covers the same explorer steps.
    """
    ends = focus_segments(rows)
    if not ends:
        return {}
    segments: list[dict[str, float]] = []
    start = 0
    for end in ends:
        seg: dict[str, float] = {}
        for row in rows[start:end + 1]:
            seg |= {k: float(v) for k, v in row.items() if k.startswith("focus/")}
        segments.append(seg)
        start = end + 1
    total = sum(seg.get("focus/explorer_steps", 0.0) for seg in segments)
    out: dict[str, float] = {"focus/explorer_steps": total}
    keys = sorted({k for seg in segments for k in seg} - {"focus/explorer_steps"})
    for key in keys:
        have = [seg for seg in segments if key in seg]
        if key.endswith(("/near", "/touch")):
            weight = sum(seg.get("focus/explorer_steps", 0.0) for seg in have)
            out[key] = (sum(seg[key] * seg.get("focus/explorer_steps", 0.0) for seg in have) / weight
                        if weight else have[-1][key])
        elif key.endswith("/lifts"):
            out[key] = sum(seg[key] for seg in have)
        else:
            out[key] = have[-1][key]
    return out


def read_record(path: Path) -> dict[str, Any] | None:
    """One JSON record written beside a run (``probe.json``, ``eval-*.json``), or None where absent.

    Why a list is accepted: ``poel probe --json`` and ``poel eval --json``
    print one record per run given, so a file written from one run holds a
    one-element list.
    """
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    return data[0] if isinstance(data, list) else data


def load_run(path: str | Path, exclude: Sequence[str] = ()) -> dict[str, Any]:
    """One run: label, evaluation curve (step -> group success) and whole-run focus metrics.

    Works on a live run directory and on one exported by ``poel export``
    alike: both hold ``run.json``, ``eval/step_*.json`` and ``metrics.jsonl``.
    ``exclude``: goals left out of every group of the curve.
    """
    from ..run.metrics import read

    path = Path(path)
    if not (path / "run.json").exists():
        raise PoelError(f"{path} is not a run directory (no run.json)",
                        "pass directories written by 'poel run' or 'poel export'")
    meta = json.loads((path / "run.json").read_text())
    if exclude:
        check_excluded(exclude, meta.get("task"))
    curve = []
    distances = []  # (step, group -> mean final distance), for evaluations that recorded one
    episodes = []
    per_goal, goal_episodes = [], []  # each evaluation's success per goal and its episodes, where recorded
    for f in sorted((path / "eval").glob("step_*.json")) if (path / "eval").exists() else []:
        data = json.loads(f.read_text())
        if data.get("goals"):
            per_goal.append(dict(data["goals"]))
            goal_episodes.append(int(data.get("episodes", 1)))
        try:
            curve.append((int(data["step"]), eval_groups(data, meta.get("task"), exclude)))  # no task: tabletop
        except PoelError as err:  # the file the error is about
            raise PoelError(f"{f}: {err.message}", err.hint) from None
        if data.get("category_distances"):
            distances.append((int(data["step"]), dict(data["category_distances"])))
        episodes.append(int(data.get("episodes", 1)))
    method = meta["config"].get("method", {})
    return {"path": str(path), "label": run_label(meta), "seed": meta.get("seed"), "curve": curve,
            "distance_curve": distances, "goal_records": per_goal, "goal_episodes": goal_episodes,
            "task": meta.get("task"), "focus": focus_from_rows(read(path / "metrics.jsonl")),
            "method": "random" if meta.get("agent") == "random" else (method.get("name") or meta.get("agent", "run")),
            "relevant": list(method.get("relevant") or []), "eval_episodes": episodes[-1] if episodes else 0,
            "config": meta["config"], "agent": meta.get("agent", "lexa"), "excluded_goals": sorted(exclude)}


#: Config keys that say how a run was kept, not what it learned: they never split a group.
BOOKKEEPING = ("run.keep_every", "run.keep_checkpoints", "run.checkpoint_every", "run.log_every", "run.time_limit",
               "run.steps", "agent.threads", "agent.fast", "agent.keep_freed_memory", "method.", "task")


def flat_config(config: dict[str, Any], prefix: str = "") -> dict[str, str]:
    """``{"agent.achiever.gamma": "0.95", ...}``: every leaf of a run's config as dotted key -> JSON text."""
    out: dict[str, str] = {}
    for key, value in config.items():
        if isinstance(value, dict):
            out |= flat_config(value, f"{prefix}{key}.")
        else:
            out[f"{prefix}{key}"] = json.dumps(value, sort_keys=True)
    return out


def learning_keys(run: dict[str, Any]) -> dict[str, str]:
    """A run's learning settings, a key its run.json lacks read as its preset's default.

    A key absent from an older run.json means the behaviour it had when the
    key did not exist, which is the preset default of the key (the rule
    ``--resume`` follows). run.json does not name its preset, so the preset
    is the agent's one that agrees with the most of its settings.
    """
    flat = flat_config(run["config"])
    defaults = _closest_preset(run.get("agent", "lexa"), flat)
    merged = defaults | flat
    return {k: v for k, v in merged.items() if not k.startswith(BOOKKEEPING)}


def _short(key: str) -> str:
    """A config key as a label shows it: ``achiever.gamma``, ``purpose_proximity.soft``."""
    return key.removeprefix("agent.").removeprefix("explorer.reward_options.")


def _closest_preset(agent: str, flat: dict[str, str]) -> dict[str, str]:
    from ..run.config import agent_presets

    try:
        presets = [flat_config(cfg) for cfg in agent_presets(agent).values()]
    except PoelError:  # the agent is not installed here: no defaults to fill in
        return {}
    return max(presets, key=lambda p: sum(flat.get(k) == v for k, v in p.items()), default={})


def collect(paths: Iterable[str | Path], exclude: Sequence[str] = ()) -> dict[str, list[dict[str, Any]]]:
    """Runs grouped by label (one group = one method, its seeds).

    Runs of one method trained with different settings are different
    groups: their labels get the settings that differ, e.g. ``lexa
    [achiever.gamma=0.95]`` beside ``lexa [achiever.gamma=0.99]``,
    so a table never pools a changed configuration into the seeds of
    another. Keys that only say how a run was kept (``BOOKKEEPING``) do not
    count. A directory named twice (two globs that overlap, such as
    ``poel-blue-s*`` and ``poel-blue-starts-only-s*``) is read once, so it
    never counts as two seeds. ``exclude``: goals left out of every group
    (:func:`load_run`).
    """
    groups: dict[str, list[dict[str, Any]]] = {}
    seen: set[Path] = set()
    for p in paths:
        if (key := Path(p).resolve()) in seen:
            continue
        seen.add(key)
        run = load_run(p, exclude)
        groups.setdefault(run["label"], []).append(run)
    out: dict[str, list[dict[str, Any]]] = {}
    for label, runs in groups.items():
        configs = [learning_keys(r) for r in runs] if len(runs) > 1 else [{}]
        keys = sorted(set().union(*configs))
        differ = [k for k in keys if len({c.get(k) for c in configs}) > 1]
        for run, cfg in zip(runs, configs, strict=True):
            if differ:
                tag = ", ".join(f"{_short(k)}={cfg.get(k, '-')}" for k in differ)
                run["label"] = f"{label} [{tag}]" if not label.endswith("]") else f"{label[:-1]}; {tag}]"
            out.setdefault(run["label"], []).append(run)
    return out


def write_md_json(markdown: str, rows: Sequence[Any], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` (the table as shown) and ``<stem>.json`` (its rows), for every table ``poel plot`` writes."""
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    md, js = stem.with_name(stem.name + ".md"), stem.with_name(stem.name + ".json")
    md.write_text(markdown + "\n")
    js.write_text(json.dumps(list(rows), indent=2) + "\n")
    return [md, js]


def parse_names(specs: Iterable[str]) -> list[tuple[str, str]]:
    """``["LEXA=docs/results/g/lexa-s*"]`` -> ``[("LEXA", "docs/results/g/lexa-s*")]``, checked."""
    out = []
    for spec in specs:
        name, sep, pattern = spec.partition("=")
        if not sep or not name.strip() or not pattern.strip():
            raise ConfigError(f"--name {spec!r} is not NAME=GLOB",
                              "e.g. --name 'POEL-blue=docs/results/grid/poel-blue-s*' (quote the glob)")
        out.append((name.strip(), pattern.strip()))
    return out


def _matches(path: str, pattern: str) -> bool:
    """A glob with a ``/`` matches the run's path as given; one without, its directory name."""
    path = os.path.normpath(path)
    if "/" in pattern:
        return fnmatch.fnmatchcase(path, os.path.normpath(pattern))
    return fnmatch.fnmatchcase(os.path.basename(path), pattern)


def apply_names(groups: dict[str, list[dict[str, Any]]], names: Sequence[tuple[str, str]]
                ) -> dict[str, list[dict[str, Any]]]:
    """Groups relabelled by ``(NAME, GLOB)`` pairs: a run takes the first NAME whose GLOB matches it.

    Why a check: a name must not pool runs that :func:`collect` kept apart
    (different methods, or one method with different learning settings),
    because the seeds of one group are read as repeats of one condition.
    Runs no glob matches keep their automatic label; a glob that matches
    no run is an error, since it is almost always a typo. Named groups come
    first, in the order of ``names`` (the legend's and the tables' order),
    then the others as they were.
    """
    if not names:
        return groups
    used = [False] * len(names)
    out: dict[str, list[dict[str, Any]]] = {}
    source: dict[str, str] = {}  # new label -> the automatic label it replaces
    for label, runs in groups.items():
        for run in runs:
            new = label
            for i, (name, pattern) in enumerate(names):
                if _matches(run["path"], pattern):
                    new, used[i] = name, True
                    break
            if source.setdefault(new, label) != label:
                raise PoelError(f"--name {new!r} would pool runs of two conditions: {source[new]!r} and {label!r}",
                                "give each condition its own name and narrow the globs: 'poel-blue-s[0-9]' matches "
                                "seed directories only, 'poel-blue-s*' also matches 'poel-blue-starts-only-s0'")
            run["label"] = new
            out.setdefault(new, []).append(run)
    if unused := [f"{n}={g}" for (n, g), u in zip(names, used, strict=True) if not u]:
        raise ConfigError(f"--name matched no run directory: {', '.join(unused)}",
                          "check the glob against the run directories given (a glob without '/' matches the "
                          "directory name)")
    order = {name: i for i, (name, _) in reversed(list(enumerate(names)))}
    return dict(sorted(out.items(), key=lambda kv: order.get(kv[0], len(names))))


def excluded_goals(records: Sequence[Mapping[str, Any]]) -> list[str]:
    """The goals left out of the groups of these runs or table rows (one call leaves out the same for all)."""
    return sorted({g for r in records for g in r.get("excluded_goals", [])})


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return float("nan"), float("nan")
    se = float(arr.std(ddof=1) / np.sqrt(arr.size)) if arr.size > 1 else 0.0
    return float(arr.mean()), se


def final_success(run: dict[str, Any], last: int = 1) -> dict[str, float]:
    """A run's final success per group: the mean of its last ``last`` evaluations (1: the final one alone).

    Why more than one: every evaluation episode of a goal starts from the same
    home pose with the achiever's mean action, so a goal's episodes within one
    evaluation mostly agree and one evaluation is close to one coin flip per
    goal; the next evaluation, 10,000 steps later, often flips it
    (docs/results.md). Averaging the last few evaluations measures where
    training ended rather than where its final checkpoint happened to land.
    """
    if last < 1:
        raise PoelError(f"the final success averages at least 1 evaluation, got {last}", "use --last 1 or more")
    return _last_mean(run["curve"], last)


def final_distance(run: dict[str, Any], last: int = 1) -> dict[str, float]:
    """A run's final distance per group, over the same last ``last`` evaluations; {} when none recorded one."""
    curve = run.get("distance_curve") or []
    final_steps = {step for step, _ in run["curve"][-last:]}
    return _last_mean([p for p in curve if p[0] in final_steps], last)


def _last_mean(curve: Sequence[tuple[int, dict[str, float]]], last: int) -> dict[str, float]:
    points = [cats for _, cats in curve[-last:]]
    keys = set.intersection(*(set(c) for c in points)) if points else set()
    return {k: float(np.mean([c[k] for c in points])) for k in points[-1] if k in keys} if points else {}


def results_table(groups: dict[str, list[dict[str, Any]]], last: int = 1) -> list[dict[str, Any]]:
    """Final success per goal group per method: rows of {method, seeds, group: (mean, se)}.

    ``last``: each run's final success is the mean of its last ``last`` evaluations.
    """
    rows = []
    for label, runs in groups.items():
        finals = [final_success(r, last) for r in runs if r["curve"]]
        row: dict[str, Any] = {"method": label, "seeds": len(finals), "last": last,
                               "excluded_goals": excluded_goals(runs),
                               "steps": max((r["curve"][-1][0] for r in runs if r["curve"]), default=0),
                               "episodes": min((r["eval_episodes"] for r in runs if r["curve"]), default=0)}
        for g in TABLE_GROUPS:
            row[g] = mean_se([f[g] for f in finals if g in f])
        dists = [d for d in (final_distance(r, last) for r in runs if r["curve"]) if d]
        for g in DISTANCE_GROUPS:
            row[f"distance {g}"] = mean_se([d[g] for d in dists if g in d])
        row["distance seeds"] = len(dists)
        for cube in FOCUS_OBJECTS:
            row[f"near {cube}"] = mean_se([r["focus"][f"focus/{cube}/near"] for r in runs
                                           if f"focus/{cube}/near" in r["focus"]])
        rows.append(row)
    return rows


def _columns() -> list[str]:
    return [*TABLE_GROUPS, *(f"near {c}" for c in FOCUS_OBJECTS)]


def _cell(value: tuple[float, float], digits: int) -> str:
    return f"{value[0]:.{digits}f} ± {value[1]:.{digits}f}" if np.isfinite(value[0]) else "-"


def markdown_table(head: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A markdown table: the header, its rule, one line per row of cells (already formatted)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(cells) + " |" for cells in rows])


def table_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Success per goal group (with evaluation episodes per goal), then exploration focus."""
    out = []
    for cols, digits, success in ((list(TABLE_GROUPS), 2, True), ([f"near {c}" for c in FOCUS_OBJECTS], 3, False)):
        head = ["method", "seeds", "steps", *(["episodes/goal"] if success else []), *cols]
        out.append(markdown_table(head, ([r["method"], str(r["seeds"]), str(r["steps"]),
                                          *([str(r["episodes"])] if success else []),
                                          *(_cell(r[c], digits) for c in cols)] for r in rows)))
    if any(np.isfinite(r.get(f"distance {g}", (np.nan,))[0]) for r in rows for g in DISTANCE_GROUPS):
        table = markdown_table(["method", "seeds", *DISTANCE_GROUPS],
                               ([r["method"], str(r["distance seeds"]),
                                 *(_cell(r[f"distance {g}"], 3) for g in DISTANCE_GROUPS)] for r in rows))
        out += [table, DISTANCE_NOTE]
    if left_out := excluded_goals(rows):
        out.insert(1, f"Goals left out of every group: {', '.join(left_out)}.")
    last = max((r.get("last", 1) for r in rows), default=1)
    if last > 1:  # say what "final" means when it is not the final evaluation alone
        out.insert(1, f"Success: each run's mean over its last {last} evaluations, then mean ± standard error "
                      "over seeds.")
    return "\n\n".join(out)


def table_csv(rows: Sequence[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["method", "seeds", "steps", "episodes"] + [f"{g} {s}" for g in _columns() for s in ("mean", "se")])
    for r in rows:
        w.writerow([r["method"], r["seeds"], r["steps"], r["episodes"]]
                   + [f"{x:.4f}" for g in _columns() for x in r[g]])
    return buf.getvalue()


def write_tables(rows: Sequence[dict[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md``, ``<stem>.csv`` and ``<stem>.json``."""
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    files = [stem.with_suffix(".md"), stem.with_suffix(".csv"), stem.with_suffix(".json")]
    files[0].write_text(table_markdown(rows) + "\n")
    files[1].write_text(table_csv(rows))
    files[2].write_text(json.dumps([{k: (list(v) if isinstance(v, tuple) else v) for k, v in r.items()}
                                    for r in rows], indent=2))
    return files
