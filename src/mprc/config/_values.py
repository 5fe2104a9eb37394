"""`Config`: a validated set of values of the schema's fields, with ``name[i].column`` cells
written into their tables."""

from __future__ import annotations

import difflib
import math
import re
from typing import Any

from mprc.config._field import ConfigError, Row
from mprc.config._schema import BY_NAME, SCHEMA
from mprc.config.bank import bank
from mprc.config.capacities import (
    ESO_HARMONICS_MAX,
    ESO_ORDER_MAX,
    FF_BINS_MAX,
    FF_BINS_MIN,
    RC_BINS_MAX,
    RC_BINS_MIN,
)


class Config:
    """A validated set of parameter values, keyed by dotted field name.

    ``cfg["motor.R_s_ohm"]`` reads a value; ``cfg.replace({...})`` returns a new Config.
    Derived quantities (``psi_f_Wb``, ``n_cogging``, sampling periods) are properties.
    """

    def __init__(self, values: dict[str, Any] | None = None, _base: dict[str, Any] | None = None):
        merged = dict(_base) if _base is not None else {f.name: f.default for f in SCHEMA}
        cells = {}
        for key, value in (values or {}).items():
            cell = CELL.fullmatch(key)
            if cell and cell[1] in BY_NAME and BY_NAME[cell[1]].kind == "table":
                cells[key] = (cell[1], int(cell[2]), cell[3], value)
                continue
            if key not in BY_NAME:
                raise ConfigError(_unknown(key))
            merged[key] = BY_NAME[key].check(value)
        if cells:
            _set_cells(merged, cells)
        self._values = merged
        self._check_consistency()

    def __getitem__(self, key: str) -> Any:
        if key not in self._values:
            raise KeyError(_unknown(key))
        return self._values[key]

    def as_dict(self) -> dict[str, Any]:
        return dict(self._values)

    def replace(self, values: dict[str, Any]) -> "Config":
        """A new Config: ``values`` over these (a table given replaces its rows as a whole)."""
        return Config(values, _base=self._values)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and other._values == self._values

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._values.items() if v != BY_NAME[k].default}
        return f"Config({changed})"

    # --- derived quantities --------------------------------------------------------------------
    @property
    def psi_f_Wb(self) -> float:
        """PM flux linkage psi_f = K_T / (1.5 p) [Wb]."""
        return self["motor.K_T_Nm_per_A"] / (1.5 * self["motor.pole_pairs"])

    @property
    def n_cogging(self) -> int:
        """Nco, cogging periods per mechanical turn: ``disturbance.cogging_order``, or when that is 0
        lcm(2p, slots)."""
        return self["disturbance.cogging_order"] or math.lcm(
            2 * self["motor.pole_pairs"], self["motor.slots"]
        )

    @property
    def rotor_torques(self) -> tuple[Row, ...]:
        """Every periodic torque at an order of the rotor angle, rows of ``order``, ``JrAr_kgm2``,
        ``T_Nm``, ``phase_rad`` (the torque is ``-(JrAr Omega^2 + T) sin(order phi_r + phase)``): first
        the unbalance of eq. (4) from ``rotor.JrAr_kgm2`` and ``rotor.phase_rad``, then the
        ``rotor_torque`` rows. Switched off with ``disturbance.gyro`` this is still the list."""
        first = Row(
            {
                "order": 1,
                "JrAr_kgm2": self["rotor.JrAr_kgm2"],
                "T_Nm": 0.0,
                "phase_rad": self["rotor.phase_rad"],
            }
        )
        return (first,) + tuple(self["rotor_torque"])

    def disturbance_orders(self) -> tuple[list[int], list[int]]:
        """The multiples of the gimbal angle theta and of the rotor angle phi_r at which the
        configured disturbances are periodic: the enabled rows with a non-zero amplitude, cogging
        ``n Nco``, flux ``k p`` (electrical order k), load ``m``; the rotor torques ``m`` (the
        unbalance: 1); each sorted, without repeats."""
        p, theta, rotor = self["motor.pole_pairs"], set(), set()
        if self["disturbance.cogging"]:
            theta |= {r["n"] * self.n_cogging for r in self["cogging"] if r["T_Nm"]}
        if self["disturbance.flux"]:
            theta |= {r["order"] * p for r in self["flux"] if r["psi_d_Wb"] or r["psi_q_Wb"]}
        if self["disturbance.load"]:
            theta |= {r["order"] for r in self["load"] if r["T_Nm"]}
        if self["disturbance.gyro"]:
            rotor |= {r["order"] for r in self.rotor_torques if r["JrAr_kgm2"] or r["T_Nm"]}
        return sorted(theta), sorted(rotor)

    @property
    def T_current_s(self) -> float:
        """Current-loop sampling period [s]."""
        return 1.0 / self["sampling.f_current_Hz"]

    @property
    def speed_divider(self) -> int:
        """Current-loop ticks per speed-loop sample."""
        return round(self["sampling.f_current_Hz"] / self["sampling.f_speed_Hz"])

    @property
    def T_speed_s(self) -> float:
        """Speed-loop sampling period [s]."""
        return self.speed_divider * self.T_current_s

    def _check_consistency(self) -> None:
        f_i, f_v = self["sampling.f_current_Hz"], self["sampling.f_speed_Hz"]
        ratio = f_i / f_v
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ConfigError(
                f"sampling.f_speed_Hz = {f_v:g} is invalid: expected a number that divides "
                f"sampling.f_current_Hz = {f_i:g} (e.g. {f_i / 20:g})"
            )
        tau_e = min(self["motor.L_d_H"], self["motor.L_q_H"]) / self["motor.R_s_ohm"]
        step = self.T_current_s / self["sampling.rk4_substeps"]
        if step > tau_e:  # RK4 is accurate for h/tau well below 1 and unstable above 2.8
            raise ConfigError(
                f"sampling.f_current_Hz = {f_i:g} with sampling.rk4_substeps = {self['sampling.rk4_substeps']} "
                f"is invalid: the plant step {step:.3g} s must not exceed the electrical time constant "
                f"L/R = {tau_e:.3g} s (raise sampling.rk4_substeps to at least {math.ceil(self.T_current_s / tau_e)})"
            )
        if self["sampling.speed_delay_ticks"] > self.speed_divider:
            raise ConfigError(
                f"sampling.speed_delay_ticks = {self['sampling.speed_delay_ticks']} is invalid: "
                f"expected an integer in [0, {self.speed_divider}] (one speed period)"
            )
        n_ff = len(self["ff.table_A"])
        if n_ff and (n_ff < FF_BINS_MIN or n_ff & (n_ff - 1)):
            raise ConfigError(
                f"ff.table_A has {n_ff} entries: expected a power of two in "
                f"[{FF_BINS_MIN}, {FF_BINS_MAX}] (or none)"
            )
        orders = [(key, v) for key in ("eso.mechanical_orders", "eso.external_orders") for v in self[key]]
        for key, v in orders:
            if v != int(v):
                raise ConfigError(
                    f"{key} = {self[key]} is invalid: expected integer orders in [1, {ESO_ORDER_MAX}]"
                )
        if len(orders) > ESO_HARMONICS_MAX:
            raise ConfigError(
                f"eso.mechanical_orders and eso.external_orders hold {len(orders)} orders: expected at "
                f"most {ESO_HARMONICS_MAX} in all (the C core's capacity, core/control/include/mprc/eso.h)"
            )
        if self["eso.harmonics"] == "orders" and not orders:
            raise ConfigError(
                "eso.harmonics = 'orders' is invalid with eso.mechanical_orders = [] and "
                "eso.external_orders = []: expected at least one order (or eso.harmonics = none)"
            )
        for key in ("rc.bins", "rc.rotor_bins"):
            n = self[key]
            if n & (n - 1):
                raise ConfigError(
                    f"{key} = {n} is invalid: expected a power of two in [{RC_BINS_MIN}, {RC_BINS_MAX}] "
                    f"({RC_BINS_MIN}, {2 * RC_BINS_MIN}, ..., {RC_BINS_MAX})"
                )
        if self["mprc.fade_high_rad_s"] <= self["mprc.fade_low_rad_s"]:
            raise ConfigError(
                f"mprc.fade_high_rad_s = {self['mprc.fade_high_rad_s']:g} is invalid: expected a number "
                f"above mprc.fade_low_rad_s = {self['mprc.fade_low_rad_s']:g}"
            )
        p = self["motor.pole_pairs"]
        for i, d in enumerate(bank(self), start=1):
            if d.low_speed != "none" and d.fade_high_rad_s <= d.fade_low_rad_s:
                raise ConfigError(
                    f"resonator[{i}].fade_high_rad_s = {d.fade_high_rad_s:g} is invalid: expected "
                    f"a number above its fade_low_rad_s = {d.fade_low_rad_s:g}"
                )
            if d.multiple(p) > 1_000_000:
                raise ConfigError(
                    f"resonator[{i}].order = {d.order} is invalid: with motor.pole_pairs = {p} its "
                    f"electrical order is {d.multiple(p)} times the gimbal speed, expected at most 1e6"
                )


