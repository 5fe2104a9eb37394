"""The units a log's channels may come in, each with the SI unit mprc names it and the factor to it.

A unit is taken from the file where it has them (MF4's own, a CSV header's ``name [unit]`` or
``name (unit)``), from a channel name's suffix (``omega_rad_s``, ``speed_rpm``, ``bus_mV``), or from
what the caller gives (``mprc analyze --unit NAME=UNIT``). "Hz" is refused: as the unit of a speed it
may mean turns per second or a frequency in rad/s over 2 pi, so give ``rev/s`` or ``rad/s`` instead.
"""

from __future__ import annotations

import math

from mprc.errors import InputError
from mprc.units import RPM

__all__ = ["UNITS", "to_si", "unit_from_name", "split_header"]

_REV = 2.0 * math.pi
_DEG = math.pi / 180.0

#: unit as written -> (SI unit as mprc names it, factor to it)
UNITS: dict[str, tuple[str, float]] = {
    # speeds
    "rad/s": ("rad_s", 1.0),
    "rad_s": ("rad_s", 1.0),
    "rad/sec": ("rad_s", 1.0),
    "rev/s": ("rad_s", _REV),
    "rev_s": ("rad_s", _REV),
    "rps": ("rad_s", _REV),
    "turn/s": ("rad_s", _REV),
    "turns/s": ("rad_s", _REV),
    "rpm": ("rad_s", RPM),
    "rev/min": ("rad_s", RPM),
    "r/min": ("rad_s", RPM),
    "deg/s": ("rad_s", _DEG),
    "deg_s": ("rad_s", _DEG),
    "°/s": ("rad_s", _DEG),
    # angles
    "rad": ("rad", 1.0),
    "deg": ("rad", _DEG),
    "°": ("rad", _DEG),
    "degree": ("rad", _DEG),
    "rev": ("rad", _REV),
    "turn": ("rad", _REV),
    "turns": ("rad", _REV),
    # currents, voltages, torques
    "A": ("A", 1.0),
    "mA": ("A", 1e-3),
    "V": ("V", 1.0),
    "mV": ("V", 1e-3),
    "Nm": ("Nm", 1.0),
    "N m": ("Nm", 1.0),
    "N.m": ("Nm", 1.0),
    "N*m": ("Nm", 1.0),
    "N·m": ("Nm", 1.0),
    "mNm": ("Nm", 1e-3),
    "mN m": ("Nm", 1e-3),
    "mN.m": ("Nm", 1e-3),
    # times
    "s": ("s", 1.0),
    "ms": ("s", 1e-3),
    "us": ("s", 1e-6),
    "µs": ("s", 1e-6),
    # none: dimensionless, or kept as read
    "": ("", 1.0),
}

#: the units written without spaces or signs, as a channel name may end in (``_rad_s``, ``_rpm``),
#: the longest first so that ``_rad_s`` wins over ``_s``
_SUFFIXES = sorted(
    (u for u in UNITS if u and u.replace("_", "").isalpha() and u.isascii()), key=len, reverse=True
)


def to_si(unit: str, channel: str) -> tuple[str, float]:
    """The SI unit and factor of ``unit`` (case-insensitive where that is unambiguous: "RPM"); an
    InputError naming the known units for one that is not in `UNITS` (and for "Hz")."""
    text = unit.strip()
    if text in UNITS:
        return UNITS[text]
    folded = [u for u in UNITS if u.lower() == text.lower()]
    if len(folded) == 1:
        return UNITS[folded[0]]
    why = "is ambiguous for a speed (give rev/s or rad/s)" if text.lower() == "hz" else "is not a known unit"
    raise InputError(
        f"unit {unit!r} of channel {channel!r} {why}; known units: {', '.join(u for u in UNITS if u)} "
        f'(or "" to keep the values as read)'
    )


def unit_from_name(name: str) -> str:
    """The unit a channel name ends in (``omega_rad_s`` -> ``rad_s``, ``speed_rpm`` -> ``rpm``), or ""."""
    return next((u for u in _SUFFIXES if name.endswith("_" + u)), "")


def split_header(text: str) -> tuple[str, str | None]:
    """A CSV header cell's name and unit: ``"speed [rpm]"`` and ``"speed (rpm)"`` -> ("speed", "rpm");
    a cell without one -> (the cell, None)."""
    text = text.strip()
    for left, right in ("[]", "()"):
        if text.endswith(right) and left in text:
            name, _, unit = text[:-1].rpartition(left)
            if name.strip():
                return name.strip(), unit.strip()
    return text, None
