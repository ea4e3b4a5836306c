"""``poel report``: one static HTML page of a run or of a grid of runs.

The page needs no server and no other file: figures, goal images, final
frames and videos are embedded as base64 ``data:`` URLs, so it can be mailed
or attached as it is. It shows

- the learning curves (Figure 2) and the exploration-focus bars, drawn by
  :mod:`poel_trainer.experiment.plots` from the same data as ``poel plot``;
- success per goal group (mean ± standard error over seeds), as in
  ``results.md``;
- per goal: the goal image, and per method the final success (mean over
  seeds of the last evaluation) and the final frame of a recorded episode;
- the recorded videos.

Input: a run directory (``poel run``'s ``--logdir``) or a directory whose
subdirectories are runs (a grid's ``--root`` or an export such as
``docs/results/grid-cpu-100k``). Media of a run come from
``RUN/videos/`` (``poel eval RUN --video RUN/videos``), else from its
newest evaluation during training (``RUN/media/step_*``); an exported run
has neither, and its goal images are rendered by the run's simulator.
"""

from __future__ import annotations

import base64
import html
import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import ConfigError, PoelError
from poel_core.task import DEFAULT_TASK, get_task

from . import video

GOAL_IMAGE_SIZE = 96

_CSS = """
body { font-family: sans-serif; margin: 24px auto; max-width: 1250px; color: #222; background: #fff; }
h1 { font-size: 22px; } h2 { font-size: 18px; margin-top: 28px; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: center; }
th { background: #f0f0f0; }
figure { margin: 8px 0; } figure img { max-width: 100%; }
figcaption { font-size: 12px; color: #555; }
img.px { image-rendering: pixelated; width: 96px; height: 96px; display: block; margin: auto; }
.videos { display: flex; flex-wrap: wrap; gap: 10px; }
.videos figure { width: 272px; }
.videos video, .videos img { width: 272px; }
.ok { color: #146e32; font-weight: bold; } .no { color: #b41e1e; }
.note { font-size: 12px; color: #666; }
"""


def find_runs(path: str | Path) -> list[Path]:
    """The run directories of ``path``: itself when it is a run, else its subdirectories that are runs."""
    p = Path(path)
    if (p / "run.json").exists():
        return [p]
    runs = sorted(d for d in p.iterdir() if (d / "run.json").exists()) if p.is_dir() else []
    if not runs:
        raise PoelError(f"{p} is neither a run directory nor a directory of runs (no run.json in it or below it)",
                        "pass a 'poel run' --logdir, a grid root or an export such as docs/results/grid-cpu-100k")
    return runs


def run_media(run: Path, videos: str | Path | None = None) -> dict[str, Any] | None:
    """A run's recorded media: ``videos`` when given, else ``RUN/videos/``, else its newest training evaluation."""
    if videos is not None:
        found = video.load(videos)
        if found is None:
            raise ConfigError(f"--videos {videos} holds no {video.MANIFEST}",
                              "pass a directory written by 'poel eval RUN --video DIR'")
        return found
    return video.load(run / "videos") or video.latest_training_media(run)


def final_goals(run: Path) -> tuple[int | None, dict[str, float]]:
    """Step and per-goal success of the run's last evaluation during training (empty when it has none)."""
    files = sorted((run / "eval").glob("step_*.json")) if (run / "eval").is_dir() else []
    if not files:
        return None, {}
    data = json.loads(files[-1].read_text())
    return int(data["step"]), {k: float(v) for k, v in data.get("goals", {}).items()}


def _data_url(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _png_url(rgb: np.ndarray) -> str:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.asarray(rgb, dtype=np.uint8)).save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def rendered_goal_images(sim_name: str, names: Sequence[str], task_name: str = DEFAULT_TASK) -> dict[str, str]:
    """Goal name -> PNG data URL rendered by the simulator ``sim_name`` on the task's scene ({} when it cannot)."""
    from poel_core.registry import get_registry

    try:
        task = get_task(task_name)
        sim = get_registry().create("simulator", sim_name, scene=task.scene)
    except PoelError:
        return {}
    try:
        goals = tuple(g for g in task.goals(sim.scene) if g.name in set(names))
        return {k: _png_url(v) for k, v in task.goal_images(sim, goals, GOAL_IMAGE_SIZE).items()}
    finally:
        sim.close()


def _figures(groups: dict[str, list[dict[str, Any]]]) -> tuple[str, str]:
    from ..experiment.plots import figure2, focus_plot

    with tempfile.TemporaryDirectory(prefix="poel-report-") as tmp:
        curves = figure2(groups, Path(tmp) / "figure2.png")
        focus = focus_plot(groups, Path(tmp) / "focus.png")
        return _data_url(curves, "image/png"), _data_url(focus, "image/png")