#: ``name[i].column`` of a table cell (``--set flux[1].psi_d_Wb=1e-3``), rows counted from 1
CELL = re.compile(r"([a-z_]+)\[(\d+)\]\.([A-Za-z_0-9]+)")


def _set_cells(merged: dict[str, Any], cells: dict[str, tuple[str, int, str, Any]]) -> None:
    """``name[index].column = value`` cells into the tables of ``merged`` (rows counted from 1; an
    index past the last row adds rows, each right after the last: no row between is left empty),
    each table checked once all its cells are in."""
    tables: dict[str, list[dict[str, Any]]] = {}
    for key, (name, index, column, value) in sorted(cells.items(), key=lambda kv: kv[1][1]):
        rows = tables.setdefault(name, [dict(r) for r in merged[name]])
        n, capacity = len(rows), BY_NAME[name].max_len
        last = min(n + 1, capacity)  # the rows there are, and a new one at the end within the capacity
        if not 1 <= index <= last:
            allowed = [f"the existing row{f's 1 to {n}' if n > 1 else ' 1'}"] if n else []
            allowed += [f"{n + 1} for a new row at the end"] if n < capacity else []
            raise ConfigError(
                f"{key} = {value!r} is invalid: {name} has {n} row{'s' * (n != 1)}, expected a row "
                f"from 1 to {last} ({', or '.join(allowed)}; rows are counted from 1, at most "
                f"{capacity}: the C core's capacity)"
            )
        if index == len(rows) + 1:
            rows.append({})
        rows[index - 1][column] = value
    for name, rows in tables.items():
        merged[name] = BY_NAME[name].check(rows)


