"""Time series of a run, kept in memory or streamed to disk block by block (CSV, NPZ, Parquet).

The kernel hands over blocks of every tick (`mprc.sim.kernel.Sink`); a `Recorder` keeps every
n-th tick of a time range in memory, a `SeriesWriter` writes every n-th tick to a file as the
run goes, so the memory of a long run does not grow with its duration.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from mprc.sim.binding import CHANNELS
from mprc.errors import InputError

__all__ = ["FORMATS", "Recorder", "SeriesWriter", "write_series", "recorded_channels"]

#: time-series file formats, by file suffix
FORMATS = ("csv", "npz", "parquet")
_NAMES = [name for name, _, _ in CHANNELS]
#: rows a writer gathers before it writes them (a Parquet row group, a CSV batch)
_BATCH_ROWS = 1 << 16


def recorded_channels(excited: bool) -> tuple[str, ...]:
    """The channels a run records: every one, the ``excitation`` (the last) only when the run has one."""
    return tuple(name for name in _NAMES if excited or name != "excitation")


def _rows(channels) -> slice | list[int]:
    """The block's rows of ``channels``: a slice when they are its first rows in order, so that a block
    is copied once (fancy indexing copies it twice)."""
    rows = [_NAMES.index(name) for name in channels]
    return slice(0, len(rows)) if rows == list(range(len(rows))) else rows


def _decimate(first_tick: int, block: np.ndarray, every: int) -> np.ndarray:
    """The columns of ``block`` (first column = tick ``first_tick``) whose tick is a multiple of ``every``."""
    return block[:, -first_tick % every :: every]


class Recorder:
    """Keeps every ``every``-th tick from ``t_from_s`` on of the ``channels`` in memory (a
    `mprc.sim.kernel.Sink`), in one array of ``capacity`` columns allocated once."""

    def __init__(self, capacity: int, every: int = 1, t_from_s: float = -np.inf, channels=tuple(_NAMES)):
        self.every, self.t_from_s = every, t_from_s
        self.channels = tuple(channels)
        self._rows = _rows(self.channels)
        self._data = np.empty((len(self.channels), capacity))
        self._n = 0

    def __call__(self, first_tick: int, block: np.ndarray) -> None:
        rows = _decimate(first_tick, block, self.every)
        rows = rows[:, np.searchsorted(rows[0], self.t_from_s) :]  # (times increase)
        m = min(rows.shape[1], self._data.shape[1] - self._n)
        self._data[:, self._n : self._n + m] = rows[self._rows, :m]
        self._n += m

    @property
    def data(self) -> np.ndarray:
        """What was kept, shape (channels, records)."""
        return self._data[:, : self._n]

    def signals(self) -> dict[str, np.ndarray]:
        return dict(zip(self.channels, self.data))


class SeriesWriter:
    """Streams every ``every``-th tick into ``path`` as ``fmt`` (default: from the suffix, one of
    ``FORMATS``).

    Call it with blocks (a `mprc.sim.kernel.Sink`), then `close` with the run's metadata: the file
    is complete and valid after `close` whatever the run did, and exists only then (it is built
    under a temporary name in the same folder, and renamed).
    """

    def __init__(self, path: str | Path, every: int = 1, fmt: str | None = None, channels=None):
        self.path = Path(path)
        # default: the channels of a run without an excitation
        self.channels = tuple(recorded_channels(False) if channels is None else channels)
        self._rows = _rows(self.channels)
        self.format = fmt or self.path.suffix.lstrip(".")
        if self.format not in FORMATS:
            raise InputError(
                f"time-series file {str(self.path)!r} is invalid: expected a suffix "
                f"{', '.join('.' + f for f in FORMATS)}"
            )
        self.every = every
        self.rows = 0
        self._pending: list[np.ndarray] = []
        self._pending_rows = 0
        self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
        self._writer = None
        self._parts: list[Any] = []
        if self.format == "npz":
            self._parts = [open(self._tmp / f"{name}.raw", "wb") for name in self.channels]

    def __call__(self, first_tick: int, block: np.ndarray) -> None:
        rows = _decimate(first_tick, block, self.every)
        if rows.shape[1]:
            self._pending.append(rows[self._rows].copy())
            self._pending_rows += rows.shape[1]
            if self._pending_rows >= _BATCH_ROWS:
                self._flush()

    def _flush(self, metadata: dict | None = None) -> None:
        if not self._pending:
            return
        data = np.concatenate(self._pending, axis=1)
        self._pending, self._pending_rows = [], 0
        self.rows += data.shape[1]
        if self.format == "npz":
            for fh, column in zip(self._parts, data):
                fh.write(np.ascontiguousarray(column).tobytes())
            return
        import pyarrow as pa

        table = pa.table(dict(zip(self.channels, data)))
        if self._writer is None:
            self._writer = self._open(table.schema, metadata)
        self._writer.write_table(table) if self.format == "parquet" else self._writer.write(table)

    def _open(self, schema, metadata: dict | None):
        if self.format == "parquet":
            import pyarrow.parquet as pq

            units = {name: unit for name, unit, _ in CHANNELS if name in self.channels}
            meta = {"units": json.dumps(units)}
            if metadata is not None:
                meta["metadata"] = json.dumps(metadata, default=str)
            return pq.ParquetWriter(self._tmp / "part", schema.with_metadata(meta))
        import pyarrow.csv as pc

        return pc.CSVWriter(self._tmp / "part", schema, write_options=pc.WriteOptions(quoting_style="none"))

    def close(self, metadata: dict[str, Any]) -> Path:
        """Write what is left, with ``metadata`` (NPZ: as JSON; Parquet: in the schema), and
        put the file in place. Returns its path."""
        self._flush(metadata)
        if self.format == "npz":
            for fh in self._parts:
                fh.close()
            with zipfile.ZipFile(self._tmp / "part", "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
                for name in self.channels:
                    raw = self._tmp / f"{name}.raw"
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as member:
                        n = raw.stat().st_size // 8
                        np.lib.format.write_array_header_1_0(
                            member, {"descr": "<f8", "fortran_order": False, "shape": (n,)}
                        )
                        with raw.open("rb") as src:
                            shutil.copyfileobj(src, member, 1 << 20)
                with zf.open("metadata.npy", "w") as member:
                    np.lib.format.write_array(member, np.asarray(json.dumps(metadata, default=str)))
        else:
            if self._writer is None:  # nothing recorded: a file with the header alone
                import pyarrow as pa

                self._writer = self._open(pa.table({n: np.zeros(0) for n in self.channels}).schema, metadata)
            elif self.format == "parquet":  # opened at an earlier batch, before the run's end was known
                self._writer.add_key_value_metadata({"metadata": json.dumps(metadata, default=str)})
            self._writer.close()
        (self._tmp / "part").replace(self.path)
        shutil.rmtree(self._tmp, ignore_errors=True)
        return self.path

    def discard(self) -> None:
        """Drop what was written (nothing appears at ``path``)."""
        for fh in self._parts:
            fh.close()
        if self._writer is not None:
            try:
                self._writer.close()
            except Exception:  # noqa: BLE001 - the file is thrown away anyway
                pass
        shutil.rmtree(self._tmp, ignore_errors=True)


def write_series(
    path: str | Path, signals: dict[str, np.ndarray], metadata: dict[str, Any], fmt: str | None = None
) -> Path:
    """Write the recorded ``signals`` of a run (one column per channel, the unit in its name) as
    ``fmt`` (default: from the suffix)."""
    channels = recorded_channels("excitation" in signals)
    writer = SeriesWriter(path, fmt=fmt, channels=channels)
    try:
        zeros = np.zeros_like(signals["t_s"])  # (the rows of channels not written)
        writer(0, np.vstack([signals[name] if name in channels else zeros for name in _NAMES]))
        return writer.close(metadata)
    except BaseException:
        writer.discard()
        raise
