"""Logs of a rig or of a run read back as time series: `read_log` gives a `Log`, its channels in SI
units at the times of its samples.

Formats (`FORMATS`), told from the file's suffix and first bytes (`detect_format`) or given:

- ``csv``: a header row, then one row per sample; a first column named time, t, t_s, timestamp or
  time_s is the time (any spacing, epoch or relative), else give a rate or a time column. ODrive's
  liveplotter and BulkCapture samples, saved with their times, are such a file.
- ``tview-csv``: moteus tview's CSV: a Unix ``timestamp`` column, then dotted names
  (``servo_stats.velocity``).
- ``tview-jsonl``: moteus tview's JSON lines, one record per line with a ``channel`` and its
  ``data`` fields (named ``channel.field``), each channel at its own times.
- ``odrive-dump``: ODrive's ``oscilloscope_dump``, one float per line, no time: give a rate.
- ``mf4``: ASAM MDF 4 (data loggers), with its units and channels at different rates (asammdf:
  ``pip install 'mprc[mdf]'``).
- ``npz``, ``parquet``: mprc's own time series (`mprc simulate --format`), with the run's metadata.

Channels at other times than the first asked one (MF4's rate groups, tview's channels) are
interpolated linearly onto its times, with a note. `read_columns`, `column_names` and
`read_metadata` read mprc's own columns strictly, by name.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mprc.errors import InputError
from mprc.logs import csv_log, odrive, series, timebase
from mprc.logs.columns import column_names, read_columns
from mprc.logs.raw import Raw
from mprc.logs.series import read_metadata
from mprc.logs.units import to_si, unit_from_name

__all__ = [
    "FORMATS",
    "Log",
    "read_log",
    "log_channels",
    "detect_format",
    "read_columns",
    "column_names",
    "read_metadata",
]

FORMATS = ("csv", "tview-csv", "tview-jsonl", "odrive-dump", "mf4", "npz", "parquet")


@dataclass(frozen=True)
class Log:
    """A log read back.

    Attributes
    ----------
    path : Path
        The file.
    format : str
        One of `FORMATS`.
    t_s : numpy.ndarray
        Sample times [s] from the first sample (``t_s[0] == 0``), increasing; jitter and gaps kept.
    channels : dict[str, numpy.ndarray]
        The channels asked, in that order, in SI units, each the length of ``t_s``.
    units : dict[str, str]
        Each channel's SI unit: "rad", "rad_s", "A", "V", "Nm", "s", or "" (none, or dimensionless).
    start : str or None
        The first sample's absolute time (ISO 8601 UTC) where the file gives one.
    notes : tuple[str, ...]
        One sentence each: the time base, its jitter and gaps, unit conversions, channels
        resampled onto the first one's times, samples dropped as non-finite.
    metadata : dict or None
        The run's metadata of mprc's own .npz and .parquet time series, else None.
    """

    path: Path
    format: str
    t_s: np.ndarray
    channels: dict[str, np.ndarray]
    units: dict[str, str]
    start: str | None
    notes: tuple[str, ...]
    metadata: dict | None


#: format -> its module (`channels_of(path, fmt)`, `read(path, fmt, channels, time_column, want_time, progress)`)
_READERS = {"csv": csv_log, "tview-csv": csv_log, "odrive-dump": odrive, "npz": series, "parquet": series}

#: the first bytes of the binary formats
_MAGIC = {b"PK\x03\x04": "npz", b"PAR1": "parquet", b"MDF ": "mf4"}


def detect_format(path) -> str:
    """The format of ``path`` (one of `FORMATS`), from its first bytes and suffix; InputError for a
    file that is none of them."""
    path = Path(path)
    try:
        with open(path, "rb") as file:
            head = file.read(65536)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    for magic, fmt in _MAGIC.items():
        if head.startswith(magic):
            return fmt
    first = _first_line(head)
    if first is not None:
        if first.startswith("{"):
            try:
                record = json.loads(first)
            except ValueError:
                record = None
            if isinstance(record, dict) and {"channel", "data"} <= set(record):
                return "tview-jsonl"
        else:
            cells = [cell.strip() for cell in first.split(",")]
            if all(_is_number(cell) for cell in cells):
                return "odrive-dump"
            if cells[0] == csv_log.TVIEW_TIME and any("." in cell for cell in cells[1:]):
                return "tview-csv"
            if len(cells) >= 1 and cells[0]:
                return "csv"
    raise InputError(
        f"{path} is none of the formats read: {', '.join(FORMATS)} (expected a CSV header row, "
        f"tview JSON lines, one number per line, an MF4, .npz or .parquet file)"
    )


def log_channels(path, format=None) -> list[str]:
    """The channel names ``path`` offers (its time column left out)."""
    path = Path(path)
    fmt = _format(path, format)
    return _reader(fmt).channels_of(path, fmt)


def read_log(
    path,
    channels=None,
    *,
    format=None,
    time_column=None,
    rate_hz=None,
    units=None,
    drop_nonfinite=False,
    progress=False,
) -> Log:
    """Read the ``channels`` of a log (None: all of them) in SI units at their sample times.

    Parameters
    ----------
    path : str or Path
        The log file.
    channels : str or list of str, optional
        The channels to read, by name (`log_channels`); None: all of them.
    format : str, optional
        One of `FORMATS`; default: `detect_format`'s.
    time_column : str, optional
        The column of sample times [s] (default: the format's own: tview's ``timestamp``, mprc's
        ``t_s``, MF4's master channel, a CSV's first column named as a time).
    rate_hz : float, optional
        The sample rate [Hz] of equally spaced samples, the first at t = 0 (then a time column of
        the file is ignored; not with ``time_column``).
    units : dict[str, str], optional
        A channel's unit, over the file's (`mprc.logs.units.UNITS`; "" keeps its values as read).
    drop_nonfinite : bool
        Drop samples where a channel (or the time) is not finite, with a note; default: refuse them.
    progress : bool
        Show a progress bar on stderr (shown anyway for a file over 20 MB when stderr is a terminal).

    Returns
    -------
    Log

    Raises
    ------
    InputError
        A file that is none of the formats, a missing channel (naming those present), no time
        base, a time that goes backwards, non-finite samples (unless dropped), an unknown unit.
    """
    path = Path(path)
    fmt = _format(path, format)
    if time_column is not None and rate_hz is not None:
        raise InputError(f"give a time column ({time_column!r}) or a rate ({rate_hz!r} Hz), not both")
    raw = _reader(fmt).read(path, fmt, channels, time_column, rate_hz is None, progress)
    count = len(next(iter(raw.channels.values())))
    if rate_hz is not None:
        t, origin = timebase.uniform(count, rate_hz), f"uniform at the given {rate_hz:g} Hz"
    elif raw.time is not None:
        time_unit, factor = to_si(raw.time_unit or "s", raw.time_name)
        if time_unit != "s":
            raise InputError(f"time column {raw.time_name!r} is in {raw.time_unit!r}: expected a time unit")
        t, origin = raw.time * factor, raw.time_origin or f"time column {raw.time_name!r}"
    else:
        raise InputError(
            f"{path} has no time column: give a rate (--rate HZ) or a time column (--time-column NAME)"
        )
    keep, dropped = _finite(path, raw, t, drop_nonfinite)
    t_s, start = timebase.relative(path, raw.time_name or "t", t[keep])
    if start is not None:
        origin += f", epoch times from {start}"
    notes = timebase.describe(t_s, origin) + raw.notes
    si, conversions = _to_si(raw, units or {})
    return Log(
        path=path,
        format=fmt,
        t_s=t_s,
        channels={name: values[keep] for name, values in si.items()},
        units={name: unit for name, (unit, _) in conversions.items()},
        start=start or raw.start,
        notes=tuple(notes + [c for _, c in conversions.values() if c] + dropped),
        metadata=raw.metadata,
    )


def _format(path: Path, format: str | None) -> str:
    """``format`` checked, or `detect_format`'s."""
    if format is None:
        return detect_format(path)
    if format not in FORMATS:
        raise InputError(f"format {format!r} is not one of {', '.join(FORMATS)}")
    return format


