"""The `hil` command: the bench's subcommands, each registered by the module that owns it."""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from importlib import metadata

#: modules that define ``register(subparsers)``; each adds its own subcommands
COMMAND_MODULES = [
    "hil.cueing.commands",
    "hil.bench.commands",
    "hil.bench.realtime",
    "hil.bench.safe_status",
    "hil.campaign.commands",
    "hil.tuning.commands",
    "hil.calibration.commands",
]


def _version() -> str:
    """The installed package's version (pyproject.toml), or 'unknown' when run from a bare checkout."""
    try:
        return metadata.version("motion-hil-bench")
    except metadata.PackageNotFoundError:
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    """The `hil` argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="hil",
        description="Hardware-in-the-loop bench for a 3-DOF pneumatic motion platform. "
        "Exit codes: 0 PASS, 1 FAIL, 2 bad input.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the `hil` command line; returns the process exit code (0 PASS, 1 FAIL, 2 bad input)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:  # outside a command's own handling (e.g. during set-up): no traceback
        print("hil: interrupted", file=sys.stderr)
        return 1
    except BrokenPipeError:    # the reader of stdout went away (e.g. `| head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
