"""The variables of each FMU: inputs, outputs and parameters, with their units, start values and meaning.

Inputs and outputs take their units and meanings from the simulator's channels
(`mprc.sim.binding.CHANNELS`); the tunable parameters theirs from the configuration schema (the unit in
a field's doc, ``[V/(A s)]``, its range as min and max). The value reference of a variable is its
index in the list; the C wrapper addresses the ones it reads by macros named after them
(``MPRC_VR_OMEGA_REF_RAD_S``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from mprc.sim.binding import CHANNELS, PlantState
from mprc.deploy.fmu.parameters import Tunable

__all__ = ["KINDS", "Variable", "variables", "unit_of", "BASE_UNITS", "clocks"]

#: the units an FMU can export, as exponents of the SI base units and the radian
BASE_UNITS = ("kg", "m", "s", "A", "rad")
_ATOMS = {
    "kg": (1, 0, 0, 0, 0),
    "m": (0, 1, 0, 0, 0),
    "s": (0, 0, 1, 0, 0),
    "A": (0, 0, 0, 1, 0),
    "rad": (0, 0, 0, 0, 1),
    "V": (1, 2, -3, -1, 0),
    "N": (1, 1, -2, 0, 0),
    "ohm": (1, 2, -3, -2, 0),
    "H": (1, 2, -2, -2, 0),
    "Wb": (1, 2, -2, -1, 0),
    "Hz": (0, 0, -1, 0, 0),
}
_UNIT = re.compile(r"\[([^\]]+)\]")

#: the FMUs `mprc export-fmu --what` builds
KINDS = ("controller", "plant", "closed-loop")


@dataclass(frozen=True)
class Variable:
    """One Float64 (FMI 3) / Real (FMI 2) variable of an FMU.

    Attributes
    ----------
    name : str - the FMI name (structured: ``current.K_p_V_per_A``, ``cogging[1].T_Nm``)
    causality : str - ``input``, ``output`` or ``parameter``
    variability : str - ``continuous``, ``discrete``, ``tunable`` or ``fixed``
    description : str
    unit : str or None - e.g. ``rad/s``; None: dimensionless or unknown
    start : float or None - the start value (inputs and parameters)
    min, max : float or None - the valid range (parameters from the schema)
    """

    name: str
    causality: str
    variability: str
    description: str
    unit: str | None = None
    start: float | None = None
    min: float | None = None
    max: float | None = None

    @property
    def macro(self) -> str:
        """The C macro of its value reference."""
        return "MPRC_VR_" + re.sub(r"[^A-Za-z0-9]+", "_", self.name).strip("_").upper()


def unit_of(text: str) -> str | None:
    """The first ``[unit]`` of a doc when every factor of it is known (``V/(A s)``, ``kg m^2``); else None."""
    m = _UNIT.search(text)
    if not m or exponents(m[1]) is None:
        return None
    return m[1]


def exponents(unit: str) -> tuple[int, ...] | None:
    """``unit`` (``A s/rad``, ``V/(A s)``, ``N m``, ``kg m^2``) as exponents of `BASE_UNITS`; None if unknown."""
    num, _, den = unit.partition("/")
    total = [0] * len(BASE_UNITS)
    for part, sign in ((num, 1), (den.strip("()"), -1)):
        for token in part.split():
            atom, _, power = token.partition("^")
            if atom not in _ATOMS or (power and not power.lstrip("-").isdigit()):
                return None
            for i, e in enumerate(_ATOMS[atom]):
                total[i] += sign * e * int(power or 1)
    return tuple(total) if num.strip() and num.strip() != "-" else None


def _channel(
    name: str,
    causality: str,
    variability: str,
    start: float | None = None,
    alias: str | None = None,
    meaning: str | None = None,
) -> Variable:
    """A variable named after the simulator's channel ``alias or name``, with its unit and meaning."""
    _, unit, doc = next(c for c in CHANNELS if c[0] == (alias or name))
    return Variable(name, causality, variability, meaning or doc, unit, start)


def _tunable(t: Tunable) -> Variable:
    f = t.field
    return Variable(
        t.key,
        "parameter",
        "tunable",
        f"{f.doc} (configuration key {t.key}; range {f.range_text()})",
        unit_of(f.doc),
        t.value,
        f.lo if math.isfinite(f.lo) else None,
        f.hi if math.isfinite(f.hi) else None,
    )


def _fixed(name: str, unit: str | None, start: float, doc: str) -> Variable:
    return Variable(name, "parameter", "fixed", doc, unit, start)


