"""The servo's configuration: every parameter declared once with its unit, range and meaning
(`SCHEMA`, `Field`), a validated set of values (`Config`), the built-in presets (`preset`,
`PRESETS`, `DEFAULT_PRESET`) and TOML files (`load_config`, `save_config`, `parse_overrides`).

Beside them: the resonator bank's declaration (`mprc.config.bank`), the phase schedule files and
the design's record (`mprc.config.schedules`), the C core's capacities (`mprc.config.capacities`)
and the TOML reader (`mprc.config.toml_io`). The names below are this package's public API; the
``_``-modules behind them are not.
"""

from mprc.config._field import ConfigError, Field, Row
from mprc.config._files import load_config, parse_overrides, save_config
from mprc.config._presets import DEFAULT_PRESET, PRESETS, preset
from mprc.config._schema import BY_NAME, SCHEMA
from mprc.config._values import CELL, Config

__all__ = [
    "ConfigError",
    "Field",
    "Row",
    "SCHEMA",
    "BY_NAME",
    "CELL",
    "Config",
    "PRESETS",
    "DEFAULT_PRESET",
    "preset",
    "load_config",
    "save_config",
    "parse_overrides",
]