def _cell(value: tuple[float, float], digits: int) -> str:
    mean, se = value
    return f"{mean:.{digits}f} ± {se:.{digits}f}" if np.isfinite(mean) else "-"


def _groups_table(rows: Sequence[dict[str, Any]]) -> str:
    from ..experiment.results import FOCUS_OBJECTS, TABLE_GROUPS

    cols = [*TABLE_GROUPS, *(f"near {c}" for c in FOCUS_OBJECTS)]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in ["method", "seeds", "steps", "episodes/goal", *cols])
    body = []
    for r in rows:
        cells = [html.escape(r["method"]), r["seeds"], r["steps"], r["episodes"]]
        cells += [_cell(r[c], 3 if c.startswith("near ") else 2) for c in cols]
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    return f'<table id="groups"><tr>{head}</tr>{"".join(body)}</table>'


def _agreement_table(rows: Sequence[dict[str, Any]]) -> str:
    """Per method and goal category: the (goal, evaluation) cells whose episodes agree or split."""
    from ..experiment.agreement import COLUMNS, NOTE, cells

    if not rows:
        return '<p class="note">No evaluation with two or more episodes per goal.</p>'
    head = "".join(f"<th>{html.escape(c)}</th>" for c in COLUMNS)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells(r)) + "</tr>" for r in rows)
    return f'<p class="note">{html.escape(NOTE)}</p><table id="agreement"><tr>{head}</tr>{body}</table>'


def _success_td(value: float | None) -> str:
    if value is None:
        return '<td class="success">-</td>'
    shade = f"rgba({int(200 * (1 - value))}, {int(170 * value + 30)}, 60, 0.25)"
    return f'<td class="success" style="background:{shade}">{value:.2f}</td>'


def _goals_table(labels: Sequence[str], per_goal: dict[str, dict[str, float]], goal_urls: dict[str, str],
                 finals: dict[str, dict[str, str]], task_name: str = DEFAULT_TASK) -> str:
    head = "<th>goal</th><th>category</th><th>goal image</th>"
    head += "".join(f"<th>{html.escape(label)}<br>success</th><th>{html.escape(label)}<br>final frame</th>"
                    for label in labels)
    body = []
    for goal in get_task(task_name).goals():
        row = [f"<td>{html.escape(goal.name)}</td>", f"<td>{html.escape(goal.category)}</td>"]
        url = goal_urls.get(goal.name)
        row.append(f'<td><img class="px goal" alt="goal {goal.name}" src="{url}"></td>' if url else "<td>-</td>")
        for label in labels:
            row.append(_success_td(per_goal[label].get(goal.name)))
            frame = finals.get(label, {}).get(goal.name)
            row.append(f'<td><img class="px final" alt="final frame {goal.name}" src="{frame}"></td>'
                       if frame else "<td>-</td>")
        body.append("<tr>" + "".join(row) + "</tr>")
    return f'<table id="goals"><tr>{head}</tr>{"".join(body)}</table>'


def _videos_section(media: Sequence[tuple[str, dict[str, Any]]]) -> str:
    items = []
    for label, m in media:
        d = Path(m["dir"])
        where = f"{m.get('checkpoint', '')} step {m.get('step', '?')}".strip()
        for ep in m["episodes"]:
            if not ep.get("video") or not (d / ep["video"]).exists():
                continue
            path = d / ep["video"]
            poster = _data_url(d / ep["final_frame"], "image/png")
            if path.suffix == ".gif":
                tag = f'<img alt="video {ep["goal"]}" src="{_data_url(path, "image/gif")}">'
            else:
                tag = (f'<video controls muted loop autoplay playsinline poster="{poster}" '
                       f'src="{_data_url(path, "video/mp4")}"></video>')
            outcome = '<span class="ok">success</span>' if ep["success"] else '<span class="no">failed</span>'
            items.append(f"<figure>{tag}<figcaption>{html.escape(label)}: {html.escape(ep['goal'])} "
                         f"episode {ep['episode']} ({html.escape(where)}): {outcome}</figcaption></figure>")
    if not items:
        return ('<p class="note">No videos recorded: run <code>poel eval RUN --video RUN/videos</code> '
                "(an exported run has no checkpoint to film).</p>")
    return f'<div class="videos">{"".join(items)}</div>'


