"""Every resonator's phase schedule with the automatic ones designed: the schedules a run, an export or
a study hands to the simulator and the controller's parameters."""

from __future__ import annotations

from mprc.config import Config
from mprc.config.schedules import Schedule
from mprc.controllers import schedule_choice

__all__ = ["choose_schedules"]


def choose_schedules(cfg: Config, schedules: dict[str, Schedule] | None = None) -> dict[str, Schedule]:
    """Every resonator's schedule, by name (`mprc.controllers.schedule_choice.resolve_schedules`), a row's
    ``auto`` designed by `mprc.analysis.auto_schedule.auto_schedules` (once for all such rows, and only
    when a row asks for it)."""
    return schedule_choice.resolve_schedules(cfg, schedules, auto=_auto_schedules)


def _auto_schedules(cfg: Config) -> dict[str, Schedule]:
    from mprc.analysis.auto_schedule import auto_schedules  # the loop models: only when a row runs them

    return auto_schedules(cfg)