def _unknown(key: str) -> str:
    """Why ``key`` is refused, and the keys allowed in its place: a table's columns (its cells are
    ``name[i].column``), the keys of its section, or the sections."""
    section = key.split(".")[0]
    field = BY_NAME.get(section)
    if field is not None and field.kind == "table":
        column = key.split(".", 1)[1] if "." in key else field.columns[0].name
        if column not in (c.name for c in field.columns):
            column = field.columns[0].name
        return (
            f"unknown configuration key {key!r}: {section} is a list of [[{section}]] rows with keys "
            f"{', '.join(c.name for c in field.columns)} (one cell: {section}[1].{column})"
        )
    keys = [f.name for f in SCHEMA if f.name.split(".")[0] == section and f.kind != "table"]
    close = difflib.get_close_matches(key, keys or BY_NAME, n=1, cutoff=0.8)
    guess = f" (did you mean {close[0]!r}?)" if close else ""
    if keys:
        return f"unknown configuration key {key!r}{guess}: expected one of {', '.join(keys)}"
    sections = dict.fromkeys(f.name.split(".")[0] for f in SCHEMA if f.kind != "table")
    tables = [f.name for f in SCHEMA if f.kind == "table"]
    return (
        f"unknown configuration key {key!r}{guess}: expected section.key of a section "
        f"{', '.join(sections)}, or a cell name[i].column of a table {', '.join(tables)} "
        f"(`mprc params` lists every key)"
    )