def build(path: str | Path, videos: str | Path | None = None) -> str:
    """The report page of ``path`` (a run or a directory of runs) as one HTML string."""
    from ..experiment.agreement import agreement_rows
    from ..experiment.results import collect, results_table

    runs = find_runs(path)
    if videos is not None and len(runs) > 1:
        raise ConfigError("--videos belongs to one run, but the report covers several",
                          "give a single run directory with --videos, or put each run's videos in RUN/videos")
    groups = collect(runs)
    if not any(r["curve"] for g in groups.values() for r in g):
        raise PoelError(f"{path} has no evaluation yet (no eval/step_*.json)",
                        "let the run reach its first evaluation (run.eval_every, or its end)")
    curves_url, focus_url = _figures(groups)
    labels = list(groups)
    per_goal: dict[str, dict[str, float]] = {}
    finals: dict[str, dict[str, str]] = {}
    goal_urls: dict[str, str] = {}
    media_list: list[tuple[str, dict[str, Any]]] = []
    meta_rows = []
    for label, members in groups.items():
        values: dict[str, list[float]] = {}
        for r in members:
            run = Path(r["path"])
            step, goals = final_goals(run)
            for k, v in goals.items():
                values.setdefault(k, []).append(v)
            m = run_media(run, videos)
            meta = json.loads((run / "run.json").read_text())
            meta_rows.append((label, run, meta, step, m))
            if m is None:
                continue
            media_list.append((f"{label} s{r['seed']}", m))
            d = Path(m["dir"])
            for ep in m["episodes"]:
                goal_urls.setdefault(ep["goal"], _data_url(d / ep["goal_image"], "image/png"))
                if ep["episode"] == 0:
                    finals.setdefault(label, {}).setdefault(ep["goal"], _data_url(d / ep["final_frame"], "image/png"))
        per_goal[label] = {k: float(np.mean(v)) for k, v in values.items()}
    task = meta_rows[0][2].get("task", DEFAULT_TASK)  # the goals of the (first) run's task; none recorded: tabletop
    missing = [g.name for g in get_task(task).goals() if g.name not in goal_urls]
    if missing:
        goal_urls |= rendered_goal_images(meta_rows[0][2].get("sim", "pybullet"), missing, task)
    title = f"POEL report: {Path(path).resolve().name}"
    runs_html = "".join(
        f"<tr><td>{html.escape(label)}</td><td>{meta.get('seed')}</td><td>{html.escape(str(meta.get('sim')))}</td>"
        f"<td>{html.escape(str(meta.get('agent')))}</td><td>{step if step is not None else '-'}</td>"
        f"<td>{html.escape(str(run))}</td><td>{html.escape(_media_note(m))}</td></tr>"
        for label, run, meta, step, m in meta_rows)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title><style>{_CSS}</style></head>
<body>
<h1>{html.escape(title)}</h1>
<table id="runs"><tr><th>method</th><th>seed</th><th>sim</th><th>agent</th><th>last evaluation</th><th>run</th>
<th>media</th></tr>{runs_html}</table>
<h2>Learning curves</h2>
<figure id="curves"><img alt="success vs env steps" src="{curves_url}"><figcaption>Success vs env steps per goal
category (mean and standard error over seeds; solid: the purpose cube's goals, dashed: the other cube's).
</figcaption></figure>
<h2>Exploration focus</h2>
<figure id="focus"><img alt="explorer focus" src="{focus_url}"><figcaption>Fraction of explorer steps with the end
effector within 15 cm of each cube.</figcaption></figure>
<h2>Success per goal group</h2>
{_groups_table(results_table(groups))}
<h2>Do a goal's evaluation episodes agree?</h2>
{_agreement_table(agreement_rows(groups))}
<h2>Success per goal</h2>
<p class="note">Final success of the last evaluation during training (mean over seeds); the final frame is that of
the first recorded episode of the goal.</p>
{_goals_table(labels, per_goal, goal_urls, finals, task)}
<h2>Videos</h2>
<section id="videos">{_videos_section(media_list)}</section>
</body></html>
"""


def _media_note(m: dict[str, Any] | None) -> str:
    if m is None:
        return "none recorded"
    n = sum(1 for ep in m["episodes"] if ep.get("video"))
    return f"{Path(m['dir']).name}: {len(m['episodes'])} episodes, {n} videos"


def write(path: str | Path, out: str | Path, videos: str | Path | None = None) -> Path:
    """Build the report of ``path`` and write it to ``out`` (through a temporary file)."""
    target = Path(out)
    if target.is_dir():
        raise ConfigError(f"-o {target} is a directory", "give a file name, e.g. -o report.html")
    tmp = target.with_name(".tmp_" + target.name)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)  # a bad -o fails before any work
        tmp.write_text("", encoding="utf-8")
        tmp.write_text(build(path, videos), encoding="utf-8")
        os.replace(tmp, target)
    except OSError as exc:
        raise ConfigError(f"cannot write {str(target)!r}: {exc.strerror or exc}", "choose a writable -o path") from None
    finally:
        tmp.unlink(missing_ok=True)
    return target
