"""The steady state of a run, measured from the run itself: where the targeted harmonics stop falling
(`steady_from`), the speed error over that window (`error_stats`) and the largest spectral peak
outside the targets (`largest_other_peak`), for `mprc.studies.comparison.compare`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mprc.harmonics import fit_harmonics
from mprc.sim.result import Result

__all__ = [
    "STEADY_MIN_S",
    "STEADY_PARTS",
    "SETTLED_DB",
    "STEADY_STEP_S",
    "resolvable",
    "steady_from",
    "error_stats",
    "Peak",
    "largest_other_peak",
    "nearest",
    "thinned",
]

#: a window [t0, end] is split into this many equal parts, whose fits must agree (`steady_from`): a ripple
#: whose amplitude beats or wanders makes some of them disagree even where two halves happen to match
STEADY_PARTS = 3
#: the shortest steady window [s]: each of its `STEADY_PARTS` parts still holds every fitted harmonic's period
STEADY_MIN_S = 1.5
#: a window [t0, end] is steady when each target's amplitudes fitted over its `STEADY_PARTS` parts lie
#: within this of each other [dB] (a ripple still falling, rising or beating spreads more)
SETTLED_DB = 1.0
#: the step of the candidate window starts [s]
STEADY_STEP_S = 0.25


def resolvable(freqs_rad_s) -> tuple[list[float], list[float]]:
    """(the frequencies whose period fits in a part of the shortest steady window, `STEADY_MIN_S` /
    `STEADY_PARTS`; the others, left out of every fit) [rad/s]."""
    keep = [f for f in freqs_rad_s if 2 * math.pi / f <= STEADY_MIN_S / STEADY_PARTS]
    return keep, [f for f in freqs_rad_s if f not in keep]


def nearest(fits, freq_rad_s: float) -> float:
    """The amplitude of the fitted harmonic closest to ``freq_rad_s``."""
    return min(fits, key=lambda h: abs(h.frequency_rad_s - freq_rad_s)).amplitude


def _db(after: float, before: float) -> float:
    return 20.0 * math.log10(after / before) if after > 0 and before > 0 else math.nan


def thinned(r: Result, freqs_rad_s) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], omega [rad/s]) of ``r`` on every k-th sample, k the largest that keeps 8 samples a period of
    the highest of ``freqs_rad_s``: the short windows' fits of a 20 kHz run 15 times cheaper at 1047 rad/s."""
    stride = max(1, int(math.pi / (4 * max(freqs_rad_s) * float(r.t_s[1] - r.t_s[0]))))
    return r.t_s[::stride], r["omega_rad_s"][::stride]


def steady_from(r: Result, freqs_rad_s, targets_rad_s, t_from_s: float) -> float | None:
    """The first window start, from ``t_from_s`` in steps of `STEADY_STEP_S`, whose window to the run's
    end (at least `STEADY_MIN_S` long) is steady: each target's amplitude, fitting ``freqs_rad_s``
    jointly over each of the window's `STEADY_PARTS` parts, the same to `SETTLED_DB`, and the run's
    verdict over the window (`mprc.sim.result.Result.assessment_from`) ``settled``; None when no window
    of the run is [s]."""
    t_end = float(r.t_s[-1])
    t, x = thinned(r, freqs_rad_s)
    for t0 in np.arange(t_from_s, t_end - STEADY_MIN_S + 1e-9, STEADY_STEP_S):
        edges = np.linspace(t0, t_end, STEADY_PARTS + 1)
        parts = [
            fit_harmonics(t, x, freqs_rad_s, window=(float(a), float(b)))
            for a, b in zip(edges[:-1], edges[1:])
        ]
        spreads = [
            _db(max(amps), min(amps)) for amps in ([nearest(p, f) for p in parts] for f in targets_rad_s)
        ]
        if all(s <= SETTLED_DB for s in spreads) and r.assessment_from(float(t0)).settled:
            return float(t0)
    return None


def _inside(r: Result, window_s) -> np.ndarray:
    return (r.t_s >= window_s[0]) & (r.t_s <= window_s[1])


def error_stats(r: Result, window_s) -> tuple[float, float]:
    """(RMS, peak-to-peak) of omega - omega_ref over ``window_s`` [rad/s]."""
    m = _inside(r, window_s)
    e = r["omega_rad_s"][m] - r["omega_ref_rad_s"][m]
    return float(np.sqrt(np.mean(e**2))), float(np.ptp(e))


@dataclass(frozen=True)
class Peak:
    """The largest spectral peak of the speed outside the targets: its frequency [rad/s] and its
    amplitude [rad/s], fitted jointly with the run's harmonics."""

    frequency_rad_s: float
    amplitude_rad_s: float


def largest_other_peak(r: Result, window_s, freqs_rad_s, targets_rad_s, top_rad_s: float) -> Peak:
    """The largest peak of the speed's Hann-windowed spectrum over ``window_s`` between two spectral
    lines' worth of the window (and 5 rad/s) and ``top_rad_s``, more than three lines away from each
    target; its amplitude is fitted with ``freqs_rad_s`` (the fitted harmonic's, when the peak is one)."""
    m = _inside(r, window_s)
    t, x = r.t_s[m], r["omega_rad_s"][m]
    x = x - np.mean(x)
    dt = float(t[1] - t[0])
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    w = 2 * np.pi * np.fft.rfftfreq(x.size, dt)
    line = float(w[1])
    keep = (w > max(5.0, 2 * line)) & (w < top_rad_s)
    for f in targets_rad_s:
        keep &= np.abs(w - f) > 3 * line
    k = int(np.flatnonzero(keep)[np.argmax(spec[keep])])
    if 0 < k < spec.size - 1:  # the parabola through the log amplitudes of the three lines
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
        peak = float(w[k] + 0.5 * line * (a - c) / (a - 2 * b + c)) if a - 2 * b + c < 0 else float(w[k])
    else:
        peak = float(w[k])
    near = min(freqs_rad_s, key=lambda f: abs(f - peak)) if freqs_rad_s else math.inf
    if abs(near - peak) <= line:  # one of the fitted harmonics
        return Peak(float(near), nearest(r.harmonics("omega_rad_s", freqs_rad_s, window_s), near))
    fits = fit_harmonics(t, r["omega_rad_s"][m], [*freqs_rad_s, peak])
    return Peak(peak, fits[-1].amplitude)
