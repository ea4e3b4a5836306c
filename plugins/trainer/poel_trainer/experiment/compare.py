"""The report's numbers: each method's final success minus a baseline's, with a bootstrap CI over seeds.

The paper's claim is about the goals of the purpose cube: POEL with "learn to
manipulate blue objects" should beat LEXA on reaching, pushing and
pick-and-place of the blue cube. For each method and each such group this
module gives the difference of mean final success (method - baseline) and a
95% percentile-bootstrap confidence interval: the seeds of each method are
resampled independently, with replacement, 10,000 times, with a fixed RNG
seed per comparison, so the numbers are the same on every machine and do
not depend on which other methods are in the table.

A run's final success in a group is the group's mean over its goals'
per-goal means (each goal's mean over ``run.eval_episodes`` episodes), as
:func:`poel_trainer.experiment.results.eval_groups` computes it. Methods
without a purpose (ALAN*) are compared on the purpose groups of the purpose
methods present, so every row of the paper's claim has its ALAN* row too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import PoelError

from .results import excluded_goals, final_success, learning_keys, markdown_table, write_md_json

#: The goal categories that belong to one cube (posture belongs to none).
PURPOSE_CATEGORIES = ("reaching", "pushing", "pick_place")

#: Resamples and RNG seed of the bootstrap (fixed, so the report is reproducible).
RESAMPLES = 10_000
RNG_SEED = 0


def purpose_colours(runs: Sequence[dict[str, Any]]) -> list[str]:
    """Colours of the cubes the runs' purpose selected (``blue_cube`` -> ``blue``), in order."""
    out: list[str] = []
    for run in runs:
        for name in run.get("relevant", []):
            colour = name.removesuffix("_cube")
            if name.endswith("_cube") and colour not in out:
                out.append(colour)
    return out


def goal_colours(groups: dict[str, list[dict[str, Any]]]) -> list[str]:
    """Colours that have cube goals in the runs' evaluations (``reaching/blue`` -> ``blue``)."""
    found = {key.split("/")[1] for runs in groups.values() for r in runs for _, cats in r["curve"] for key in cats
             if "/" in key and key.split("/")[0] in PURPOSE_CATEGORIES}
    return sorted(found)


def final_values(runs: Sequence[dict[str, Any]], group: str, last: int = 1) -> list[float]:
    """Final success in ``group`` of every run that evaluated it (one value per seed; see ``final_success``)."""
    finals = [final_success(r, last) for r in runs if r["curve"]]
    return [f[group] for f in finals if group in f]


