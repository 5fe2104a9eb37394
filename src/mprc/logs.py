"""Time-series logs read back: a CSV file with a header row (a rig's measurements, or `mprc simulate`'s
own), or mprc's .npz and .parquet time series, as float arrays by column name (`mprc analyze`,
`mprc calibrate --log`), and the run's metadata that those two formats carry."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from mprc.errors import InputError

__all__ = ["read_columns", "column_names", "read_metadata"]


def read_columns(path: Path, names: list[str]) -> dict[str, np.ndarray]:
    """Read the named columns of a CSV file with a header row (or of mprc's own .npz and
    .parquet time series) as float arrays."""
    if path.suffix in (".npz", ".parquet"):
        return _read_binary(path, names)
    try:
        with open(path, newline="") as file:
            rows = [(line, row) for line, row in enumerate(csv.reader(file), start=1) if row]
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except (csv.Error, UnicodeDecodeError) as exc:
        raise InputError(f"{path} is not a readable CSV file: {exc}") from None
    if len(rows) < 2:
        raise InputError(f"{path} has no data rows: expected a header row, then data rows")
    header = [name.strip() for name in rows[0][1]]
    columns = {}
    for name in names:
        if name not in header:
            raise InputError(f"{path} has no column {name!r}; available columns: {', '.join(header)}")
        j = header.index(name)
        columns[name] = np.array([_cell(path, line, row, j, name) for line, row in rows[1:]])
    return columns


def column_names(path: Path) -> list[str]:
    """The column names of a CSV header row, an .npz archive or a Parquet file ([] if unreadable:
    the read that follows says why)."""
    try:
        if path.suffix == ".npz":
            with np.load(path) as archive:
                return list(archive.files)
        if path.suffix == ".parquet":
            import pyarrow.parquet as pq

            return list(pq.read_schema(path).names)
        with open(path, newline="") as file:
            return [name.strip() for name in next(csv.reader(file), [])]
    except Exception:  # noqa: BLE001 - reported by the read itself
        return []


def read_metadata(path: Path) -> dict | None:
    """The run's metadata in mprc's .npz or .parquet time series (`mprc.sim.run.run_metadata`:
    ``config``, ``scenario``, ...); None for a CSV file, which has none, or a file without it.
    InputError for metadata that is not a JSON object."""
    try:
        if path.suffix == ".npz":
            with np.load(path) as archive:
                text = str(archive["metadata"]) if "metadata" in archive.files else None
        elif path.suffix == ".parquet":
            import pyarrow.parquet as pq

            raw = (pq.read_metadata(path).metadata or {}).get(b"metadata")
            text = raw.decode() if raw is not None else None
        else:
            return None
    except Exception:  # noqa: BLE001 - reported by the read of the columns
        return None
    if text is None:
        return None
    try:
        metadata = json.loads(text)
    except ValueError:
        metadata = None
    if not isinstance(metadata, dict):
        raise InputError(
            f"{path} has metadata that is not a JSON object: expected the run's metadata, "
            f"as mprc simulate writes it"
        )
    return metadata


def _read_binary(path: Path, names: list[str]) -> dict[str, np.ndarray]:
    """The named columns of an .npz archive or a Parquet file (as `mprc simulate --format` writes)."""
    try:
        if path.suffix == ".npz":
            with np.load(path) as archive:
                available = {name: archive[name] for name in archive.files if name != "metadata"}
        else:
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            available = {name: table.column(name).to_numpy() for name in table.column_names}
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: say so in one line
        raise InputError(f"{path} is not a readable {path.suffix[1:]} file: {exc}") from None
    missing = [name for name in names if name not in available]
    if missing:
        raise InputError(f"{path} has no column {missing[0]!r}; available columns: {', '.join(available)}")
    columns = {}
    for name in names:
        try:
            columns[name] = np.asarray(available[name], dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"{path} column {name!r} holds {np.asarray(available[name]).dtype} values: expected numbers"
            ) from None
        if columns[name].ndim != 1:
            raise InputError(
                f"{path} column {name!r} has the shape {columns[name].shape}: expected one number per row"
            )
    lengths = {name: values.size for name, values in columns.items()}
    if len(set(lengths.values())) > 1:
        raise InputError(
            f"{path} columns have different lengths ({', '.join(f'{k} {n}' for k, n in lengths.items())}): "
            f"expected one number per row in each"
        )
    for name, values in columns.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise InputError(f"{path} row {bad[0]}, column {name!r}: {values[bad[0]]} is not a finite number")
    return columns


def _cell(path: Path, line: int, row: list[str], j: int, name: str) -> float:
    """Return cell ``j`` of a CSV row as a finite float, or raise InputError naming it."""
    text = row[j].strip() if j < len(row) else ""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise InputError(f"{path} line {line}, column {name!r}: {text!r} is not a finite number")
    return value
