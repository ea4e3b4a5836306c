"""``poel experiment`` (a grid of runs on Ray), ``poel plot`` (figures and tables from run directories),
``poel export`` (a run's results, without replay or checkpoints, as files to commit) and ``poel diagnose``
(what a run's replay says about its purpose labels and focus).

A grid finished across several sessions: give the same ``--export DIR``
(e.g. ``docs/results/<grid-name>``) on every ``poel experiment`` call. A run
whose export holds an evaluation at its final step is skipped; a run whose
live directory (under ``--root``) holds a checkpoint is resumed; each run
that finishes is exported to ``DIR/<run name>`` at once, and the tables and
figures are written to ``DIR`` from the exported results of the whole grid:
every complete run that ``DIR/grid.json``, the grid's ledger, records from
this call and the earlier ones (see :mod:`..experiment.ledger`). Commit ``DIR``.
A run cut short without a live checkpoint (a fresh clone) starts again.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from poel_core.cli import output
from poel_core.errors import ConfigError
from poel_core.registry import Command
from poel_core.task import DEFAULT_TASK, get_task

if TYPE_CHECKING:
    from ..experiment.grid import GridRun


def commands() -> list[Command]:
    return [
        Command("experiment", "run the paper's comparison grid as Ray tasks, then tables and plots",
                _exp_args, _experiment, "trainer"),
        Command("plot", "Figure-2 style success curves, a focus plot and a results table from run directories",
                _plot_args, _plot, "trainer"),
        Command("export", "copy runs' results (run.json, purpose, evaluations, downsampled metrics) to a directory",
                _export_args, _export, "trainer"),
        Command("diagnose", "how often the purpose labels fire in a run's replay, and where its explorer spends "
                "its time", _diagnose_args, _diagnose, "trainer"),
    ]


def _exp_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--grid", default="paper", help="grid name (default: paper)")
    p.add_argument("--root", default=None, help="directory for the runs (default: runs/<grid>-<config>)")
    p.add_argument("--sim", default="pybullet")
    p.add_argument("--task", default=None, help=f"task backend of every run (default: {DEFAULT_TASK}, or the task a "
                   "resumed run recorded)")
    p.add_argument("--agent", default="lexa")
    p.add_argument("--config", default="cpu", help="agent preset (default: cpu)")
    p.add_argument("--steps", type=int, default=None, help="env steps per run (default: the preset's)")
    p.add_argument("--seeds", type=int, default=3, help="seeds per method (default: 3)")
    p.add_argument("--lexa-seeds", type=int, default=9, help="seeds for LEXA (default: 9)")
    p.add_argument("--only", default="", help="comma-separated entries: poel-blue, poel-green, alan, lexa, "
                   "poel-blue-rewards-only, poel-blue-starts-only")
    p.add_argument("--ablations", action="store_true",
                   help="also run POEL's ablations (poel-blue-rewards-only, poel-blue-starts-only)")
    p.add_argument("--detector", default="oracle")
    p.add_argument("--interpreter", default="rule")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override or backend option (sim.KEY, detector.KEY, interpreter.KEY) for every run; "
                        "agent.explorer.reward_options.TERM.KEY only for the methods that use TERM")
    p.add_argument("--sweep", action="append", default=[], metavar="KEY=V1,V2",
                   help="run every entry once per value (repeatable: every combination), e.g. "
                        "--sweep agent.achiever.object_weight=1,3; each method is compared with the LEXA of its "
                        "own values")
    p.add_argument("--ray-address", default=None, help="a Ray cluster address (default: local Ray)")
    p.add_argument("--parallel", type=int, default=1, help="runs at once on local Ray (default: 1)")
    p.add_argument("--threads", type=int, default=2, help="torch threads per run (default: 2)")
    p.add_argument("--device", default="cpu", help="cpu or cuda, for every run (default: cpu)")
    p.add_argument("--export", default=None, metavar="DIR",
                   help="results directory to commit, e.g. docs/results/<grid-name>: runs complete there are "
                   "skipped, finished runs are exported there, tables and figures are written there; "
                   "give the same DIR on every call")
    p.add_argument("--diagnostics", action="store_true",
                   help="with --export: as each run finishes, also write its diagnose.json, probe.json, "
                   "eval-final.json (3 episodes per goal from home) and eval-start-<cube>.json (3 from near each "
                   "cube) into its export")
    p.add_argument("--last", type=int, default=1, metavar="K",
                   help="a run's final success is the mean of its last K evaluations (default: 1, the final one)")
    p.add_argument("--dry-run", action="store_true", help="list the runs and whether each is complete")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def _experiment(args: argparse.Namespace) -> int:
    from ..experiment import GRIDS
    from ..experiment.compare import compare, compare_markdown, write_compare
    from ..experiment.diagnostics import measure
    from ..experiment.export import export_run
    from ..experiment.grid import export_dir
    from ..experiment.ledger import grid_results, record
    from ..experiment.ledger import read as read_ledger
    from ..experiment.plots import figure2, focus_plot
    from ..experiment.ray_runner import RUNNING_ELSEWHERE, run_grid
    from ..experiment.results import collect, results_table, table_markdown, write_tables
    from ..experiment.sweep import parse_sweep

    if args.grid not in GRIDS:
        raise ConfigError(f"unknown grid {args.grid!r}", f"choose one of: {', '.join(GRIDS)}")
    if args.diagnostics and args.export is None:
        raise ConfigError("--diagnostics writes into the runs' exports", "add --export DIR")
    if args.seeds < 1 or args.lexa_seeds < 0:
        raise ConfigError("--seeds must be >= 1 and --lexa-seeds >= 0", "e.g. --seeds 3 --lexa-seeds 9")
    root = args.root or f"runs/{args.grid}-{args.config}"
    only = [o.strip() for o in args.only.split(",") if o.strip()]
    sweep = parse_sweep(args.sweep, args.set)
    runs = GRIDS[args.grid](root, sim=args.sim, preset=args.config, steps=args.steps, seeds=args.seeds,
                            lexa_seeds=args.lexa_seeds, only=only, overrides=args.set, detector=args.detector,
                            interpreter=args.interpreter, agent=args.agent, device=args.device,
                            ablations=args.ablations, sweep=sweep)
    get_task(args.task or DEFAULT_TASK)  # an unknown --task fails here, naming the installed tasks
    for r in runs:
        r.spec.task = args.task
    _check_settings(runs)
    if args.dry_run:
        def listing(chosen: list[GridRun]) -> str:
            return output.table(["label", "seed", "run directory", "status", "progress"],
                                [[r.label, r.spec.seed, r.spec.logdir, _dry_status(r, args.export),
                                  _dry_progress(r, args.export)] for r in chosen])

        print(listing(runs))
        mine = {r.spec.logdir for r in runs}
        others = [r for r in read_ledger(args.export or root) if r.spec.logdir not in mine]
        if others:  # the rest of the grid, from the batches of earlier calls
            print(f"\nother runs of this grid ({Path(args.export or root) / 'grid.json'}):")
            print(listing(others))
        return 0
    Path(root).mkdir(parents=True, exist_ok=True)
    ledger = record(args.export or root, runs)  # this call's runs join those of the grid's earlier calls

    def export(run: GridRun, row: dict[str, Any]) -> None:
        """Export a run the moment it finishes, so a session cut short keeps every finished run."""
        if args.export is not None and (row["status"] == "done" or row.get("complete") == "live"):
            row["exported"] = export_run(run.spec.logdir, export_dir(run, args.export))["to"]
            if args.diagnostics and not (export_dir(run, args.export) / "diagnostics.json").exists():
                cubes = [c.name for c in get_task(run.spec.task_name()).scene.cubes]
                row["diagnostics"] = measure(run.spec.logdir, export_dir(run, args.export), cubes)

    status = run_grid(runs, address=args.ray_address, parallel=args.parallel, threads_per_run=args.threads,
                      progress=not args.json, export=args.export, on_done=export)
    current = {run.spec.logdir: None if row["status"] in ("failed", RUNNING_ELSEWHERE) else
               str(export_dir(run, args.export)) if args.export is not None else run.spec.logdir
               for run, row in zip(runs, status, strict=True)}
    results = grid_results(ledger, current, args.export)  # the tables cover the whole grid, not this batch
    out_dir = Path(args.export) if args.export is not None else Path(root)
    groups = collect(results)
    rows = results_table(groups, args.last)
    files = write_tables(rows, out_dir / "results")
    figs = [figure2(groups, out_dir / "figure2.png"), focus_plot(groups, out_dir / "focus.png")]
    diffs = []
    if any(group[0]["method"] == "lexa" for group in groups.values()) and len(groups) > 1:
        diffs = compare(groups, "lexa", last=args.last)
        files += write_compare(diffs, out_dir / "results_vs_lexa")
    failed = [s for s in status if s["status"] == "failed"]
    if args.json:
        print(json.dumps({"runs": status, "table": rows, "compare": diffs, "files": [str(f) for f in files + figs]},
                         indent=2, default=list))
    else:
        print(table_markdown(rows))
        if diffs:
            print("\n" + compare_markdown(diffs))
        print("\nwrote: " + ", ".join(str(f) for f in files + figs))
        for s in failed:
            print(f"FAILED {s['logdir']}: {s['error']}")
        for s in status:
            if s["status"] == RUNNING_ELSEWHERE:
                print(f"RUNNING ELSEWHERE {s['logdir']}: PID {s['pid']} is writing it, so this call left it "
                      "out of the runs and the tables; call again once it ends")
    return 1 if failed else 0


def _check_settings(runs: list[GridRun]) -> None:
    """Resolve each distinct configuration of the grid here, so a bad --set or --sweep value is one error
    (exit 2) before Ray starts, not a failed run in every task."""
    from poel_core.options import split

    from ..methods import resolve

    seen = set()
    for r in runs:
        key = (r.spec.agent, r.spec.preset, r.spec.method, r.spec.purpose, tuple(r.spec.overrides))
        if key not in seen:
            seen.add(key)
            resolve(r.spec.agent, r.spec.preset, r.spec.method, split(r.spec.overrides)[1], r.spec.purpose)
            r.spec.backend_options()


def _dry_status(run: GridRun, export: str | None) -> str:
    """What ``poel experiment`` would do with one run: skip it, leave it to the process running it, resume it,
    or start it."""
    from ..experiment.grid import completed_in, export_dir
    from ..run.rundir import RunDir

    where = completed_in(run, export)
    if where == "live":
        return "complete"
    if where == "export":
        return f"complete in {export_dir(run, export)}"
    pid = RunDir(run.spec.logdir).holder()
    if pid is not None:
        return f"running now (PID {pid})" if pid > 0 else "running now"
    if (Path(run.spec.logdir) / "checkpoints").is_dir() and any((Path(run.spec.logdir) / "checkpoints").iterdir()):
        return "resume from checkpoint"
    return "to run"


def _dry_progress(run: GridRun, export: str | None) -> str:
    """How far an unfinished run's live directory has got (step, speed, time left, last log); empty otherwise."""
    from ..experiment.grid import completed_in, final_step
    from ..experiment.progress import describe, run_progress

    path = Path(run.spec.logdir)
    if completed_in(run, export) is not None or not (path / "run.json").exists():
        return ""
    try:
        return describe(run_progress(path, final_step(run, path)))
    except (OSError, ValueError, KeyError, TypeError) as exc:  # the listing goes on; the run's files say why
        return f"unreadable: {type(exc).__name__}"


