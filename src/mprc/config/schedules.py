"""Phase-shift schedules theta(w0): resonator phase as a function of its resonant frequency."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import tomli_w

from mprc.config.bank import ResonatorDef, bank, parse_name
from mprc.errors import InputError
from mprc.outputs import write_text_atomic
from mprc.config.toml_io import read_toml

__all__ = [
    "Schedule",
    "paper_schedule",
    "load_schedules",
    "save_schedules",
    "DesignRecord",
    "load_design_record",
    "GIMBAL_RANGE_RAD_S",
    "ROTOR_RANGE_RAD_S",
]

#: gimbal speed range |omega| of a design [rad/s]: the gimbal resonators fade out below 0.1 rad/s
GIMBAL_RANGE_RAD_S = (0.1, 2.0)
#: rotor speed range Omega of a design [rad/s] (0 to about 10500 rpm)
ROTOR_RANGE_RAD_S = (0.0, 1100.0)


@dataclass(frozen=True)
class Schedule:
    """A phase-shift angle tabulated against the resonant frequency.

    Attributes
    ----------
    frequency_rad_s : tuple of float
        Strictly increasing breakpoints in resonant frequency w0 [rad/s].
    theta_rad : tuple of float
        Phase-shift angle theta of eq. (12) at each breakpoint [rad].
    interpolate : bool
        False: piecewise constant, ``theta_rad[i]`` for
        ``frequency_rad_s[i] <= w0 < frequency_rad_s[i + 1]``, the first value below the
        first breakpoint and the last value above the last one.
        True: linear between breakpoints, clamped to the end values outside them.
    """

    frequency_rad_s: tuple[float, ...]
    theta_rad: tuple[float, ...]
    interpolate: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency_rad_s", tuple(float(w) for w in self.frequency_rad_s))
        object.__setattr__(self, "theta_rad", tuple(float(t) for t in self.theta_rad))
        f = np.asarray(self.frequency_rad_s)
        if f.ndim != 1 or f.size == 0 or f.size != len(self.theta_rad):
            raise ValueError(
                f"Schedule needs as many frequencies as angles, at least one: got "
                f"{f.size} frequencies and {len(self.theta_rad)} angles"
            )
        if np.any(np.diff(f) <= 0) or not np.all(np.isfinite(f)):
            raise ValueError(
                f"Schedule frequencies must be finite and strictly increasing: {self.frequency_rad_s}"
            )

    def theta(self, w_rad_s):
        """Phase-shift angle at resonant frequency ``w_rad_s``.

        Parameters
        ----------
        w_rad_s : float or array_like
            Resonant frequency w0 [rad/s].

        Returns
        -------
        float or ndarray
            theta [rad], the shape of ``w_rad_s``.
        """
        w = np.asarray(w_rad_s, dtype=float)
        f = np.asarray(self.frequency_rad_s, dtype=float)
        th = np.asarray(self.theta_rad, dtype=float)
        if self.interpolate:
            out = np.interp(w, f, th)
        else:
            index = np.clip(np.searchsorted(f, w, side="right") - 1, 0, f.size - 1)
            out = th[index]
        return out if out.ndim else float(out)


_HALF_PI = math.pi / 2

# The paper's schedules as (breakpoints, angles): eq. (34) for the current loop and eq. (35) for
# the speed loop in gimbal speed omega, eq. (36) in rotor speed Omega. Below 0.1 rad/s the paper
# switches the gimbal-speed resonators off; a Schedule only gives their phase, so the tables start
# at 0 and the switch-off is the simulator's fade.
_PAPER_CURRENT = ((0.0, 6.5), (-_HALF_PI, 0.0))  # eq. (34), in omega
_PAPER_SPEED = ((0.0, 6.3), (-_HALF_PI, 0.0))  # eq. (35), in omega
_PAPER_EXTERNAL = ((0.0, 382.0, 910.0), (-_HALF_PI, 0.0, _HALF_PI))  # eq. (36), in Omega


def paper_schedule(resonator: ResonatorDef | str, pole_pairs: int = 10) -> Schedule:
    """The paper's phase schedule, eqs. (34)-(36), for a resonator of the bank, in resonant frequency.

    The paper states eqs. (34) and (35) in gimbal speed omega for its current resonators at 6 p omega
    and 12 p omega and its speed resonator at 60 omega; here the breakpoints are scaled to each
    resonator's frequency (6.5 rad/s -> 390 and 780 rad/s for 6 p and 12 p with p = 10). Eq. (36)
    is in rotor speed Omega, the resonant frequency of the order-1 external resonator; its phase
    follows arg G'cv0 at the resonant frequency, so an external row of any order takes its
    breakpoints as they are (scaled by the order, a 2 Omega row would leave eq. 33 from about 680
    to 1790 rad/s). At a breakpoint the new value holds (eq. 36 puts 382 and 910 rad/s in the
    lower segment; a single point, immaterial).

    Parameters
    ----------
    resonator : ResonatorDef or str
        The resonator, or its derived name (``current_elec_6``, ``speed_ext_1``, ...).
    pole_pairs : int
        p, pole pairs (``motor.pole_pairs``; the paper's motor has 10).

    Returns
    -------
    Schedule
        Piecewise-constant theta [rad] against resonant frequency [rad/s].
    """
    if isinstance(resonator, str):
        parsed = parse_name(resonator)
        if parsed is None:
            raise ValueError(
                f"resonator {resonator!r} is unknown: expected a name <loop>_<elec|mech|ext>_<order> "
                f"such as current_elec_6 or speed_ext_1"
            )
        resonator = ResonatorDef(*parsed, gain=0.0)
    if resonator.external:
        speeds, angles = _PAPER_EXTERNAL
    else:
        speeds, angles = _PAPER_CURRENT if resonator.loop == "current" else _PAPER_SPEED
    scale = 1 if resonator.external else resonator.multiple(pole_pairs)
    return Schedule(tuple(scale * w for w in speeds), angles, interpolate=False)


def load_schedules(path, cfg) -> dict[str, Schedule]:
    """Schedules from the ``[schedules.<name>]`` tables of a TOML file (a config file may hold them).

    Each table is named for a resonator of ``cfg``'s bank, or is a table that a ``[[resonator]]``
    row names as its ``schedule``. Other tables (the ``[design]`` record, a
    configuration's sections) are not read. Each has ``frequency_rad_s`` and ``theta_rad`` (lists
    of one length) and optionally ``interpolate`` (default false). The result holds those tables
    only: the resonators without one keep their row's schedule.
    """
    where = f"schedule file {str(path)!r}"
    tables = read_toml(path, "schedule").get("schedules", {})
    if not isinstance(tables, dict) or not all(isinstance(t, dict) for t in tables.values()):
        raise InputError(f"{where}: expected [schedules.<name>] tables")
    defs = bank(cfg)
    named = {d.schedule for d in defs} - {"paper", "auto"}
    out = {}
    keys = {"frequency_rad_s", "theta_rad", "interpolate"}
    for name, table in tables.items():
        if name not in named and name not in {d.name for d in defs}:
            raise InputError(
                f"{where}: [schedules.{name}] is for no resonator: expected one of "
                f"{', '.join(d.name for d in defs)}"
                + (f" or a row's schedule name ({', '.join(sorted(named))})" if named else "")
            )
        section = f"{where}: [schedules.{name}]"
        if set(table) - keys or not {"frequency_rad_s", "theta_rad"} <= set(table):
            raise InputError(
                f"{section} has keys {sorted(table)}: expected frequency_rad_s, theta_rad and "
                f"optionally interpolate"
            )
        if not isinstance(table.get("interpolate", False), bool):
            raise InputError(
                f"{section}: interpolate = {table['interpolate']!r} is invalid: expected true or false"
            )
        try:
            out[name] = Schedule(
                table["frequency_rad_s"], table["theta_rad"], table.get("interpolate", False)
            )
        except (TypeError, ValueError) as exc:
            raise InputError(f"{section} is invalid: {exc}") from None
    return out


@dataclass(frozen=True)
class DesignRecord:
    """What a design was computed for and what its analysis found: the ``[design]`` table of a schedule file.

    Attributes
    ----------
    omega_range_rad_s : (float, float)
        The gimbal-speed envelope |omega| the design was computed for [rad/s].
    rotor_range_rad_s : (float, float)
        The rotor-speed envelope Omega [rad/s].
    stable : bool
        The envelope scan's verdict on the complete discrete loop (`mprc.analysis.envelope`).
    worst_spectral_radius : float
        Its largest closed-loop spectral radius over the envelope [-] (below 1: stable).
    saturates : bool
        Some envelope point is predicted to need more voltage or current than the drive's limits
        (`mprc.analysis.saturation`).
    """

    omega_range_rad_s: tuple[float, float]
    rotor_range_rad_s: tuple[float, float]
    stable: bool
    worst_spectral_radius: float
    saturates: bool

    def as_dict(self) -> dict:
        """The ``[design]`` table (and ``mprc design --json``'s ``envelope``)."""
        return {
            "omega_range_rad_s": list(self.omega_range_rad_s),
            "rotor_range_rad_s": list(self.rotor_range_rad_s),
            "stable": self.stable,
            "worst_spectral_radius": self.worst_spectral_radius,
            "saturates": self.saturates,
        }


def load_design_record(path) -> DesignRecord | None:
    """The ``[design]`` table of a schedule or configuration TOML file, None if it has none."""
    where = f"file {str(path)!r}: [design]"
    table = read_toml(path, "schedule").get("design")
    if table is None:
        return None
    kinds = {
        "omega_range_rad_s": "positive range",
        "rotor_range_rad_s": "range",
        "stable": bool,
        "worst_spectral_radius": float,
        "saturates": bool,
    }
    if not isinstance(table, dict) or set(table) != set(kinds):
        keys = sorted(table) if isinstance(table, dict) else table
        raise InputError(f"{where} has keys {keys}: expected {', '.join(kinds)}")
    for key, kind in kinds.items():
        value = table[key]
        if kind in ("range", "positive range"):  # the gimbal speeds are spaced geometrically: above 0
            ok = (
                isinstance(value, list)
                and len(value) == 2
                and all(_is_number(v) for v in value)
                and 0 <= value[0] <= value[1]
                and (value[0] > 0 or kind == "range")
            )
        elif kind is float:
            ok = _is_number(value) and value >= 0
        else:
            ok = isinstance(value, bool)
        if not ok:
            expected = {
                "range": "[low, high] with 0 <= low <= high",
                "positive range": "[low, high] with 0 < low <= high",
                float: "a finite number >= 0",
                bool: "true or false",
            }[kind]
            raise InputError(f"{where}: {key} = {value!r} is invalid: expected {expected}")
    return DesignRecord(
        (float(table["omega_range_rad_s"][0]), float(table["omega_range_rad_s"][1])),
        (float(table["rotor_range_rad_s"][0]), float(table["rotor_range_rad_s"][1])),
        table["stable"],
        float(table["worst_spectral_radius"]),
        table["saturates"],
    )


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def save_schedules(schedules: dict[str, Schedule], path, record: DesignRecord | None = None) -> None:
    """Write ``schedules`` as ``[schedules.<name>]`` tables (the format of ``load_schedules``) and,
    given, the ``record`` of their design as the ``[design]`` table (`load_design_record`)."""
    tables = {
        name: {
            "frequency_rad_s": list(s.frequency_rad_s),
            "theta_rad": list(s.theta_rad),
            "interpolate": s.interpolate,
        }
        for name, s in schedules.items()
    }
    data = {"schedules": tables} | ({"design": record.as_dict()} if record is not None else {})
    write_text_atomic(path, tomli_w.dumps(data))
