"""The CLI reference (reference/cli.md), generated at build time from the parser ``mprc`` builds
(`mprc.cli.build_parser`): every command with its description and every option with its arguments,
default, choices and help, so that a new command or option appears without editing the docs."""

from __future__ import annotations

import sys
from pathlib import Path
import argparse

import mkdocs_gen_files

sys.path.insert(0, str(Path(__file__).parent))  # the docs' helpers, beside this script
from _gen_text import cell, code, inline  # noqa: E402

from mprc.cli import build_parser


def subcommands(parser: argparse.ArgumentParser) -> dict[str, tuple[str, argparse.ArgumentParser]]:
    """name -> (one-line help, parser) of each subcommand, in the order ``mprc --help`` lists them."""
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help for a in action._choices_actions}
    return {name: (helps.get(name, ""), sub) for name, sub in action.choices.items()}


def option_names(action: argparse.Action) -> str:
    if not action.option_strings:
        return code(action.metavar or action.dest)
    arg = ""
    if action.nargs != 0:
        metavar = action.metavar or action.dest.upper()
        arg = " " + (" ".join(metavar) if isinstance(metavar, tuple) else metavar)
    return ", ".join(code(name + arg) for name in action.option_strings)


def default_text(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, argparse.SUPPRESS, [], ""):
        return ""
    return code(action.default)


def options_table(parser: argparse.ArgumentParser) -> list[str]:
    lines = []
    for group in parser._action_groups:
        actions = [a for a in group._group_actions if a.help != argparse.SUPPRESS]
        if not actions:
            continue
        lines += [
            f"**{inline(group.title)}**",
            "",
            "| Option | Default | Choices | Meaning |",
            "|---|---|---|---|",
        ]
        for a in actions:
            choices = ", ".join(code(c) for c in a.choices) if a.choices else ""
            help_text = parser._get_formatter()._expand_help(a) if a.help else ""  # as --help expands it
            lines.append(f"| {option_names(a)} | {default_text(a)} | {choices} | {cell(help_text)} |")
        lines.append("")
    return lines


def page() -> str:
    parser = build_parser()
    commands = subcommands(parser)
    lines = [
        "# Command line",
        "",
        "Generated from the argument parsers of `mprc` when the site is built: what `mprc COMMAND --help`"
        " prints, for every command. Exit codes: 0 done, 1 a verdict or a goal not met (each command"
        " says which), 2 bad input (one line naming the field, the value and what is allowed, before"
        " anything runs), 130 interrupted.",
        "",
        f"```text\n{parser.format_usage().strip()}\n```",
        "",
        "| Command | What it does |",
        "|---|---|",
    ]
    lines += [
        f"| [`mprc {name}`](#mprc-{name}) | {cell(help_text)} |" for name, (help_text, _) in commands.items()
    ]
    lines.append("")
    for name, (help_text, sub) in commands.items():
        lines += [f"## mprc {name} {{#mprc-{name}}}", "", inline(sub.description or help_text), ""]
        lines += [f"```text\n{sub.format_usage().strip()}\n```", ""]
        lines += options_table(sub)
    return "\n".join(lines) + "\n"


with mkdocs_gen_files.open("reference/cli.md", "w") as f:
    f.write(page())
mkdocs_gen_files.set_edit_path("reference/cli.md", "../src/mprc/cli/__init__.py")
