"""``poel report``: one static HTML page (figures, tables, goal images, final frames, videos) of a run or a grid."""

from __future__ import annotations

import argparse

from poel_core.registry import Command


def commands() -> list[Command]:
    return [
        Command("report", "one self-contained HTML page of a run or a grid: learning curves, focus bars, "
                "per-goal success with goal image and final frame, videos", _report_args, _report, "trainer"),
    ]


def _report_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", metavar="RUN_OR_GRID",
                   help="a run directory, or a directory of runs (a grid root, or an export such as "
                        "docs/results/grid-cpu-100k)")
    p.add_argument("-o", "--output", default="report.html", help="the HTML file to write (default: report.html)")
    p.add_argument("--videos", default=None, metavar="DIR",
                   help="a single run's videos from 'poel eval RUN --video DIR' (default: RUN/videos, else the "
                        "run's newest evaluation during training)")


def _report(args: argparse.Namespace) -> int:
    from ..report.page import write

    out = write(args.path, args.output, args.videos)
    size = out.stat().st_size
    print(f"wrote {out} ({size / 1e6:.1f} MB, figures and videos embedded; open it in any browser)")
    return 0
