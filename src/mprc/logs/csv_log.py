"""CSV logs with a header row: a rig's or `mprc simulate`'s (a time column first, or none), and
moteus tview's (a Unix ``timestamp`` column first, then dotted channel names such as
``servo_stats.velocity``). A header cell may carry its unit: ``speed [rpm]`` or ``speed (rpm)``;
the channel is then named ``speed``. An empty cell is a non-finite sample."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from mprc.errors import InputError
from mprc.logs.raw import Raw, bar, select
from mprc.logs.units import split_header

__all__ = ["TIME_NAMES", "read_cells", "header_of", "channels_of", "read", "column_floats"]

#: first-column names that a generic CSV's time column has (compared case-insensitively)
TIME_NAMES = ("time", "t", "t_s", "timestamp", "time_s")

#: the time column of moteus tview's CSV logs
TVIEW_TIME = "timestamp"


def read_cells(
    path: Path, columns: list[int], progress: bool = False
) -> tuple[list[int], dict[int, list[str]]]:
    """The line numbers of a CSV file's data rows and the cells of its ``columns`` (by index; ""
    for a row that is shorter), the header row skipped; only those cells are kept."""
    numbers, cells = [], {j: [] for j in columns}
    try:
        size = Path(path).stat().st_size
        with open(path, "rb") as raw, bar(path, progress, size) as shown:

            def lines():
                for line in raw:
                    shown.update(len(line))
                    yield line.decode()

            rows = ((n, row) for n, row in enumerate(csv.reader(lines()), start=1) if row)
            next(rows, None)  # the header
            for n, row in rows:
                numbers.append(n)
                for j, column in cells.items():
                    column.append(row[j] if j < len(row) else "")
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except (csv.Error, UnicodeDecodeError) as exc:
        raise InputError(f"{path} is not a readable CSV file: {exc}") from None
    if not numbers:
        raise InputError(f"{path} has no data rows: expected a header row, then data rows")
    return numbers, cells


def column_floats(path: Path, numbers: list[int], cells: list[str], name: str) -> np.ndarray:
    """The ``cells`` of column ``name`` (on the lines ``numbers``) as floats, NaN for an empty
    one; InputError naming the line of a cell that is not a number."""
    try:
        return np.array(cells, dtype=float)
    except ValueError:
        pass
    values = np.empty(len(cells))
    for k, text in enumerate(cells):
        try:
            values[k] = float(text) if text.strip() else np.nan
        except ValueError:
            raise InputError(
                f"{path} line {numbers[k]}, column {name!r}: {text.strip()!r} is not a number"
            ) from None
    return values


def header_of(path: Path) -> list[str]:
    """The header row of a CSV file (cells stripped), without reading the rest."""
    try:
        with open(path, newline="") as file:
            return [cell.strip() for cell in next(csv.reader(file), [])]
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except (csv.Error, UnicodeDecodeError) as exc:
        raise InputError(f"{path} is not a readable CSV file: {exc}") from None


def _time_name(header: list[str], fmt: str, time_column: str | None) -> str | None:
    """The header cell of the time column: the one named ``time_column``, else the format's own
    (tview: ``timestamp``; a generic CSV: a first column named as `TIME_NAMES`), else None."""
    names = [split_header(cell)[0] for cell in header]
    if time_column is not None:
        for cell, name in zip(header, names):
            if time_column in (cell, name):
                return cell
        return time_column  # reported as missing by `read`
    if fmt == "tview-csv":
        return header[0] if names[0] == TVIEW_TIME else None
    return header[0] if header and names[0].lower() in TIME_NAMES else None


def channels_of(path: Path, fmt: str, time_column: str | None = None) -> list[str]:
    """The channel names of a CSV file's header (units stripped), its time column left out."""
    header = header_of(path)
    time = _time_name(header, fmt, time_column)
    return [split_header(cell)[0] for cell in header if cell != time]


def read(path: Path, fmt: str, channels, time_column, want_time: bool, progress: bool) -> Raw:
    """The asked ``channels`` of a CSV file (``fmt`` "csv" or "tview-csv"), with its time column
    when ``want_time`` (left out of the channels either way)."""
    header = header_of(path)
    time = _time_name(header, fmt, time_column)
    cells = {split_header(cell)[0]: j for j, cell in enumerate(header) if cell != time}
    cells.update({cell: j for j, cell in enumerate(header) if cell != time})  # "speed [rpm]" too
    bare = [split_header(cell)[0] for cell in header if cell != time]
    asked = select(path, bare, channels) if channels is None else _asked(path, cells, bare, channels)
    if want_time and time is not None and time not in header:
        raise InputError(f"{path} has no time column {time!r}; available columns: {', '.join(header)}")
    timed = want_time and time is not None
    indices = [cells[name] for name in asked] + ([header.index(time)] if timed else [])
    numbers, values = read_cells(path, indices, progress)
    raw = Raw(
        channels={name: column_floats(path, numbers, values[cells[name]], name) for name in asked},
        units={name: split_header(header[cells[name]])[1] for name in asked},
    )
    if timed:
        j = header.index(time)
        raw.time, raw.time_name = column_floats(path, numbers, values[j], time), split_header(time)[0]
        raw.time_unit = split_header(time)[1]
    return raw


def _asked(path: Path, cells: dict[str, int], bare: list[str], channels) -> list[str]:
    """The asked channel names, each a header cell or its name without the unit."""
    asked = [channels] if isinstance(channels, str) else list(channels)
    if not asked:
        raise InputError(f"no channel asked of {path}; available channels: {', '.join(bare)}")
    for name in asked:
        if name not in cells:
            raise InputError(f"{path} has no channel {name!r}; available channels: {', '.join(bare)}")
    return list(dict.fromkeys(asked))