def _plot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", help="run directories, live or exported by 'poel export' (seeds of one "
                   "method are grouped by label)")
    p.add_argument("-o", "--output", required=True, help="figure path, e.g. fig2.png")
    p.add_argument("--focus", default=None, help="also write the focus plot here")
    p.add_argument("--table", default=None, help="also write <TABLE>.md/.csv/.json results tables, "
                   "<TABLE>_goals.md/.json (success per goal over the same last K evaluations) and, where runs "
                   "have an eval-final.json, <TABLE>_reach_outcomes.md/.json and, with eval-start-<cube>.json, "
                   "<TABLE>_starts.md/.json: success from home against from near the cube; where probe.json has "
                   "goal_imagination, <TABLE>_imagination.md/.json: the achiever's pushes real and imagined; and "
                   "<TABLE>_runtime.md/.json: each method's wall time per run and how much of it went outside the "
                   "training steps)")
    p.add_argument("--compare", action="append", default=[], metavar="BASELINE",
                   help="e.g. lexa: each method's final success minus BASELINE's on its purpose cube's groups, "
                   "with a 95%% bootstrap CI over seeds (written as <TABLE>_vs_<BASELINE>.md/.json with --table); "
                   "repeatable, one table per baseline (the paper holds POEL against LEXA and ALAN*)")
    p.add_argument("--last", type=int, default=1, metavar="K",
                   help="a run's final success is the mean of its last K evaluations (default: 1, the final one)")
    p.add_argument("--exclude-goal", action="append", default=[], metavar="GOAL",
                   help="leave GOAL out of every group of the figures and tables (repeatable), e.g. a goal the "
                   "arm's posture alone solves ('poel goals blind'); the per-goal table still lists it")
    p.add_argument("--name", action="append", default=[], metavar="NAME=GLOB",
                   help="label the runs GLOB matches NAME in the figures and tables (repeatable, first match wins; "
                   "a GLOB without '/' matches the directory name), e.g. "
                   "--name 'POEL-blue=docs/results/g/poel-blue-s[0-9]'; --compare then takes a NAME")


