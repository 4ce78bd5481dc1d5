"""The `hil` command: dispatches to the subcommands of the bench."""
from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    """Run the `hil` command line; returns the process exit code (0 PASS, 1 FAIL, 2 bad input)."""
    parser = argparse.ArgumentParser(prog="hil", description=__doc__)
    parser.add_subparsers(dest="command", required=True)
    args = parser.parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
