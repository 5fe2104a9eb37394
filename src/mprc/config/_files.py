"""Configuration files: TOML read over a base configuration, written complete or not at all, and
``--set KEY=VALUE`` overrides."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import tomli_w

from mprc.config._field import ConfigError
from mprc.config._presets import DEFAULT_PRESET, preset
from mprc.config._schema import BY_NAME
from mprc.config._values import Config
from mprc.config.toml_io import read_toml
from mprc.outputs import write_text_atomic


def load_config(path: str | Path, base: Config | None = None) -> Config:
    """Read a TOML file of ``[section] symbol_unit = value`` tables and ``[[name]]`` rows over ``base``
    (default: the ``DEFAULT_PRESET``). A table given replaces the base's rows as a whole."""
    data = read_toml(path, "config")
    flat: dict[str, Any] = {}
    data.pop("schedules", None)  # phase schedules: mprc.config.schedules.load_schedules reads them
    data.pop("design", None)  # the design's record: mprc.config.schedules.load_design_record reads it
    for section, table in data.items():
        field = BY_NAME.get(section)
        if field is not None and field.kind == "table" and not isinstance(table, dict):
            flat[section] = table  # [[section]] rows
            continue
        if not isinstance(table, dict):
            raise ConfigError(f"config file {str(path)!r}: top-level key {section!r} must be a [table]")
        for key, value in table.items():
            flat[f"{section}.{key}"] = value
    return (base or preset(DEFAULT_PRESET)).replace(flat)


def save_config(config: Config, path: str | Path) -> None:
    """Write ``config`` as TOML, one table per section (complete or not at all: through a
    temporary file in the same folder, renamed)."""
    tables: dict[str, dict[str, Any]] = {}
    empty, rows = {}, []
    for key, value in config.as_dict().items():
        if BY_NAME[key].kind == "table":  # [[key]] rows at the end; `key = []` at the top when none
            if value:
                rows += [
                    f"\n[[{key}]]\n" + tomli_w.dumps({k: v for k, v in row.items() if v is not None})
                    for row in value
                ]  # an optional column left out is left out
            else:
                empty[key] = []
            continue
        section, name = key.split(".", 1)
        tables.setdefault(section, {})[name] = value
    text = (tomli_w.dumps(empty) + "\n" if empty else "") + tomli_w.dumps(tables) + "".join(rows)
    write_text_atomic(path, text)


def parse_overrides(items: list[str], option: str = "--set") -> dict[str, Any]:
    """``["a.b=1", ...]`` from ``--set`` (or ``option``) into a dict; values are checked by Config."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{option} {item!r} is invalid: expected KEY=VALUE")
        out[key.strip()] = value.strip()
    return out