def _plot(args: argparse.Namespace) -> int:
    from ..experiment.agreement import agreement_markdown, agreement_rows, write_agreement
    from ..experiment.compare import compare, compare_markdown, write_compare
    from ..experiment.goals import goal_rows, goals_markdown, write_goals
    from ..experiment.imagination import imagination_markdown, imagination_rows, write_imagination
    from ..experiment.outcomes import outcome_rows, outcomes_markdown, write_outcomes
    from ..experiment.plots import figure2, focus_plot
    from ..experiment.results import apply_names, collect, parse_names, results_table, table_markdown, write_tables
    from ..experiment.runtime import runtime_markdown, runtime_rows, write_runtime
    from ..experiment.starts import start_rows, starts_markdown, write_starts

    names = parse_names(args.name)  # a malformed --name fails before any run is read
    groups = apply_names(collect(args.runs, args.exclude_goal), names)
    # every baseline checked before any figure is drawn: a bad one fails first
    diffs = [(baseline, compare(groups, baseline, last=args.last)) for baseline in args.compare]
    out = [figure2(groups, args.output)]
    if args.focus:
        out.append(focus_plot(groups, args.focus))
    rows = results_table(groups, args.last)
    if args.table:
        out += write_tables(rows, args.table)
    print(table_markdown(rows))
    for baseline, rows_vs in diffs:
        if args.table:
            out += write_compare(rows_vs, f"{args.table}_vs_{_slug(baseline)}")
        print("\n" + compare_markdown(rows_vs))
    if per_goal := goal_rows(groups, args.last):  # evaluations that record each goal's success
        if args.table:
            out += write_goals(per_goal, f"{args.table}_goals")
        print("\n" + goals_markdown(per_goal))
    if agreeing := agreement_rows(groups):  # evaluations with several episodes per goal
        if args.table:
            out += write_agreement(agreeing, f"{args.table}_agreement")
        print("\n" + agreement_markdown(agreeing))
    if outcomes := outcome_rows(groups):  # runs measured by --diagnostics' eval-final.json
        if args.table:
            out += write_outcomes(outcomes, f"{args.table}_reach_outcomes")
        print("\n" + outcomes_markdown(outcomes))
    if starts := start_rows(groups):  # runs with eval-final.json and eval-start-<cube>.json
        if args.table:
            out += write_starts(starts, f"{args.table}_starts")
        print("\n" + starts_markdown(starts))
    if imagined := imagination_rows(groups):  # runs whose probe.json has goal_imagination
        if args.table:
            out += write_imagination(imagined, f"{args.table}_imagination")
        print("\n" + imagination_markdown(imagined))
    if runtimes := runtime_rows(groups):  # every run that logged its wall time
        if args.table:
            out += write_runtime(runtimes, f"{args.table}_runtime")
        print("\n" + runtime_markdown(runtimes))
    print("\nwrote: " + ", ".join(str(f) for f in out))
    return 0


