"""The `hil` command: the bench's subcommands, each registered by the module that owns it.

Building the parser imports only the command modules and what their options need (the standard
library, the shipped fixtures' paths): a command imports numpy, numba and the rest when it runs, so
`hil --help` and `hil lap --help` answer at once (tests/unit/test_cli_imports.py).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

#: modules that define ``register(subparsers)``; each adds its own subcommands
COMMAND_MODULES = [
    "hil.cueing.commands",
    "hil.bench.commands",
    "hil.bench.realtime",
    "hil.bench.safe_status",
    "hil.bench.cache_command",
    "hil.campaign.commands",
    "hil.tuning.commands",
    "hil.calibration.commands",
]


def _version() -> str:
    """The installed package's version (pyproject.toml), or 'unknown' when run from a bare checkout."""
    from importlib import metadata   # only when asked: it costs more than the rest of the parser
    try:
        return metadata.version("motion-hil-bench")
    except metadata.PackageNotFoundError:
        return "unknown"


class _VersionAction(argparse.Action):
    """`--version`: print ``hil VERSION`` and exit, looking the version up only then."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="show the installed version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog} {_version()}")   # on stdout, as argparse's own version action does
        parser.exit()


class ParagraphHelpFormatter(argparse.HelpFormatter):
    """Descriptions wrapped to the terminal, paragraph by paragraph: a line break in the text starts a
    new paragraph (an 'Exit:' line stays a line), and no line runs past the width."""

    def _fill_text(self, text, width, indent):
        return "\n".join(super(ParagraphHelpFormatter, self)._fill_text(par, width, indent) if par.strip() else ""
                         for par in text.splitlines())


class _DefaultsParagraphFormatter(ParagraphHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """The same, with each option's default shown (for a command that asked for that)."""


def _wrap_descriptions(sub) -> None:
    """Every command's help wraps its description (commands registered it raw or plain)."""
    for command in sub.choices.values():
        keep_defaults = issubclass(command.formatter_class, argparse.ArgumentDefaultsHelpFormatter)
        command.formatter_class = _DefaultsParagraphFormatter if keep_defaults else ParagraphHelpFormatter


def build_parser() -> argparse.ArgumentParser:
    """The `hil` argument parser with every registered subcommand."""
    parser = argparse.ArgumentParser(
        prog="hil",
        description="Hardware-in-the-loop bench for a 3-DOF pneumatic motion platform. "
        "Exit codes: 0 PASS, 1 FAIL, 2 bad input.",
    )
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    _wrap_descriptions(sub)
    return parser


def _parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """Parse; an argument the command does not know is reported by that command's parser (its own
    usage line, not the top level's), with the nearest option it has when one is close."""
    import difflib
    args, extra = parser.parse_known_args(argv)
    if extra:
        words = list(sys.argv[1:] if argv is None else argv)
        at = words.index(args.command) if args.command in words else 0
        if any(w in words[:at] for w in extra):         # before the command: the top level's
            parser.error(f"unrecognized arguments: {' '.join(w for w in extra if w in words[:at])} "
                         f"(options go after the command: hil {args.command} ...)")
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        command = sub.choices[args.command]
        options = [o for a in command._actions for o in a.option_strings]
        flag = next((w for w in extra if w.startswith("-")), None)
        near = difflib.get_close_matches(flag.split("=", 1)[0], options, n=1, cutoff=0.75) if flag else []
        hint = f" (did you mean {near[0]}?)" if near else ""
        command.error(f"unrecognized arguments: {' '.join(extra)}{hint}")
    return args


def main(argv: list[str] | None = None) -> int:
    """Run the `hil` command line; returns the process exit code (0 PASS, 1 FAIL, 2 bad input)."""
    args = _parse(build_parser(), argv)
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
