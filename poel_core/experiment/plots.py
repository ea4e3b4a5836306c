"""The paper's Figure 2 layout (success vs env steps) and an exploration-focus plot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

PANELS = (("reaching", "blue"), ("pushing", "blue"), ("pick_place", "blue"),
          ("reaching", "green"), ("pushing", "green"), ("pick_place", "green"))


def _curve(runs: list[dict[str, Any]], key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps, mean and standard error across seeds (steps present in every run)."""
    per_run = [{s: c.get(key) for s, c in r["curve"] if key in c} for r in runs]
    common = sorted(set.intersection(*[set(p) for p in per_run])) if per_run else []
    if not common:
        return np.array([]), np.array([]), np.array([])
    vals = np.array([[p[s] for s in common] for p in per_run])  # (seeds, points)
    se = vals.std(0, ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else np.zeros(len(common))
    return np.array(common), vals.mean(0), se


def figure2(groups: dict[str, list[dict[str, Any]]], out: str | Path) -> Path:
    """2 x 3 panels (blue / green x reaching, pushing, pick-and-place); one line per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True, sharey=True)
    for ax, (cat, colour) in zip(axes.flat, PANELS, strict=True):
        for label, runs in groups.items():
            x, m, se = _curve(runs, f"{cat}/{colour}")
            if x.size:
                (line,) = ax.plot(x, m, marker="o", ms=3, label=f"{label} (n={len(runs)})")
                ax.fill_between(x, m - se, m + se, alpha=0.2, color=line.get_color())
        ax.set_title(f"{cat.replace('_', ' & ')} - {colour}")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("env steps")
    for ax in axes[:, 0]:
        ax.set_ylabel("success")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    for ax in axes.flat:
        if ax.get_legend_handles_labels()[0]:
            handles, labels = ax.get_legend_handles_labels()
            break
    fig.legend(handles, labels, loc="lower center", ncol=max(1, len(labels)), frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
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
    ax.legend(frameon=False, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
