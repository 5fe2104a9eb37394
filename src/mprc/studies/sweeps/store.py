"""Where a sweep's rows go: one Parquet file per finished chunk, written as it arrives (a
Parquet dataset), so that an interrupted sweep keeps every finished chunk and resumes."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from mprc.errors import InputError
from mprc.outputs import write_text_atomic
from mprc.studies.sweeps.spec import Spec

__all__ = ["Store", "RECORD", "CHUNKS"]

#: the file that says which sweep a folder's chunks belong to
RECORD = "sweep.json"
#: the folder of the chunks, one ``chunk-NNNNN.parquet`` each
CHUNKS = "chunks"


class Store:
    """The results folder of one sweep.

    Opening it checks, before any simulation, that ``out_dir`` holds no other sweep's results
    (``force`` starts again: the old chunks go), and with ``resume`` that it holds this spec's:
    InputError naming what changed otherwise. Nothing is removed unless ``force``.
    """

    def __init__(
        self, out_dir: str | Path, spec: Spec, tasks: int, resume: bool = False, force: bool = False
    ):
        self.out_dir = Path(out_dir)
        self.chunks = self.out_dir / CHUNKS
        record_path = self.out_dir / RECORD
        self.record = {
            "fingerprint": spec.fingerprint(),
            "spec": _jsonable(spec.data),
            "chunks": tasks,
            "base_config": _jsonable(spec.base.as_dict()),
        }
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise InputError(f"output folder {str(self.out_dir)!r} is a file: expected a folder")
        old = _read(record_path) if record_path.exists() else None
        if resume:
            if old is None:
                raise InputError(f"--resume: {str(self.out_dir)!r} holds no sweep to continue (no {RECORD})")
            if old.get("fingerprint") != self.record["fingerprint"]:
                raise InputError(
                    f"--resume: the spec changed since the results in {str(self.out_dir)!r} were "
                    f"written: {_changed(old, self.record)} (run it into a new --out, or --force "
                    f"to start again)"
                )
        elif old is not None or (self.chunks.exists() and any(self.chunks.iterdir())):
            if not force:
                raise InputError(
                    f"{str(self.out_dir)!r} holds the results of a sweep: --resume continues it, "
                    f"--force starts again (its results go), or choose another --out"
                )
        self._fresh = force and not resume

    def open(self) -> None:
        """Create the folder and the record (the old chunks go with ``force``)."""
        self.chunks.mkdir(parents=True, exist_ok=True)
        if self._fresh:
            for p in self.chunks.glob("chunk-*.parquet"):
                p.unlink()
        write_text_atomic(self.out_dir / RECORD, json.dumps(self.record, indent=1))

    def done(self) -> set[int]:
        """The chunks already written."""
        if not self.chunks.is_dir():
            return set()
        return {int(p.stem.split("-")[1]) for p in self.chunks.glob("chunk-*.parquet")}

    def write(self, chunk: int, rows: list[dict[str, Any]]) -> Path:
        """One chunk's rows as ``chunks/chunk-NNNNN.parquet``, complete or not at all."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = self.chunks / f"chunk-{chunk:05d}.parquet"
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=self.chunks)
        os.close(fd)
        try:
            pq.write_table(pa.Table.from_pylist(rows), tmp)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    def read(self):
        """Every written row as a DataFrame, in point order."""
        return read_chunks(sorted(self.chunks.glob("chunk-*.parquet")))


def read_chunks(paths):
    import pandas as pd

    frames = [pd.read_parquet(p) for p in paths]
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame({"point": [], "status": []})
    return pd.concat(frames, ignore_index=True).sort_values("point", kind="stable").reset_index(drop=True)


def _read(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{str(path)!r} cannot be read as a sweep's record: {exc}") from None


def _jsonable(data):
    return json.loads(json.dumps(data, default=lambda v: list(v) if isinstance(v, (tuple, set)) else str(v)))


def _flat(data, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out = {}
        for k, v in data.items():
            out |= _flat(v, f"{prefix}{k}.")
        return out
    return {prefix[:-1]: data}


def _changed(old: dict, new: dict) -> str:
    """The first difference between two records, as ``key: old -> new``."""
    a = _flat({"spec": old.get("spec"), "base_config": old.get("base_config")})
    b = _flat({"spec": new["spec"], "base_config": new["base_config"]})
    for key in sorted(set(a) | set(b)):
        if a.get(key, "(none)") != b.get(key, "(none)"):
            label = key.removeprefix("spec.").removeprefix("base_config.")
            label = f"the base configuration's {label}" if key.startswith("base_config.") else label
            return f"{label}: {a.get(key, '(none)')!r} -> {b.get(key, '(none)')!r}"
    return "the chunking"
