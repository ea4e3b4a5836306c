"""``poel bench agent``: update timings, imagination speed, run speed, memory, replay bytes (filled in later)."""

from __future__ import annotations

import argparse


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default="paper")
    p.add_argument("--json", action="store_true")


def run(args: argparse.Namespace) -> int:
    raise NotImplementedError
