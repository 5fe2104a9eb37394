"""ASAM MDF 4 logs (.mf4, as data loggers write them), read with asammdf (``pip install
'mprc[mdf]'``): each channel with its unit and its group's master (time) channel; channels of
other groups (other rates) are interpolated onto the first asked channel's times."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np

from mprc.errors import InputError, optional_import
from mprc.logs.raw import Raw, bar, onto_first, select

__all__ = ["channels_of", "read"]


def _open(path: Path):
    """The file opened with asammdf; InputError without asammdf or for a file it cannot read."""
    asammdf = optional_import("asammdf", "mdf", "reading an MF4 file")
    try:
        return asammdf.MDF(str(path))
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: say so in one line
        raise InputError(f"{path} is not a readable MF4 file: {exc}") from None


def _names(mdf) -> list[str]:
    """The names of the file's channels that are not a group's master (time) channel."""
    masters = {(group, index) for group, index in mdf.masters_db.items()}
    return [
        name
        for name, places in mdf.channels_db.items()
        if any((group, index) not in masters for group, index in places)
    ]


def channels_of(path: Path, fmt: str = "mf4") -> list[str]:
    """The channel names of an MF4 file, its master (time) channels left out."""
    with _open(path) as mdf:
        return _names(mdf)


def read(path: Path, fmt: str, channels, time_column, want_time: bool, progress: bool) -> Raw:
    """The asked ``channels`` of an MF4 file with their units, on the first one's master times."""
    if time_column is not None:
        raise InputError(
            f"{path} is an MF4 file, whose times are its groups' master channels: "
            f"give no time column ({time_column!r})"
        )
    with _open(path) as mdf:
        asked = select(path, _names(mdf), channels)
        series, units = {}, {}
        with bar(path, progress, len(asked), unit="channel") as shown:
            for name in asked:
                masters = {(g, i) for g, i in mdf.masters_db.items()}
                group, index = next(p for p in mdf.channels_db[name] if p not in masters)
                signal = mdf.get(name, group, index)
                series[name] = (
                    np.asarray(signal.timestamps, dtype=float),
                    np.asarray(signal.samples, dtype=float),
                )
                units[name] = signal.unit or None
                shown.update()
        start = mdf.header.start_time
    raw = onto_first(path, series, not want_time)
    raw.units = units
    if want_time:
        raw.time_name = "time"
        raw.time_origin = f"the master (time) channel of {asked[0]!r}"
        if start is not None:
            raw.start = _iso(start, raw.time[0])
    return raw


def _iso(start: dt.datetime, offset_s: float) -> str:
    """The ISO 8601 UTC time ``offset_s`` after ``start``."""
    if start.tzinfo is None:
        start = start.replace(tzinfo=dt.timezone.utc)
    when = start.astimezone(dt.timezone.utc) + dt.timedelta(seconds=float(offset_s))
    return when.isoformat().replace("+00:00", "Z")
