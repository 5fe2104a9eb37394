"""Options shared by the subcommands: choosing the configuration, parsing number lists."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mprc.config import DEFAULT_PRESET, PRESETS, Config, load_config, parse_overrides, preset
from mprc.errors import InputError
from mprc.config.schedules import Schedule, load_schedules

__all__ = [
    "add_config_args",
    "config_from_args",
    "config_given",
    "config_origin",
    "parse_floats",
    "add_schedule_arg",
    "add_controller_arg",
    "schedules_from_args",
    "schedules_with_sources",
    "design_record",
    "export_design",
    "check_new_file",
]


def add_config_args(parser: argparse.ArgumentParser, default: str = "") -> None:
    """The --preset, --config and --set options; ``default`` says what stands when none is given
    (empty: the default preset), and --preset is then None unless given (`config_given`)."""
    group = parser.add_argument_group("configuration")
    choice = group.add_mutually_exclusive_group()
    stable = f"{DEFAULT_PRESET}, stable over the whole design envelope"
    choice.add_argument(
        "--preset",
        default=None if default else DEFAULT_PRESET,
        help=f"built-in configuration: {', '.join(PRESETS)} (default: "
        f"{f'{default}; {stable}' if default else stable}; paper: the "
        f"paper's own gains, for reproduction)",
    )
    choice.add_argument(
        "--config",
        metavar="FILE",
        help=f"TOML file of [section] key = value over the {DEFAULT_PRESET} preset",
    )
    group.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override one field, e.g. --set mprc.eps_Omega=0.05 (repeatable; `mprc params` lists the keys)",
    )


def config_from_args(args: argparse.Namespace) -> Config:
    """The Config that --preset/--config and --set describe (raises ConfigError)."""
    base = load_config(args.config) if args.config else preset(args.preset or DEFAULT_PRESET)
    return base.replace(parse_overrides(args.set))


def config_given(args: argparse.Namespace) -> bool:
    """Whether --preset, --config or --set was given (with `add_config_args`' ``default``)."""
    return bool(args.preset or args.config or args.set)


def config_origin(args: argparse.Namespace) -> str:
    """Which configuration `config_from_args` chose, in words: ``preset corrected with --set K=V``,
    ``config file m.toml``."""
    origin = (
        f"preset {args.preset or DEFAULT_PRESET}"
        if not args.config
        else f"config file {Path(args.config).name}"
    )
    if args.set:
        origin += " with " + ", ".join(f"--set {item}" for item in args.set)
    return origin


def parse_floats(text: str, option: str, positive: bool = False) -> list[float]:
    """``"60,120"`` -> [60.0, 120.0]; InputError naming ``option`` on bad input."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{option} {text!r} is invalid: expected numbers separated by commas") from None
    if not values or not all(math.isfinite(v) and (v > 0 or not positive) for v in values):
        raise InputError(
            f"{option} {text!r} is invalid: expected {'positive ' if positive else ''}finite "
            f"numbers separated by commas"
        )
    return values


def add_controller_arg(
    parser: argparse.ArgumentParser, command: str, default: str, what: str, note: str = ""
) -> None:
    """The ``--controller`` option of ``command``: the registry's methods it offers (aliases too) with their
    descriptions (`mprc.controllers.methods.help_text`); ``what`` leads the help, ``note`` follows it."""
    from mprc.controllers.methods import canonical_controller, help_text, names

    parser.add_argument(
        "--controller",
        type=canonical_controller,
        choices=names(command),
        default=default,
        help=f"{what} (default {default}): " + help_text(command) + note,
    )


def add_schedule_arg(parser: argparse.ArgumentParser) -> None:
    """The ``--schedule paper|auto|FILE`` option that `schedules_from_args` resolves."""
    parser.add_argument(
        "--schedule",
        default=None,
        metavar="paper|auto|FILE",
        help="phase schedules: paper (eqs. 34-36), auto (computed on the discrete loop, as "
        "`mprc design`) or a TOML file with [schedules.<name>] tables (default: the "
        "--config file's, else paper)",
    )


def schedules_from_args(args: argparse.Namespace, cfg: Config) -> tuple[dict[str, Schedule], str]:
    """Every resonator's schedule (`mprc.analysis.schedule_resolution.choose_schedules`: what the
    controller runs, and so what the checks, the exports and the metadata must see) from ``--schedule paper|auto|FILE``
    (default: the ``--config`` file's ``[schedules.*]`` tables, else each resonator row's own), and
    where they came from."""
    from mprc.analysis.schedule_resolution import choose_schedules

    given, text = _given_schedules(args, cfg)
    return choose_schedules(cfg, given), text


def schedules_with_sources(
    args: argparse.Namespace, cfg: Config
) -> tuple[dict[str, Schedule], dict[str, str], list[str]]:
    """`schedules_from_args`' schedules, where each resonator's comes from
    (`mprc.controllers.schedule_choice.schedule_sources`), and the resonators that a schedule file (``--schedule FILE``, or the ``--config`` file's
    ``[schedules.*]`` tables) has no table for, which run their row's own schedule."""
    from mprc.analysis.schedule_resolution import choose_schedules
    from mprc.controllers.schedule_choice import schedule_sources

    given, text = _given_schedules(args, cfg)
    sources = schedule_sources(cfg, given, text)
    from_file = args.schedule not in (None, "paper", "auto") or (args.schedule is None and bool(given))
    missing = (
        [name for name, source in sources.items() if source.endswith("(its row's)")] if from_file else []
    )
    return choose_schedules(cfg, given), sources, missing


