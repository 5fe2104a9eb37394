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
        the samples from its column ``time_name`` (None: the file has none, or a rate was given; where
    they come from in ``time_origin``, when not a column), the
        absolute ``start`` where the file gives one apart from its times, ``notes`` and ``metadata``."""

    channels: dict[str, np.ndarray]
    units: dict[str, str | None]
    time: np.ndarray | None = None
    time_name: str | None = None
    time_unit: str | None = None
    time_origin: str | None = None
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
    if not asked:
        raise InputError(f"no channel asked of {path}; available channels: {', '.join(available)}")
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


def onto_first(path: Path, series: dict[str, tuple[np.ndarray, np.ndarray]], rate_given: bool) -> Raw:
    """Channels at their own times (name -> (times [s], values)) on the first one's: the others
    interpolated linearly where their times differ, the first's samples outside the span all cover
    left out, with a note each. With ``rate_given`` the times are not used: every channel must
    then have as many samples."""
    names = list(series)
    first_t = series[names[0]][0]
    if rate_given:
        lengths = {name: values.size for name, (_, values) in series.items()}
        if len(set(lengths.values())) > 1:
            raise InputError(
                f"{path} channels have different numbers of samples "
                f"({', '.join(f'{k} {n}' for k, n in lengths.items())}): read them at their own times, "
                f"without a rate, or one at a time"
            )
        return Raw(channels={name: values for name, (_, values) in series.items()}, units={})
    for name, (t, _) in series.items():
        steps = np.diff(t)
        if (steps <= 0).any():
            k = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise InputError(
                f"{path} times of channel {name!r} go backwards or repeat at sample {k}: "
                f"{float(t[k])!r} s after {float(t[k - 1])!r} s; expected increasing times"
            )
    others = [name for name in names[1:] if not np.array_equal(series[name][0], first_t)]
    lo = max(series[name][0][0] for name in names)
    hi = min(series[name][0][-1] for name in names)
    keep = (first_t >= lo) & (first_t <= hi)
    if not keep.any():
        raise InputError(
            f"{path} channels {', '.join(names)} have no time in common: read them one at a time"
        )
    t = first_t[keep]
    channels = {
        name: (np.interp(t, *series[name]) if name in others else series[name][1][keep]) for name in names
    }
    raw = Raw(channels=channels, units={}, time=t)
    if others:
        raw.notes.append(
            f"{', '.join(others)} resampled onto the times of {names[0]!r} (linear interpolation)"
        )
    if not keep.all():
        raw.notes.append(
            f"{int((~keep).sum())} samples of {names[0]!r} outside the span all channels cover "
            f"({lo - first_t[0]:.6g} s to {hi - first_t[0]:.6g} s from its first sample) left out"
        )
    return raw
