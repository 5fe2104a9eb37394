"""The controllers a run can use: PI alone, or one of the compensations beside it."""

from __future__ import annotations

__all__ = ["METHODS", "CONTROLLERS", "ALIASES", "canonical_controller", "runs_bank"]

#: the compensations a Scenario switches on (`Scenario.method`); with PI alone, the controllers
#: `mprc simulate --controller` and `mprc compare` know
METHODS = ("mprc", "eso", "rc", "ff", "ff+mprc")
CONTROLLERS = ("pi",) + METHODS
#: other names of a controller: ``ff+pi`` (the issue's name) is ``ff``, the table beside the PI cascade
#: that every method keeps
ALIASES = {"ff+pi": "ff"}


def canonical_controller(name: str) -> str:
    """``name`` with an alias (`ALIASES`) replaced by the controller it names."""
    return ALIASES.get(name, name)


def runs_bank(method: str) -> bool:
    """True when the controller or method ``method`` (one of `CONTROLLERS`, or an alias) runs the
    resonator bank (``mprc``, ``ff+mprc``): what decides whether a run gets the bank, its schedules
    and the bank's checks before the run."""
    return canonical_controller(method) in ("mprc", "ff+mprc")
