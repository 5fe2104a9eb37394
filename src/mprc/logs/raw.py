"""What each format's reader hands to `mprc.logs.read_log`: the asked channels as read, in the
file's units, with the times of the first, and the channel selection and progress bar they share."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mprc.errors import InputError

__all__ = ["Raw", "select", "bar", "PROGRESS_BYTES"]

#: a file larger than this [bytes] shows a progress bar when stderr is a terminal
PROGRESS_BYTES = 20_000_000


@dataclass
class Raw:
    """A reader's result: ``channels`` (asked name -> values as read, each of one length), their
    ``units`` as the file gives them (None where it gives none), the ``time`` [in ``time_unit``] of
    the samples from its column ``time_name`` (None: the file has none, or a rate was given), the
    absolute ``start`` where the file gives one apart from its times, ``notes`` and ``metadata``."""

    channels: dict[str, np.ndarray]
    units: dict[str, str | None]
    time: np.ndarray | None = None
    time_name: str | None = None
    time_unit: str | None = None
    start: str | None = None
    notes: list[str] = field(default_factory=list)
    metadata: dict | None = None


def select(path: Path, available: list[str], asked: list[str] | None) -> list[str]:
    """The channels to read: ``asked`` (each in ``available``, else an InputError listing those
    present), or all of ``available`` for None."""
    if asked is None:
        if not available:
            raise InputError(f"{path} has no channel besides its time")
        return list(available)
    if isinstance(asked, str):
        asked = [asked]
    for name in asked:
        if name not in available:
            raise InputError(f"{path} has no channel {name!r}; available channels: {', '.join(available)}")
    return list(dict.fromkeys(asked))


def bar(path: Path, progress: bool, total: int, unit: str = "B") -> tqdm:
    """A tqdm bar on stderr over ``total`` (bytes by default) of reading ``path``: shown when asked
    (``progress``) or when stderr is a terminal and the file is over `PROGRESS_BYTES`."""
    size = os.path.getsize(path) if os.path.exists(path) else 0
    shown = progress or (sys.stderr.isatty() and size > PROGRESS_BYTES)
    return tqdm(
        total=total,
        unit=unit,
        unit_scale=unit == "B",
        desc=f"reading {Path(path).name}",
        file=sys.stderr,
        disable=not shown,
        leave=False,
    )
