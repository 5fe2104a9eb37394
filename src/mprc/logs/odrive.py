"""ODrive's ``oscilloscope_dump``: one float per line, no header, no time (the rate must be given);
a line of several comma-separated floats gives the channels ``column1``, ``column2``, ..."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mprc.errors import InputError
from mprc.logs.raw import Raw, bar, select

__all__ = ["CHANNEL", "channels_of", "read"]

#: the channel of a dump of one float per line
CHANNEL = "value"


def _lines(path: Path, progress: bool = False) -> list[tuple[int, str]]:
    """The non-empty lines of ``path`` with their numbers."""
    try:
        with open(path, "rb") as file, bar(path, progress, Path(path).stat().st_size) as shown:
            lines = []
            for n, line in enumerate(file, start=1):
                shown.update(len(line))
                if line.strip():
                    lines.append((n, line.decode().strip()))
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path} is not a readable text file: {exc}") from None
    if not lines:
        raise InputError(f"{path} has no samples: expected one number per line")
    return lines


def channels_of(path: Path, fmt: str = "odrive-dump") -> list[str]:
    """The channel names of a dump: `CHANNEL` for one float per line, else ``column1`` ..."""
    return _names(len(_lines(path)[0][1].split(",")))


def _names(width: int) -> list[str]:
    """The channel names of a dump of ``width`` floats per line."""
    return [CHANNEL] if width == 1 else [f"column{k + 1}" for k in range(width)]


def read(path: Path, fmt: str, channels, time_column, want_time: bool, progress: bool) -> Raw:
    """The asked ``channels`` of a dump, without time (``time_column`` is refused: it has none)."""
    if time_column is not None:
        raise InputError(f"{path} is an ODrive dump, which has no time column {time_column!r}: give a rate")
    lines = _lines(path, progress)
    width = len(lines[0][1].split(","))
    available = _names(width)
    asked = select(path, available, channels)
    values = np.full((len(lines), width), np.nan)
    for k, (n, line) in enumerate(lines):
        cells = line.split(",")
        try:
            if len(cells) != width:
                raise ValueError
            values[k] = [float(cell) for cell in cells]
        except ValueError:
            raise InputError(
                f"{path} line {n}: {line[:40]!r} is not {width} comma-separated number{'s' if width > 1 else ''}"
            ) from None
    return Raw(
        channels={name: values[:, available.index(name)] for name in asked}, units=dict.fromkeys(asked)
    )