def bootstrap_difference(a: Sequence[float], b: Sequence[float], resamples: int = RESAMPLES,
                         seed: int = RNG_SEED, level: float = 0.95) -> tuple[float, float, float]:
    """mean(a) - mean(b) and its percentile-bootstrap CI, resampling ``a`` and ``b`` independently."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0:
        raise ValueError("both samples need at least one value")
    rng = np.random.default_rng(seed)
    mx = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(1)
    my = y[rng.integers(0, y.size, size=(resamples, y.size))].mean(1)
    tail = (1 - level) / 2 * 100
    low, high = np.percentile(mx - my, [tail, 100 - tail])
    return float(x.mean() - y.mean()), float(low), float(high)


def _baselines(groups: dict[str, list[dict[str, Any]]], baseline: str) -> Callable[[str], str | None]:
    """For each group label, the label of the baseline group it is held against (None: no such group).

    ``baseline`` is a label (``poel [blue_cube]``) or a method name (``lexa``). When the method name
    matches several groups (a sweep: ``lexa [achiever.object_weight=1]`` and ``lexa
    [achiever.object_weight=3]``), each group is held against the baseline group trained with the same
    values of the keys in which those baseline groups differ, so a sweep compares the methods within
    each setting and never across two; a group trained with none of them is left out.
    """
    if baseline in groups:
        return lambda label: baseline
    matches = [label for label, runs in groups.items() if runs and runs[0].get("method") == baseline]
    if not matches:
        raise PoelError(f"no runs of the baseline {baseline!r} among the runs ({', '.join(groups) or 'none'})",
                        f"pass {baseline}'s run directories too, or compare with one of: {', '.join(groups)}")
    if len(matches) == 1:
        return lambda label: matches[0]
    settings = {m: learning_keys(groups[m][0]) for m in matches}
    keys = sorted(set().union(*settings.values()))
    differ = [k for k in keys if len({settings[m].get(k) for m in matches}) > 1]
    by_setting = {tuple(settings[m].get(k) for k in differ): m for m in matches}
    others = [label for label in groups if label not in matches]
    paired = {label: by_setting.get(tuple(learning_keys(groups[label][0]).get(k) for k in differ))
              for label in others if groups[label]}
    if len(by_setting) < len(matches) or not any(paired.values()):
        raise PoelError(f"baseline {baseline!r} matches several methods: {', '.join(matches)}, and no other "
                        "group shares the settings of one of them",
                        "give the full label, e.g. --compare 'poel [blue_cube]'")
    return paired.get


def compare(groups: dict[str, list[dict[str, Any]]], baseline: str = "lexa", resamples: int = RESAMPLES,
            seed: int = RNG_SEED, last: int = 1) -> list[dict[str, Any]]:
    """One row per (method, purpose group): the difference to ``baseline`` in final success, with its CI.

    Each row names its baseline group (``baseline``): one for every row, or, in a sweep, the baseline
    group of the row's own setting (see :func:`_baselines`).

    ``last``: a run's final success is the mean of its last ``last`` evaluations.
    """
    base_of = _baselines(groups, baseline)
    shared = purpose_colours([r for runs in groups.values() for r in runs]) or goal_colours(groups)
    rows = []
    for label, runs in groups.items():
        base = base_of(label)
        if base is None or label == base:
            continue
        own = purpose_colours(runs)
        for colour in own or shared:
            for category in PURPOSE_CATEGORIES:
                group = f"{category}/{colour}"
                a, b = final_values(runs, group, last), final_values(groups[base], group, last)
                if not a or not b:
                    continue
                diff, low, high = bootstrap_difference(a, b, resamples, seed)
                enough = len(a) > 1 and len(b) > 1
                rows.append({"method": label, "baseline": base, "group": group, "purpose": bool(own),
                             "seeds": len(a), "baseline_seeds": len(b), "mean": float(np.mean(a)),
                             "baseline_mean": float(np.mean(b)), "difference": diff, "ci_low": low,
                             "ci_high": high, "excludes_zero": (low > 0 or high < 0) if enough else None,
                             "resamples": resamples, "rng_seed": seed, "last": last,
                             "excluded_goals": excluded_goals(runs)})
    return rows


def compare_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The comparison as a markdown table, with how the interval was made."""
    if not rows:
        return "no method shares an evaluated purpose group with the baseline"
    bases = list(dict.fromkeys(r["baseline"] for r in rows))
    base = bases[0] if len(bases) == 1 else "baseline"  # a sweep: each row's own baseline, in a column
    head = ["method", "group", "seeds", "success", f"{base} seeds", f"{base} success", f"difference - {base}",
            "95% CI", "CI excludes 0"]
    cells = [[r["method"], r["group"], str(r["seeds"]), f"{r['mean']:.2f}", str(r["baseline_seeds"]),
              f"{r['baseline_mean']:.2f}", f"{r['difference']:+.2f}", f"[{r['ci_low']:+.2f}, {r['ci_high']:+.2f}]",
              "n < 2" if r["excludes_zero"] is None else ("yes" if r["excludes_zero"] else "no")] for r in rows]
    if len(bases) > 1:
        head.insert(4, "baseline")
        for r, row in zip(rows, cells, strict=True):
            row.insert(4, r["baseline"])
    last = rows[0].get("last", 1)
    which = "final evaluation" if last == 1 else f"mean of the last {last} evaluations"
    note = (f"Final success ({which}; mean over goals of each goal's mean over its evaluation episodes); "
            f"95% percentile bootstrap over seeds, each method's seeds resampled independently, {rows[0]['resamples']} "
            f"resamples, RNG seed {rows[0]['rng_seed']}. 'n < 2': a side with one seed has no spread to resample.")
    if left_out := excluded_goals(rows):
        note += f" Goals left out of every group: {', '.join(left_out)}."
    return markdown_table(head, cells) + "\n\n" + note


def write_compare(rows: Sequence[dict[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    return write_md_json(compare_markdown(rows), rows, out_stem)
