"""The ``mprc`` command line: one subcommand per module of this package (``mprc.cli.simulate``, ...).

Each module's ``register(sub)`` declares its parser: ``sub.add_parser(name, help, description)``
and its ``add_argument`` calls are alike in shape from one command (and option) to the next on
purpose (duplicates lists the pairs): declarations of different options and texts, no logic; the
options several commands share are declared once in `mprc.cli._common` (``add_config_args``, ...).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from mprc.errors import InputError

__all__ = ["main"]

COMMANDS = (
    "reproduce",
    "simulate",
    "compare",
    "calibrate",
    "sweep",
    "analyze",
    "identify",
    "params",
    "design",
    "export-c",
    "export-fmu",
    "target-check",
)


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (exit code 2), as every other error of mprc."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="mprc", description="Gimbal servo speed control with multiple phase-shift resonant controllers."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"mprc.cli.{name.replace('-', '_')}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("mprc: interrupted", file=sys.stderr)
        return 130
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # the reader of stdout left (`| head`): not an error of this command
        sys.stdout = open(os.devnull, "w")
        return 0
    except InputError as exc:
        print(f"mprc {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mprc {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # an output folder that is a file, a file that cannot be written, ...
        where = f" {exc.filename!r}" if exc.filename else ""
        print(f"mprc {args.command}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 2