def _given_schedules(args: argparse.Namespace, cfg: Config) -> tuple[dict[str, Schedule] | None, str]:
    choice = args.schedule
    if choice is None and not args.config:
        return None, "each row's schedule (paper unless it says)"
    if choice == "paper":
        from mprc.controllers.schedule_choice import paper_schedules

        return paper_schedules(cfg), "the paper's schedules (34)-(36)"
    if choice == "auto":
        from mprc.analysis.auto_schedule import auto_schedules

        return auto_schedules(cfg), "automatic schedules (mprc design, on the discrete loop)"
    path = Path(choice if choice is not None else args.config)
    return load_schedules(path, cfg), f"schedule file {path.name}"


def export_design(args: argparse.Namespace) -> dict:
    """What ``export-c`` and ``export-fmu`` export, from ``--preset``/``--config``, ``--set`` and
    ``--schedule``: the keywords ``cfg``, ``schedules``, ``origin`` (how it was chosen, for the
    files' first comment: ``preset corrected with --set K=V, the paper's schedules (34)-(36)``),
    ``schedule_sources`` and ``record`` (the schedule file's `DesignRecord`, whose envelope is
    checked) of `mprc.deploy.export_c.export_c` and `mprc.deploy.fmu.export_fmu`."""
    cfg = config_from_args(args)
    schedules, schedule_text = schedules_from_args(args, cfg)
    return {
        "cfg": cfg,
        "schedules": schedules,
        "origin": f"{config_origin(args)}, {schedule_text}",
        "schedule_sources": {
            name: schedule_text for name in schedules or {}
        },  # tables equal to the paper's say so
        "record": design_record(args),
    }


def design_record(args: argparse.Namespace):
    """The `DesignRecord` of the ``--schedule`` file (else of the ``--config`` file), if it has a
    ``[design]`` table; None otherwise (the paper's and the ``auto`` schedules are designed for
    `mprc.config.schedules`' default envelope)."""
    from mprc.config.schedules import load_design_record

    choice = args.schedule
    if choice in ("paper", "auto") or (choice is None and not args.config):
        return None
    return load_design_record(Path(choice if choice is not None else args.config))


def check_new_file(option: str, path: str | Path, force: bool) -> Path:
    """``path`` for ``option`` to write: refused (InputError) where it is a folder, or a file that
    exists without ``force``; checked before any work."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option} {str(path)!r} is a directory: expected a file name")
    if path.exists() and not force:
        raise InputError(f"{option} {str(path)!r} exists: expected a new file (--force replaces it)")
    return path