def variables(
    kind: str, tunables: list[Tunable], initial: dict[str, float], compensation_on_s: float
) -> list[Variable]:
    """Every variable of the ``kind`` FMU, in value-reference order.

    Parameters
    ----------
    kind : one of `KINDS`
    tunables : the configuration's tunable parameters for this unit (`mprc.deploy.fmu.parameters.tunables`)
    initial : the steady state the unit starts from: ``omega_rad_s``, ``i_q_A``, ``u_d_V``, ``u_q_V``
        (`mprc.controllers.steady_state.steady_state`)
    compensation_on_s : when the compensation switches on [s from the start]
    """
    w0, iq0, ud0, uq0 = (initial[k] for k in ("omega_rad_s", "i_q_A", "u_d_V", "u_q_V"))
    note = (
        " (set the initial.* parameters together: the PI loop's steady state, mprc.sim.kernel.steady_state)"
    )
    preload = [
        _fixed(
            "initial.i_q_A", "A", iq0, "q current reference the speed PI's integrator starts from [A]" + note
        ),
        _fixed("initial.u_d_V", "V", ud0, "d voltage the d current PI's integrator starts from [V]"),
        _fixed("initial.u_q_V", "V", uq0, "q voltage the q current PI's integrator starts from [V]"),
    ]
    switch = [
        _fixed(
            "current_compensation_on_s",
            "s",
            compensation_on_s,
            "time from the start at which the current loop's compensation switches on [s] (before it: PI alone)",
        ),
        _fixed(
            "speed_compensation_on_s",
            "s",
            compensation_on_s,
            "time from the start at which the speed loop's compensation (resonators, repetitive controllers, "
            "feedforward, the ESO's compensation) switches on [s]",
        ),
    ]
    if kind == "controller":
        io = [
            _channel("omega_ref_rad_s", "input", "continuous", w0),
            Variable(
                "omega_meas_rad_s",
                "input",
                "continuous",
                "measured gimbal speed, read by the speed task",
                "rad/s",
                w0,
            ),
            Variable(
                "i_d_meas_A",
                "input",
                "continuous",
                "measured d-axis current, read by the current task",
                "A",
                0.0,
            ),
            Variable(
                "i_q_meas_A",
                "input",
                "continuous",
                "measured q-axis current, read by the current task",
                "A",
                iq0,
            ),
            _channel("rotor_speed_rad_s", "input", "continuous", 0.0),
            _channel(
                "u_d_V", "output", "discrete", meaning="d-axis voltage command of the last current task"
            ),
            _channel(
                "u_q_V", "output", "discrete", meaning="q-axis voltage command of the last current task"
            ),
            _channel(
                "i_q_ref_A", "output", "discrete", meaning="q current reference used by the last current task"
            ),
        ]
        return io + preload + switch + [_tunable(t) for t in tunables]
    states = [_channel(name, "output", "continuous", alias=name) for name, _ in PlantState._fields_]
    torques = [
        _channel(name, "output", "continuous", meaning=f"{doc} at the communication point")
        for name, _, doc in CHANNELS
        if name in ("T_e_Nm", "T_d_Nm")
    ]
    if kind == "plant":
        io = [
            _channel(
                "u_d_V", "input", "continuous", ud0, meaning="d-axis voltage, held over each current period"
            ),
            _channel(
                "u_q_V", "input", "continuous", uq0, meaning="q-axis voltage, held over each current period"
            ),
            _channel("rotor_speed_rad_s", "input", "continuous", 0.0),
        ]
        x0 = {"i_d_A": 0.0, "i_q_A": iq0, "omega_rad_s": w0, "theta_rad": 0.0, "rotor_angle_rad": 0.0}
        start = [
            _fixed(f"initial.{name}", v.unit, x0[name], f"initial {v.description} [{v.unit}]")
            for v, (name, _) in zip(states, PlantState._fields_)
        ]
        return io + states + torques + start + [_tunable(t) for t in tunables]
    io = [
        _channel("omega_ref_rad_s", "input", "continuous", w0),
        _channel("rotor_speed_rad_s", "input", "continuous", 0.0),
        *states,
        *torques,
        _channel(
            "u_d_V", "output", "discrete", meaning="d-axis voltage applied over the last current period"
        ),
        _channel(
            "u_q_V", "output", "discrete", meaning="q-axis voltage applied over the last current period"
        ),
        _channel(
            "i_q_ref_A", "output", "discrete", meaning="q current reference used in the last current period"
        ),
        _channel("omega_meas_rad_s", "output", "discrete"),
    ]
    start = [_fixed("initial.omega_rad_s", "rad/s", w0, "gimbal speed at the start [rad/s]" + note)]
    return io + start + preload + switch + [_tunable(t) for t in tunables]


def clocks(kind: str, f_speed_Hz: float, f_current_Hz: float) -> list[tuple[str, float, str]]:
    """The FMI 3 periodic input clocks of ``kind``: (name, interval [s], meaning); the controller's two tasks."""
    if kind != "controller":
        return []
    return [
        ("speed_task", 1.0 / f_speed_Hz, "the speed task (speed PI and speed resonators), periodic"),
        (
            "current_task",
            1.0 / f_current_Hz,
            "the current task (current PIs and current resonators), periodic; "
            "when both tick at one instant the speed task runs first",
        ),
    ]