def _slug(name: str) -> str:
    """A baseline label as a file-name part: ``POEL [blue_cube]`` -> ``poel_blue_cube``.

    Lower case, so that two labels of one baseline (``lexa`` from ``poel experiment``, ``LEXA`` from
    ``--name``) give one file, never two whose names differ only by case: those collide in a clone
    on a case-insensitive file system (macOS, Windows).
    """
    return "_".join("".join(c if c.isalnum() or c == "_" else " " for c in name).split()).lower()


def _export_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", help="run directories written by 'poel run' or 'poel experiment'")
    p.add_argument("--to", required=True, metavar="DIR", help="each run goes to DIR/<run directory name>")
    p.add_argument("--max-rows", type=int, default=500, help="metrics.jsonl rows kept at most (default: 500)")
    p.add_argument("--json", action="store_true", help="print what was written as JSON")


def _export(args: argparse.Namespace) -> int:
    from ..experiment.export import export_runs

    if args.max_rows < 2:
        raise ConfigError("--max-rows must be at least 2", "e.g. --max-rows 500")
    done = export_runs(args.runs, args.to, args.max_rows)
    if args.json:
        print(json.dumps(done, indent=2))
        return 0
    print(output.table(["run", "exported to", "evals", "last eval", "metrics rows"],
                       [[d["run"], d["to"], d["evals"], d["last_eval"], f"{d['metrics_kept']}/{d['metrics_rows']}"]
                        for d in done]))
    return 0


def _diagnose_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", help="live run directories (with replay/), e.g. runs/grid/poel-blue-s0")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per run")


def _diagnose(args: argparse.Namespace) -> int:
    from ..experiment.diagnose import diagnose, render

    found = [diagnose(r) for r in args.runs]  # every run checked before anything is printed
    if args.json:
        print(json.dumps(found, indent=2))
    else:
        print("\n\n".join(render(d) for d in found))
    return 0
