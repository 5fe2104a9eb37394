"""The measured frequency responses of ``frf.csv`` (written by ``mprc identify``), read and checked.

Columns: ``loop,frequency_rad_s,gain,phase_rad,coherence,gain_ci_low,gain_ci_high,phase_ci_rad``, one row
per loop and frequency. ``loop`` is ``speed_plant`` (the speed loop's G', current injected at the
current reference [A] -> measured speed [rad/s], the speed loop closed) or ``current_closed`` (the closed current loop,
current reference -> current [A/A]); ``phase_rad`` is unwrapped along the frequency; the ``*_ci*`` columns
give the 95 % interval (``phase_ci_rad`` its half-width).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mprc.errors import InputError

__all__ = ["FRF_COLUMNS", "FRF_LOOPS", "MeasuredResponse", "read_frf"]

#: the columns of frf.csv, in order
FRF_COLUMNS = (
    "loop",
    "frequency_rad_s",
    "gain",
    "phase_rad",
    "coherence",
    "gain_ci_low",
    "gain_ci_high",
    "phase_ci_rad",
)
#: the loops frf.csv can hold
FRF_LOOPS = ("speed_plant", "current_closed")


@dataclass(frozen=True)
class MeasuredResponse:
    """One loop's measured response: arrays over strictly increasing ``frequency_rad_s`` (the points
    kept), and ``band_rad_s``, the lowest and the highest frequency of the file's rows [rad/s]."""

    loop: str
    band_rad_s: tuple[float, float]
    frequency_rad_s: np.ndarray
    gain: np.ndarray
    phase_rad: np.ndarray
    coherence: np.ndarray
    gain_ci_low: np.ndarray
    gain_ci_high: np.ndarray
    phase_ci_rad: np.ndarray

    def at(self, w_rad_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Response (complex), phase half-width [rad] and relative gain half-width at ``w_rad_s``,
        interpolated linearly in log frequency between the points kept (gain in log, phase unwrapped;
        the nearest kept point's beyond the outermost ones); InputError for a frequency outside the
        measured band."""
        w = np.atleast_1d(np.asarray(w_rad_s, dtype=float))
        lo, hi = self.band_rad_s
        out = w[(w < lo * (1 - 1e-9)) | (w > hi * (1 + 1e-9))]
        if out.size:
            raise InputError(
                f"--frf loop {self.loop}: frequency {out[0]:.6g} rad/s is outside the measured band "
                f"[{lo:.6g}, {hi:.6g}] rad/s; expected a measurement covering every resonator frequency"
            )
        x, xi = np.log(self.frequency_rad_s), np.log(w)
        gain = np.exp(np.interp(xi, x, np.log(self.gain)))
        phase = np.interp(xi, x, self.phase_rad)
        ci = np.interp(xi, x, self.phase_ci_rad)
        with np.errstate(divide="ignore"):  # a lower bound of 0: an unbounded relative interval
            spread = np.maximum(np.log(self.gain_ci_high / self.gain), np.log(self.gain / self.gain_ci_low))
        rel = np.interp(xi, x, np.minimum(spread, 10.0))
        return gain * np.exp(1j * phase), ci, rel


def read_frf(path, min_coherence: float = 0.0) -> dict[str, MeasuredResponse]:
    """The loops of ``frf.csv`` at ``path``, by name, keeping the points whose coherence is at least
    ``min_coherence`` (the others, e.g. at a ripple's frequency where the disturbance swamps the
    excitation, are left to the interpolation between their neighbours); InputError (one line) for a
    missing file or column, an unknown loop, a value that is not a finite number, a gain or interval out
    of order, a coherence outside [0, 1], a frequency that does not increase within a loop, or a loop
    with fewer than two points kept."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError(f"--frf {str(p)!r} cannot be read: {exc.strerror}") from None
    rows = list(csv.DictReader(text.splitlines()))
    header = rows and list(rows[0]) or (text.splitlines() or [""])[0].split(",")
    missing = [c for c in FRF_COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"--frf {str(p)!r}: column {missing[0]!r} is missing; expected {','.join(FRF_COLUMNS)}"
        )
    data: dict[str, list[list[float]]] = {}
    for n, row in enumerate(rows, start=2):
        loop = row["loop"]
        if loop not in FRF_LOOPS:
            raise InputError(
                f"--frf {str(p)!r} line {n}: loop = {loop!r} is invalid: expected one of {', '.join(FRF_LOOPS)}"
            )
        values = []
        for c in FRF_COLUMNS[1:]:
            try:
                v = float(row[c])
            except (TypeError, ValueError):
                v = math.nan
            if not math.isfinite(v):
                raise InputError(
                    f"--frf {str(p)!r} line {n}: {c} = {row[c]!r} is invalid: expected a finite number"
                )
            values.append(v)
        f, g, _, coh, lo, hi, ci = values
        checks = (
            ("frequency_rad_s", f, f > 0, "above 0"),
            ("gain", g, g > 0, "above 0"),
            ("coherence", coh, 0 <= coh <= 1, "in [0, 1]"),
            ("gain_ci_low", lo, 0 <= lo <= g, "in [0, gain]"),
            ("gain_ci_high", hi, hi >= g, "at least gain"),
            ("phase_ci_rad", ci, ci >= 0, "at least 0"),
        )
        for name, v, ok, expected in checks:
            if not ok:
                raise InputError(f"--frf {str(p)!r} line {n}: {name} = {v:g} is invalid: expected {expected}")
        if loop in data and f <= data[loop][-1][0]:
            raise InputError(
                f"--frf {str(p)!r} line {n}: frequency_rad_s = {f:g} is invalid: expected above the loop "
                f"{loop}'s previous {data[loop][-1][0]:g} (increasing)"
            )
        data.setdefault(loop, []).append(values)
    if not data:
        raise InputError(f"--frf {str(p)!r} holds no rows; expected a row per loop and frequency")
    out = {}
    for loop, vals in data.items():
        a = np.array(vals).T
        keep = a[3] >= min_coherence
        if keep.sum() < 2:
            raise InputError(
                f"--frf {str(p)!r}: loop {loop} has {int(keep.sum())} points with coherence >= {min_coherence:g}; "
                f"expected at least 2"
            )
        out[loop] = MeasuredResponse(loop, (float(a[0, 0]), float(a[0, -1])), *a[:, keep])
    return out
