"""The controller's capacities sized to one design, for a firmware build.

The C core sizes its arrays by capacity macros (`mprc.config.capacities`: rows of the bank, points of
a schedule, repetitive controllers and their tables, the feedforward table, the observer's harmonics),
each overridable at compile time (``#ifndef`` in the headers). The host library and the simulator keep
the defaults; a firmware build of ``mprc export-c --target`` sets each to what the exported design
uses (at least 1: C has no empty arrays), so that the servo's state holds what this design needs.
"""

from __future__ import annotations

from mprc.controllers.params import ServoParams

__all__ = ["design_capacities", "capacity_flags"]


def design_capacities(params: ServoParams) -> dict[str, int]:
    """The capacity macros for ``params``' design: macro name to value."""
    return {
        "MPRC_RES_MAX": max(1, len(params.resonators)),
        "MPRC_SCHEDULE_MAX": max(
            (len(params.schedules[d.name].theta_rad) for d in params.resonators), default=1
        ),
        "MPRC_RC_MAX": max(1, len(params.rc)),
        "MPRC_RC_BINS_MAX": max((d.n_bins for d in params.rc), default=1),
        "MPRC_FF_BINS_MAX": max(1, len(params.ff.table_A)),
        "MPRC_ESO_HARMONICS_MAX": max(1, len(params.eso.harmonics)),
    }


def capacity_flags(params: ServoParams) -> list[str]:
    """``-DMACRO=value`` for each of `design_capacities`, in that order."""
    return [f"-D{name}={value}" for name, value in design_capacities(params).items()]
