"""Which phase schedule each resonator runs: the one given for it, its row's (``paper`` or ``auto``),
or a table its row names."""

from __future__ import annotations

from collections.abc import Callable

from mprc.config import Config, ConfigError
from mprc.config.bank import bank
from mprc.config.capacities import SCHEDULE_MAX
from mprc.config.schedules import Schedule, paper_schedule

__all__ = ["paper_schedules", "resolve_schedules", "schedule_sources", "ZERO_PHASE", "method_schedules"]

#: theta = 0 at every resonant frequency: the schedule of a method of ``phase`` zero
#: (`mprc.controllers.methods.Method.phase`)
ZERO_PHASE = Schedule((0.0,), (0.0,))


def paper_schedules(cfg: Config) -> dict[str, Schedule]:
    """The paper's schedules (34)-(36) for every resonator of the bank, by name."""
    return {d.name: paper_schedule(d, cfg["motor.pole_pairs"]) for d in bank(cfg)}


def resolve_schedules(
    cfg: Config,
    schedules: dict[str, Schedule] | None = None,
    auto: Callable[[Config], dict[str, Schedule]] | None = None,
) -> dict[str, Schedule]:
    """Every resonator's schedule, by name: the one ``schedules`` gives for its name, else its
    row's: ``paper``, ``auto`` (``auto(cfg)``, the automatic
    schedules by name, called once for all such rows: the analysis designs them, and
    `mprc.analysis.schedule_resolution.choose_schedules` passes its design here) or the table of that
    name in ``schedules``. ConfigError for an ``auto`` row that neither ``schedules`` nor ``auto`` gives."""
    defs, given = bank(cfg), schedules or {}
    p = cfg["motor.pole_pairs"]
    designed = None
    out = {}
    for i, d in enumerate(defs, start=1):
        choice = _choice(d, given)
        if choice == "given":
            out[d.name] = given[d.name]
        elif choice == "paper":
            out[d.name] = paper_schedule(d, p)
        elif choice == "auto":
            if auto is None:
                raise ConfigError(
                    f"resonator[{i}].schedule = 'auto' is not resolved: expected its schedule given "
                    f"(mprc.analysis.schedule_resolution.choose_schedules designs it)"
                )
            if designed is None:
                designed = auto(cfg)
            out[d.name] = designed[d.name]
        elif d.schedule in given:
            out[d.name] = given[d.schedule]
        else:
            have = sorted(set(given) - {e.name for e in defs})
            raise ConfigError(
                f"resonator[{i}].schedule = {d.schedule!r} is invalid: expected paper, auto or the "
                f"name of a [schedules.<name>] table of the --schedule file"
                + (f" (it has {', '.join(have)})" if have else " (none given)")
            )
        if len(out[d.name].frequency_rad_s) > SCHEDULE_MAX:
            raise ConfigError(
                f"schedule {d.name} has {len(out[d.name].frequency_rad_s)} points: "
                f"expected at most {SCHEDULE_MAX}"
            )
    return out


def method_schedules(
    cfg: Config, method, schedules: dict[str, Schedule] | None = None
) -> dict[str, Schedule] | None:
    """The schedules the bank of ``method`` (a `mprc.controllers.methods.Method`) runs: ``schedules`` as
    given, or for a method of ``phase`` zero `ZERO_PHASE` for every resonator of ``cfg``'s bank."""
    if method.phase == "zero":
        return {d.name: ZERO_PHASE for d in bank(cfg)}
    return schedules


def schedule_sources(cfg: Config, schedules: dict[str, Schedule] | None, origin: str) -> dict[str, str]:
    """Where each resonator's schedule comes from (`resolve_schedules`), by name, in words:
    ``origin`` (what gave ``schedules``, e.g. ``schedule file s.toml``) for a table of ``schedules``
    under its name, ``origin [schedules.<table>]`` for the table its row names there, else
    ``paper (its row's)`` or ``auto (its row's)``."""
    defs, given = bank(cfg), schedules or {}
    words = {"given": origin, "paper": "paper (its row's)", "auto": "auto (its row's)"}
    return {d.name: words.get(_choice(d, given), f"{origin} [schedules.{d.schedule}]") for d in defs}


def _choice(d, given: dict) -> str:
    """Which schedule resonator ``d`` runs: ``given`` (the table of ``given`` under its name), its
    row's ``paper`` or ``auto``, else ``table`` (the table of ``given`` its row names)."""
    if d.name in given:
        return "given"
    return d.schedule if d.schedule in ("paper", "auto") else "table"
