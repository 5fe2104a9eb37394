"""mprc's own time series, as `mprc simulate --format npz|parquet` writes them: one array per
column (``t_s`` the time, each name ending in its unit), and the run's metadata (JSON)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mprc.errors import InputError
from mprc.logs.raw import Raw, bar, select

__all__ = ["TIME", "names", "channels_of", "load", "floats", "read_metadata", "read"]

#: the time column of mprc's time series [s]
TIME = "t_s"


def names(path: Path) -> list[str]:
    """The column names of an .npz archive (its metadata left out) or a Parquet file."""
    try:
        if path.suffix == ".npz" or _is_zip(path):
            with np.load(path) as archive:
                return [name for name in archive.files if name != "metadata"]
        import pyarrow.parquet as pq

        return list(pq.read_schema(path).names)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: say so in one line
        raise InputError(
            f"{path} is not a readable {path.suffix[1:] or 'npz or parquet'} file: {exc}"
        ) from None


def channels_of(path: Path, fmt: str) -> list[str]:
    """The channel names of a time series: its columns but the time ``t_s``."""
    return [name for name in names(path) if name != TIME]


def load(path: Path, wanted: list[str], progress: bool = False) -> dict[str, np.ndarray]:
    """The columns ``wanted`` of an .npz archive or a Parquet file, as stored; InputError for a
    missing one (listing those present)."""
    available = names(path)
    missing = [name for name in wanted if name not in available]
    if missing:
        raise InputError(f"{path} has no column {missing[0]!r}; available columns: {', '.join(available)}")
    try:
        with bar(path, progress, len(wanted), unit="column") as shown:
            if path.suffix == ".npz" or _is_zip(path):
                with np.load(path) as archive:
                    columns = {}
                    for name in wanted:
                        columns[name] = archive[name]
                        shown.update()
                    return columns
            import pyarrow.parquet as pq

            table = pq.read_table(path, columns=wanted)
            shown.update(len(wanted))
            return {name: table.column(name).to_numpy() for name in wanted}
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: say so in one line
        raise InputError(f"{path} is not a readable {path.suffix[1:]} file: {exc}") from None


def floats(path: Path, columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``columns`` as float64 arrays, one number per row, all of one length; InputError otherwise."""
    out = {}
    for name, values in columns.items():
        try:
            out[name] = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"{path} column {name!r} holds {np.asarray(values).dtype} values: expected numbers"
            ) from None
        if out[name].ndim != 1:
            raise InputError(
                f"{path} column {name!r} has the shape {out[name].shape}: expected one number per row"
            )
    lengths = {name: values.size for name, values in out.items()}
    if len(set(lengths.values())) > 1:
        raise InputError(
            f"{path} columns have different lengths ({', '.join(f'{k} {n}' for k, n in lengths.items())}): "
            f"expected one number per row in each"
        )
    return out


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


def read(path: Path, fmt: str, channels, time_column, want_time: bool, progress: bool) -> Raw:
    """The asked ``channels`` of an .npz or .parquet time series, with its time column (``t_s``
    unless ``time_column``) when ``want_time`` (left out of the channels either way); the units
    from the names' suffixes."""
    available = names(path)
    time = time_column or (TIME if TIME in available else None)
    asked = select(path, [name for name in available if name != time], channels)
    timed = want_time and time is not None
    columns = floats(path, load(path, asked + ([time] if timed else []), progress))
    raw = Raw(
        channels={name: columns[name] for name in asked},
        units=dict.fromkeys(asked),
        metadata=read_metadata(path),
    )
    if timed:
        raw.time, raw.time_name = columns[time], time
    return raw


def _is_zip(path: Path) -> bool:
    """Whether ``path`` starts as a zip archive (an .npz under another name)."""
    try:
        with open(path, "rb") as file:
            return file.read(4) == b"PK\x03\x04"
    except OSError:
        return False