def _reader(fmt: str):
    """The module that reads ``fmt``."""
    if fmt == "tview-jsonl":
        from mprc.logs import tview

        return tview
    if fmt == "mf4":
        from mprc.logs import mdf

        return mdf
    return _READERS[fmt]


def _finite(path: Path, raw: Raw, t: np.ndarray, drop: bool) -> tuple[np.ndarray, list[str]]:
    """The samples to keep (all, or the finite ones with ``drop``) and the note on those dropped;
    InputError for non-finite samples without ``drop``, saying how many and the first's place."""
    columns = dict(raw.channels)
    if raw.time is not None:
        columns[f"time {raw.time_name!r}"] = t
    bad = {name: ~np.isfinite(values) for name, values in columns.items()}
    rows = np.logical_or.reduce(list(bad.values()))
    if not rows.any():
        return np.ones(t.size, dtype=bool), []
    first = int(np.flatnonzero(rows)[0])
    finite_t = t[np.isfinite(t)]
    when = f", t = {t[first] - finite_t[0]:.6g} s" if np.isfinite(t[first]) and finite_t.size else ""
    counts = ", ".join(
        f"{int(b.sum())} in {n if n.startswith('time') else repr(n)}" for n, b in bad.items() if b.any()
    )
    if not drop:
        raise InputError(
            f"{path} has non-finite samples ({counts}), the first at index {first}{when}: "
            f"drop them (drop_nonfinite, --drop-nonfinite) or mend the file"
        )
    return ~rows, [
        f"dropped {int(rows.sum())} samples with non-finite values ({counts}), the first at index {first}{when}"
    ]


def _to_si(raw: Raw, given: dict[str, str]) -> tuple[dict[str, np.ndarray], dict[str, tuple[str, str]]]:
    """The channels in SI units, and each's SI unit and the note on its conversion ("" for none):
    the unit ``given`` for it, else the file's, else its name's suffix."""
    unknown = [name for name in given if name not in raw.channels]
    if unknown:
        raise InputError(
            f"a unit is given for {unknown[0]!r}, which is not a channel read: {', '.join(raw.channels)}"
        )
    out, conversions = {}, {}
    for name, values in raw.channels.items():
        unit = given.get(name, raw.units.get(name))
        unit = unit_from_name(name) if unit is None else unit
        si, factor = to_si(unit, name)
        out[name] = values * factor if factor != 1.0 else values
        note = f"{name}: {unit} converted to {si} (x {factor:.9g})" if unit != si and factor != 1.0 else ""
        conversions[name] = (si, note)
    return out, conversions


def _first_line(head: bytes) -> str | None:
    """The first non-empty line of a text file's first bytes, None for a file that is not text."""
    if b"\x00" in head:
        return None
    try:
        text = head.decode()
    except UnicodeDecodeError:
        text = head[:-3].decode(errors="strict") if _utf8_cut(head) else None
    if text is None:
        return None
    return next((line.strip() for line in text.splitlines() if line.strip()), None)


def _utf8_cut(head: bytes) -> bool:
    """Whether ``head`` is UTF-8 but for a character cut at its end."""
    try:
        head[:-3].decode()
        return True
    except UnicodeDecodeError:
        return False


def _is_number(text: str) -> bool:
    """Whether ``text`` is a float."""
    try:
        float(text)
        return True
    except ValueError:
        return False
