"""Columns of a log by name, strictly: every cell a finite number (`mprc analyze`'s and
`mprc calibrate --log`'s reads of a CSV file with a header row, or of mprc's .npz and .parquet
time series), and their column names."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mprc.errors import InputError
from mprc.logs import csv_log, series

__all__ = ["read_columns", "column_names"]


def read_columns(path: Path, names: list[str]) -> dict[str, np.ndarray]:
    """Read the named columns of a CSV file with a header row (or of mprc's own .npz and
    .parquet time series) as float arrays; InputError for a missing column or a cell that is
    not a finite number."""
    if path.suffix in (".npz", ".parquet"):
        columns = series.floats(path, series.load(path, list(names)))
        for name, values in columns.items():
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                raise InputError(
                    f"{path} row {bad[0]}, column {name!r}: {values[bad[0]]} is not a finite number"
                )
        return columns
    header = csv_log.header_of(path)
    for name in names:
        if name not in header:
            raise InputError(f"{path} has no column {name!r}; available columns: {', '.join(header)}")
    numbers, cells = csv_log.read_cells(path, [header.index(name) for name in names])
    columns = {}
    for name in names:
        column = cells[header.index(name)]
        try:
            values = csv_log.column_floats(path, numbers, column, name)
        except InputError:
            values = None  # reported below, in this function's words
        if values is None or not np.isfinite(values).all():
            k = _first_bad(column)
            raise InputError(
                f"{path} line {numbers[k]}, column {name!r}: {column[k].strip()!r} is not a finite number"
            )
        columns[name] = values
    return columns


def column_names(path: Path) -> list[str]:
    """The column names of a CSV header row, an .npz archive or a Parquet file ([] if unreadable:
    the read that follows says why)."""
    try:
        if path.suffix in (".npz", ".parquet"):
            return series.names(path)
        return csv_log.header_of(path)
    except InputError:
        return []


def _first_bad(cells: list[str]) -> int:
    """The index of the first of ``cells`` that is not a finite number."""
    for k, text in enumerate(cells):
        try:
            if not math.isfinite(float(text)):
                return k
        except ValueError:
            return k
    return 0
