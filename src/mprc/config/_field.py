"""A configuration field (`Field`) and a table's row (`Row`), with their checks; the schema is
`mprc.config._schema`."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

from mprc.errors import InputError


class ConfigError(InputError):
    """Invalid configuration: the message names the field, the value and the valid range."""


@dataclass(frozen=True)
class Field:
    """One configuration parameter.

    Attributes
    ----------
    name : str - dotted key, ``section.symbol_unit``
    default : value of the ``paper`` preset
    kind : one of ``float``, ``int``, ``bool``, ``choice``, ``name`` (one of ``choices`` or any
        identifier), ``floats`` (a list of floats), ``table`` (a list of rows, each a dict of the
        ``columns``: a TOML ``[[name]]`` array)
    lo, hi : float - inclusive valid range for numbers (list entries too)
    doc : str - meaning, unit and source
    choices : tuple of str - for ``choice`` fields (and the keywords of a ``name`` field)
    max_len : int - for ``floats`` fields, and the most rows of a ``table`` (its C capacity)
    lo_open : bool - True when ``lo`` itself is not allowed (a strictly positive quantity)
    columns : tuple of Field - for ``table`` fields: one per column (its default is used when a
        row leaves it out; None: the row must give it, unless ``optional``)
    key : str or tuple of str - for ``table`` fields: the column (or columns) no two rows may share
    optional : bool - for a column: a row may leave it out, and then it is None (a default that
        depends on other fields, resolved where it is used)
    """

    name: str
    default: Any
    kind: str
    doc: str
    lo: float = -math.inf
    hi: float = math.inf
    choices: tuple[str, ...] = ()
    max_len: int = 0
    lo_open: bool = False
    columns: tuple["Field", ...] = ()
    key: str | tuple[str, ...] = ""
    optional: bool = False

    def range_text(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "name":
            return "a name of letters, digits and _ (" + ", ".join(self.choices) + " or a table's name)"
        if self.kind == "table":
            cols = "; ".join(f"{col.name}{_default_text(col)}: {col.range_text()}" for col in self.columns)
            return f"at most {self.max_len} [[{self.name}]] rows of {cols}"
        left = "(" if self.lo_open else "["
        rng = f"{left}{self.lo:g}, {self.hi:g}]"
        if self.kind == "floats":
            return f"a list of at most {self.max_len} numbers in {rng}"
        return f"{'an integer' if self.kind == 'int' else 'a number'} in {rng}"

    def check(self, value: Any) -> Any:
        """Return ``value`` converted to this field's type, or raise ConfigError."""
        bad = ConfigError(f"{self.name} = {value!r} is invalid: expected {self.range_text()}")
        if self.kind == "bool":
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.lower() in ("true", "false", "1", "0", "on", "off"):
                return value.lower() in ("true", "1", "on")
            raise bad
        if self.kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return value
            raise bad
        if self.kind == "name":
            if isinstance(value, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", value):
                return value
            raise bad
        if self.kind == "table":
            return self._rows(value)
        if self.kind == "floats":
            if isinstance(value, str):
                value = [v for v in value.strip("[] ").split(",") if v.strip()]
            if not isinstance(value, (list, tuple)) or len(value) > self.max_len:
                raise bad
            return [self._number(v, bad, as_int=False) for v in value]
        return self._number(value, bad, as_int=self.kind == "int")

    def _rows(self, value: Any) -> tuple["Row", ...]:
        """A table's rows, checked: each names its row as ``name[i]`` (counted from 1, as in the file)."""
        if isinstance(value, str):
            raise ConfigError(
                f"{self.name} = {value!r} is invalid: expected [[{self.name}]] rows in a "
                f"config file, or one cell as --set '{self.name}[1].{self.columns[0].name}=...'"
            )
        if isinstance(value, dict) or not isinstance(value, (list, tuple)):
            raise ConfigError(
                f"{self.name} = {value!r} is invalid: expected a list of rows ([[{self.name}]] "
                f"tables) with keys {', '.join(c.name for c in self.columns)}"
            )
        if len(value) > self.max_len:
            header = (
                "core/control/include/mprc/servo.h"
                if self.name == "resonator"
                else "core/sim/include/mprc/plant.h"
            )
            raise ConfigError(
                f"{self.name} has {len(value)} rows: expected at most {self.max_len} (the C "
                f"core's capacity, {header})"
            )
        names = [col.name for col in self.columns]
        rows, seen = [], {}
        for i, row in enumerate(value, start=1):
            where = f"{self.name}[{i}]"
            if not isinstance(row, dict):
                raise ConfigError(
                    f"{where} = {row!r} is invalid: expected a row with keys {', '.join(names)}"
                )
            for k in row:
                if k not in names:
                    raise ConfigError(f"{where}.{k} is unknown: expected keys {', '.join(names)}")
            checked = {}
            for col in self.columns:
                if col.name not in row:
                    if col.default is None and not col.optional:
                        raise ConfigError(f"{where}.{col.name} is missing: expected {col.range_text()}")
                    checked[col.name] = col.default
                    continue
                if col.optional and row[col.name] is None:  # left out (a row read back)
                    checked[col.name] = None
                    continue
                try:
                    checked[col.name] = col.check(row[col.name])
                except ConfigError:
                    raise ConfigError(
                        f"{where}.{col.name} = {row[col.name]!r} is invalid: expected {col.range_text()}"
                    ) from None
            keys = (self.key,) if isinstance(self.key, str) else self.key
            k = tuple(checked[c] for c in keys) if len(keys) > 1 else checked[keys[0]]
            if k in seen:
                what = " and ".join(keys)
                hint = "add the amplitudes" if len(keys) == 1 else "one resonator per loop, angle and order"
                raise ConfigError(
                    f"{where} repeats {self.name}[{seen[k]}]: {what} = {k!r} is invalid "
                    f"(expected one row per {what}; {hint})"
                )
            seen[k] = i
            rows.append(Row(checked))
        return tuple(rows)

    def _number(self, value: Any, bad: ConfigError, as_int: bool) -> float | int:
        if isinstance(value, bool):
            raise bad
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise bad from None
        if not math.isfinite(number) or number < self.lo or number > self.hi:
            raise bad
        if self.lo_open and number == self.lo:
            raise bad
        if as_int:
            if number != int(number):
                raise bad
            return int(number)
        return number


class Row(dict):
    """One row of a ``table`` field: a read-only, hashable dict of its columns."""

    def __hash__(self):
        return hash(tuple(self.items()))

    def _readonly(self, *args, **kwargs):
        raise TypeError("a configuration row is read-only: use Config.replace")

    __setitem__ = __delitem__ = update = pop = popitem = clear = setdefault = _readonly

    def __reduce__(self):  # copy, deepcopy and pickle rebuild it from its items (not by setting them)
        return (Row, (dict(self),))


def _default_text(col: Field) -> str:
    if col.optional:
        return " (optional)"
    if col.default is None:
        return ""
    return (
        f" (default {col.default:g})"
        if isinstance(col.default, (int, float))
        else f" (default {col.default})"
    )


def table_field(name, default, doc, columns, key, max_len):
    """A ``table`` field: rows of ``columns`` (each a Field), no two sharing ``key``, at most
    ``max_len``; ``default`` is its rows, stored with every column filled in."""
    field = Field(name, (), "table", doc, max_len=max_len, columns=tuple(columns), key=key)
    return dataclasses.replace(field, default=field.check(list(default)))


def number_field(name, default, doc, lo=-math.inf, hi=math.inf, lo_open=False):
    """A ``float`` field in [lo, hi] ((lo, hi] with ``lo_open``)."""
    return Field(name, default, "float", doc, lo, hi, lo_open=lo_open)


def integer_field(name, default, doc, lo, hi):
    """An ``int`` field in [lo, hi]."""
    return Field(name, default, "int", doc, lo, hi)


def switch_field(name, default, doc):
    """A ``bool`` field: on or off."""
    return Field(name, default, "bool", doc)


def choice_field(name, default, doc, choices):
    """A ``choice`` field: one of ``choices``."""
    return Field(name, default, "choice", doc, choices=tuple(choices))


def name_field(name, default, doc, keywords):
    """A ``name`` field: one of ``keywords`` or any identifier (the name of a table elsewhere)."""
    return Field(name, default, "name", doc, choices=tuple(keywords))


def optional_number_field(name, doc, lo=-math.inf, hi=math.inf):
    """A table's ``float`` column in [lo, hi] that a row may leave out (then None)."""
    return Field(name, None, "float", doc, lo, hi, optional=True)


def numbers_field(name, default, doc, lo, hi, max_len):
    """A ``floats`` field: a list of at most ``max_len`` numbers, each in [lo, hi]."""
    return Field(name, list(default), "floats", doc, lo, hi, max_len=max_len)
