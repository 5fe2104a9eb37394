"""The units of moteus' channels, by field name, as its tview logs carry them (no units in the file):
positions in revolutions, velocities in revolutions per second, currents in A, torques in N m,
voltages in V, temperatures in degrees C. A field whose unit is not known here is kept as read."""

from __future__ import annotations

from mprc.logs.units import unit_from_name

__all__ = ["field_units"]

#: a field's name (the last part of ``channel.field``) -> its unit (`mprc.logs.units.UNITS`)
_UNITS = {
    "position": "rev",
    "unwrapped_position": "rev",
    "control_position": "rev",
    "stop_position": "rev",
    "bounds_min": "rev",
    "bounds_max": "rev",
    "abs_position": "rev",
    "velocity": "rev/s",
    "velocity_filt": "rev/s",
    "control_velocity": "rev/s",
    "velocity_limit": "rev/s",
    "torque": "Nm",
    "feedforward_torque": "Nm",
    "maximum_torque": "Nm",
    "q_current": "A",
    "d_current": "A",
    "voltage": "V",
    "electrical_theta": "rad",
    "mode": "",
    "fault": "",
    "kp_scale": "",
    "kd_scale": "",
    "sin": "",
    "cos": "",
}

#: fields whose unit has no SI factor here (kept as read, the note naming the unit)
_KEPT = {"temperature": "degrees C", "motor_temperature": "degrees C", "power": "W"}
#: the same, by the field name's suffix
_KEPT_SUFFIXES = {"_C": "degrees C", "_c": "degrees C", "_W": "W"}


def field_units(names) -> tuple[dict[str, str], dict[str, str]]:
    """Each of the channels ``names`` (``[controller/]channel.field``): its moteus unit (a key of
    `mprc.logs.units.UNITS`; "" to keep it as read) by the field's name or its unit suffix
    (``q_A``, ``bus_V``, ``torque_Nm``), and a note for each one kept as read that names it."""
    units, notes = {}, {}
    for name in names:
        field = name.rpartition(".")[2]
        suffix = next((s for s in _KEPT_SUFFIXES if field.endswith(s)), None)
        if field in _UNITS:
            units[name] = _UNITS[field]
        elif unit_from_name(field):
            units[name] = unit_from_name(field)
        elif field in _KEPT or suffix:
            units[name] = ""
            kept = _KEPT.get(field) or _KEPT_SUFFIXES[suffix]
            notes[name] = f"{name}: in {kept} (moteus), kept as read"
        else:
            units[name] = ""
            notes[name] = f"{name}: unit not known, kept as read (give it: --unit {name}=UNIT)"
    return units, notes
