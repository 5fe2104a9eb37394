"""A log's time base: uniform at a given rate, or a time column's (epoch or relative), made to start
at 0, checked to increase, and its jitter and gaps described (they are kept, not resampled away:
the fits are made at the real sample times)."""

from __future__ import annotations

import datetime as dt

import numpy as np

from mprc.errors import InputError

__all__ = ["EPOCH_S", "GAP_FACTOR", "uniform", "relative", "describe"]

#: a first time above this [s] is taken as a Unix epoch time (1973 on), made relative
EPOCH_S = 1e8

#: a step longer than this many median steps is a gap
GAP_FACTOR = 1.5


def uniform(count: int, rate_hz: float) -> np.ndarray:
    """``count`` sample times k / ``rate_hz`` [s]; InputError for a rate that is not a positive number."""
    if not (isinstance(rate_hz, (int, float)) and np.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate {rate_hz!r} is not a positive number of Hz")
    return np.arange(count) / float(rate_hz)


def relative(path, name: str, t: np.ndarray) -> tuple[np.ndarray, str | None]:
    """The times ``t`` [s] of time column ``name`` from the first (t[0] == 0), and the first's absolute
    time (ISO 8601 UTC) when they are epoch times, else None. InputError where they go backwards
    or repeat."""
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        how = "goes backwards" if steps[bad[0]] < 0 else "repeats a time"
        raise InputError(
            f"{path} time column {name!r} {how} at sample {k}: {float(t[k])!r} s after {float(t[k - 1])!r} s "
            f"({bad.size} such step{'s' if bad.size > 1 else ''}); expected increasing times"
        )
    start = None
    if t.size and t[0] > EPOCH_S:
        start = dt.datetime.fromtimestamp(float(t[0]), dt.timezone.utc).isoformat().replace("+00:00", "Z")
    return t - t[0], start


def describe(t_s: np.ndarray, origin: str) -> list[str]:
    """The notes on the time base ``t_s`` (from the first sample, increasing): where it comes from
    (``origin``), its mean rate and jitter (RMS of dt over mean dt), and its gaps (dt > `GAP_FACTOR`
    median dt: count, longest, first at t)."""
    if t_s.size < 2:
        return [f"time base: {origin}, {t_s.size} sample"]
    steps = np.diff(t_s)
    mean = float(steps.mean())
    median = float(np.median(steps))
    gap = steps > GAP_FACTOR * median
    regular = steps[~gap]
    jitter = float(np.sqrt(np.mean((regular - regular.mean()) ** 2)) / regular.mean())
    notes = [
        f"time base: {origin}, {t_s.size} samples over {t_s[-1]:.6g} s, {1 / mean:.6g} Hz on average, "
        f"jitter {100 * jitter:.3g} % (RMS of dt over mean dt, gaps aside)"
    ]
    if gap.any():
        first = int(np.flatnonzero(gap)[0])
        notes.append(
            f"{int(gap.sum())} gap{'s' if gap.sum() > 1 else ''} (dt > {GAP_FACTOR:g} x the median "
            f"{median:.6g} s), the longest {steps[gap].max():.6g} s, the first at t = {t_s[first]:.6g} s; "
            f"kept as they are"
        )
    return notes
