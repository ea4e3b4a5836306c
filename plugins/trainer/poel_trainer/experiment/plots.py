"""The paper's Figure 2 (success vs env steps per goal category) and an exploration-focus plot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

#: The paper's three panels (one per cube goal category), then posture.
CATEGORIES = ("reaching", "pushing", "pick_place")
TITLES = {"reaching": "reaching", "pushing": "pushing", "pick_place": "pick & place", "posture": "posture"}


def _curve(runs: list[dict[str, Any]], key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps, mean and standard error across seeds (steps present in every run)."""
    per_run = [{s: c.get(key) for s, c in r["curve"] if key in c} for r in runs]
    common = sorted(set.intersection(*[set(p) for p in per_run])) if per_run else []
    if not common:
        return np.array([]), np.array([]), np.array([])
    vals = np.array([[p[s] for s in common] for p in per_run])  # (seeds, points)
    se = vals.std(0, ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else np.zeros(len(common))
    return np.array(common), vals.mean(0), se


def _line(ax: Any, runs: list[dict[str, Any]], key: str, colour: Any, style: str, label: str | None) -> bool:
    """Mean over seeds with a standard-error band; False when no run evaluated ``key``."""
    x, m, se = _curve(runs, key)
    if not x.size:
        return False
    ax.plot(x, m, style, marker="o", ms=3, color=colour, label=label)
    ax.fill_between(x, m - se, m + se, alpha=0.15, color=colour)
    return True


def panels(groups: dict[str, list[dict[str, Any]]]) -> tuple[list[str], dict[tuple[str, str], list[tuple]]]:
    """Figure 2's layout: the purpose colour of each row, and per (row, column) the lines to draw.

    One row per purpose colour among the runs (``blue`` for "learn to
    manipulate blue objects"), columns reaching, pushing, pick & place and
    posture. A row holds the methods with that purpose and every method
    without one (LEXA, ALAN*); each line is ``(label, group key, style)``,
    style ``-`` for the goals of the purpose cube and ``--`` for those of the
    other cube. Without purpose runs there is one row, solid for the first
    cube colour.
    """
    from .compare import goal_colours, purpose_colours

    colours = goal_colours(groups) or ["blue", "green"]
    purposes = purpose_colours([r for runs in groups.values() for r in runs]) or [colours[0]]
    lines: dict[tuple[str, str], list[tuple]] = {}
    for purpose in purposes:
        others = [c for c in colours if c != purpose]
        shown = [label for label, runs in groups.items()
                 if purpose in purpose_colours(runs) or not purpose_colours(runs)]
        for category in (*CATEGORIES, "posture"):
            if category == "posture":
                keys = [("posture", "-")]
            else:
                keys = [(f"{category}/{purpose}", "-")] + [(f"{category}/{o}", "--") for o in others]
            lines[(purpose, category)] = [(label, key, style) for label in shown for key, style in keys]
    return purposes, lines


def purpose_changes(groups: dict[str, list[dict[str, Any]]]) -> dict[str, list[int]]:
    """Per group, the env steps at which one of its runs changed purpose (from each run's ``purpose.json``)."""
    from ..purpose_run import changes

    marks = {label: sorted({c["step"] for r in runs for c in changes(r["path"])}) for label, runs in groups.items()}
    return {label: steps for label, steps in marks.items() if steps}


def figure2(groups: dict[str, list[dict[str, Any]]], out: str | Path) -> Path:
    """The paper's Figure 2: success vs env steps, mean and standard error over seeds (layout: :func:`panels`).

    Solid and dashed lines of one method share its colour, so a purpose's
    gain on its cube and its cost on the other cube read off the same panel.
    A purpose changed during a run (``poel run --resume --purpose ...``) is
    a dotted vertical line in the method's colour at the step it took effect.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from .compare import goal_colours, purpose_colours

    purposes, lines = panels(groups)
    solid = "purpose cube" if purpose_colours([r for v in groups.values() for r in v]) else f"{purposes[0]} cube"
    colours = goal_colours(groups) or ["blue", "green"]
    palette = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    method_colour = {label: palette[i % len(palette)] for i, label in enumerate(groups)}
    columns = (*CATEGORIES, "posture")
    fig, axes = plt.subplots(len(purposes), len(columns), figsize=(3.3 * len(columns), 2.9 * len(purposes) + 0.6),
                             sharex=True, sharey=True, squeeze=False)
    drawn: set[str] = set()
    marks = purpose_changes(groups)
    for row, purpose in enumerate(purposes):
        others = [c for c in colours if c != purpose]
        for col, category in enumerate(columns):
            ax = axes[row, col]
            for label, key, style in lines[(purpose, category)]:
                if _line(ax, groups[label], key, method_colour[label], style, None):
                    drawn.add(label)
            title = TITLES[category]
            if category != "posture":
                title += f": {purpose} cube" + (f" (dashed: {', '.join(others)})" if others else "")
            for label, steps in marks.items():
                for step in steps:
                    ax.axvline(step, color=method_colour[label], ls=":", lw=1.2)
            ax.set_title(title, fontsize=9)
            ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
        axes[row, 0].set_ylabel(f"success\n(purpose: {purpose})" if len(purposes) > 1 else "success")
    for ax in axes[-1]:
        ax.set_xlabel("env steps")
    handles = [Line2D([], [], color=method_colour[label], label=f"{label} (n={len(groups[label])})")
               for label in groups if label in drawn]
    handles += [Line2D([], [], color="0.3", ls="-", label=solid),
                Line2D([], [], color="0.3", ls="--", label="other cube")]
    if marks:
        handles.append(Line2D([], [], color="0.3", ls=":", label="purpose changed"))
    from .results import excluded_goals

    if left_out := excluded_goals([r for v in groups.values() for r in v]):
        handles.append(Line2D([], [], color="none", label=f"left out: {', '.join(left_out)}"))
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 6), frameon=False, fontsize=8)
    fig.tight_layout(rect=(0, 0.1 if len(purposes) == 1 else 0.06, 1, 1))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def focus_plot(groups: dict[str, list[dict[str, Any]]], out: str | Path) -> Path:
    """Fraction of explorer steps with the end effector within 15 cm of each cube, per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cubes = ("red_cube", "green_cube", "blue_cube")
    fig, ax = plt.subplots(figsize=(7, 3.8))
    width = 0.8 / max(len(groups), 1)
    for i, (label, runs) in enumerate(groups.items()):
        means = [np.mean([r["focus"].get(f"focus/{c}/near", np.nan) for r in runs]) for c in cubes]
        ax.bar(np.arange(len(cubes)) + i * width, means, width, label=label)
    ax.set_xticks(np.arange(len(cubes)) + width * (len(groups) - 1) / 2, [c.replace("_", " ") for c in cubes])
    ax.set_ylabel("explorer steps near (<= 15 cm)")
    if groups:  # a grid with no complete run yet has nothing to name
        ax.legend(frameon=False, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
