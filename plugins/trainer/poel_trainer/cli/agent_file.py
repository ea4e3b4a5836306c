"""``poel export-agent``: a run's trained networks as one agent file (``poel eval FILE`` evaluates it)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from poel_core.registry import Command


def commands() -> list[Command]:
    return [Command("export-agent", "write a run's latest networks (no optimiser state) as a .safetensors file",
                    _args, _export, "trainer")]


def _args(p: argparse.ArgumentParser) -> None:
    p.add_argument("run_dir", help="a run directory written by 'poel run'")
    p.add_argument("-o", "--output", required=True, metavar="FILE.safetensors", help="the agent file to write")
    p.add_argument("--json", action="store_true", help="print the header written as JSON")


def _export(args: argparse.Namespace) -> int:
    from ..run import agentfile

    header = agentfile.export(args.run_dir, args.output)
    size = Path(args.output).stat().st_size
    if args.json:
        print(json.dumps({**header, "config": json.loads(header["config"]), "tree": "...", "bytes": size}, indent=2))
        return 0
    print(f"wrote {args.output} ({size / 1e6:.2f} MB): {header['agent']} on {header['sim']}, env step "
          f"{header['step']}, from {header['source']}; evaluate it with: poel eval {args.output}")
    return 0
