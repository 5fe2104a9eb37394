"""moteus tview's JSON-lines logs: one record per line, ``{"controller": ..., "timestamp": ...,
"channel": ..., "data": {...}}``, each channel at its own times. The numeric fields of a channel's
data are the channels ``channel.field`` (nested dicts: ``channel.a.b``); a log of several
controllers names them ``controller/channel.field``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mprc.errors import InputError
from mprc.logs.raw import Raw, bar, onto_first, select

__all__ = ["channels_of", "read"]


def _records(path: Path, progress: bool = False) -> dict[str, tuple[list[float], dict[str, list]]]:
    """The records of ``path`` by channel: its times and its fields' values (by flattened name)."""
    by_channel: dict[tuple, tuple[list[float], dict[str, list]]] = {}
    try:
        with open(path, "rb") as file, bar(path, progress, Path(path).stat().st_size) as shown:
            for n, line in enumerate(file, start=1):
                shown.update(len(line))
                if not line.strip():
                    continue
                try:
                    record = json.loads(line)
                    key = (record["controller"] if "controller" in record else None, str(record["channel"]))
                    t, data = float(record["timestamp"]), _flat(record["data"])
                except (ValueError, KeyError, TypeError, AttributeError):
                    raise InputError(
                        f"{path} line {n} is not a tview record: expected a JSON object with "
                        f"timestamp, channel and data (a dict of fields)"
                    ) from None
                times, fields = by_channel.setdefault(key, ([], {}))
                for name, value in data.items():
                    fields.setdefault(name, [np.nan] * len(times)).append(value)
                times.append(t)
                for values in fields.values():  # a field missing from this record
                    if len(values) < len(times):
                        values.append(np.nan)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    controllers = {controller for controller, _ in by_channel}
    named = {}
    for (controller, channel), (times, fields) in by_channel.items():
        prefix = f"{controller}/" if len(controllers) > 1 else ""
        named[f"{prefix}{channel}"] = (times, fields)
    return named


def _flat(data: dict, prefix: str = "") -> dict[str, float]:
    """The numeric fields of ``data`` (nested dicts flattened with dots), as floats."""
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        elif isinstance(value, (int, float)) or value is None:
            out[f"{prefix}{key}"] = np.nan if value is None else float(value)
    return out


def _series(records) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each channel's times and values, by ``channel.field``."""
    return {
        f"{channel}.{field}": (np.asarray(times), np.asarray(values, dtype=float))
        for channel, (times, fields) in records.items()
        for field, values in fields.items()
    }


def channels_of(path: Path, fmt: str = "tview-jsonl") -> list[str]:
    """The channel names of a tview JSON-lines log: ``channel.field``."""
    return list(_series(_records(path)))


def read(path: Path, fmt: str, channels, time_column, want_time: bool, progress: bool) -> Raw:
    """The asked ``channels`` of a tview JSON-lines log, on the first one's times."""
    if time_column is not None:
        raise InputError(
            f"{path} is a tview JSON-lines log, whose times are each record's timestamp: "
            f"give no time column ({time_column!r})"
        )
    series = _series(_records(path, progress))
    asked = select(path, list(series), channels)
    raw = onto_first(path, {name: series[name] for name in asked}, not want_time)
    raw.units = dict.fromkeys(asked)
    if want_time:
        raw.time_name = "timestamp"
    return raw
