"""Amplitude spectra of a recorded signal and the significant lines in them.

`amplitude_spectrum` (over time: positions in rad/s) and `order_spectrum` (over a rotating angle:
positions in cycles per revolution) window the samples and scale the FFT so that a sinusoid
``A sin(...)`` reads ``A``; `significant_peaks` picks the lines that stand out of the spectrum's
local noise floor. The default window is the 4-term Blackman-Harris: its sidelobes are 92 dB down,
so a strong line leaves no false peaks beside it, and zero padded 4 times its scalloping is
below 1 % (a Hann window's is up to 15 %, and its -31 dB sidelobes stand out of a quiet floor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.ndimage import median_filter
from scipy.signal import find_peaks, get_window

from mprc.errors import InputError
from mprc.harmonics import finite_vector

__all__ = ["Peak", "amplitude_spectrum", "order_spectrum", "significant_peaks"]

#: the window of the spectra: a name or tuple that `scipy.signal.get_window` takes
DEFAULT_WINDOW = "blackmanharris"
#: points of the padded spectrum per FFT line
DEFAULT_ZERO_PAD = 4
#: relative spread of the sample spacing above which the samples are first resampled onto a uniform grid
MAX_SPACING_JITTER = 1e-6
#: points of the running median that is the spectrum's noise floor (64 FFT lines at the default padding;
#: odd, so that it is centred)
FLOOR_POINTS = 257
#: lines this far below the strongest are left out: the default window's sidelobes (92 dB down) could
#: make them [dB]
DYNAMIC_RANGE_dB = 90.0


@dataclass(frozen=True)
class Peak:
    """A line of a spectrum.

    Attributes
    ----------
    position : float
        Where it is: [rad/s] in a frequency spectrum (`amplitude_spectrum`), or the order [cycles per
        revolution] in an order spectrum (`order_spectrum`); interpolated between the spectrum's points.
    amplitude : float
        Its amplitude in the signal's unit (a sinusoid ``A sin(...)`` reads ``A``), interpolated likewise.
    prominence_dB : float
        How far it stands above the spectrum's local noise floor (the running median) and above the
        valleys that part it from any stronger line, whichever is less [dB].
    """

    position: float
    amplitude: float
    prominence_dB: float


def amplitude_spectrum(
    t_s: ArrayLike, x: ArrayLike, window=DEFAULT_WINDOW, zero_pad: int = DEFAULT_ZERO_PAD
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of the samples ``x`` at times ``t_s``.

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Sample times [s], increasing. Spaced unevenly by more than 1e-6 relative, the samples are first
        interpolated linearly onto a uniform grid at the median spacing.
    x : array_like, shape (n,)
        Samples, any unit; the mean is removed.
    window : str or tuple
        The window, as `scipy.signal.get_window` takes it (default Blackman-Harris).
    zero_pad : int
        Points per FFT line (the record padded with zeros to ``zero_pad`` times its length), so that a
        line between two FFT frequencies is drawn near its height.

    Returns
    -------
    positions : ndarray
        Angular frequencies from 0 to the Nyquist frequency [rad/s].
    amplitudes : ndarray
        Amplitude in the unit of ``x``, the window's coherent gain divided out: a sinusoid of amplitude
        ``A`` reads ``A`` at its frequency, within the window's scalloping between the padded points
        (measured for the default: within 0.6 %).
    """
    return _spectrum("t_s", t_s, x, window, zero_pad)


def order_spectrum(
    theta_rad: ArrayLike, x: ArrayLike, window=DEFAULT_WINDOW, zero_pad: int = DEFAULT_ZERO_PAD
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of ``x`` over a rotating angle (order tracking): the samples
    interpolated onto a uniform grid of ``theta_rad``, so that a component periodic in the angle is
    one line however the speed varies.

    Parameters
    ----------
    theta_rad : array_like, shape (n,)
        The angle at each sample [rad], e.g. the gimbal's mechanical angle; it must turn one way
        (a run that reverses has no order spectrum).
    x, window, zero_pad
        As for `amplitude_spectrum`.

    Returns
    -------
    positions : ndarray
        Orders [cycles per revolution of the angle].
    amplitudes : ndarray
        As for `amplitude_spectrum`.
    """
    theta = finite_vector("theta_rad", theta_rad)
    if theta.size > 1 and theta[-1] < theta[0]:
        theta = -theta
    return _spectrum("theta_rad", theta, x, window, zero_pad)


def significant_peaks(
    positions: ArrayLike,
    amplitudes: ArrayLike,
    *,
    min_prominence_dB: float = 15.0,
    max_peaks: int = 20,
    min_position: float | None = None,
    floor_points: int = FLOOR_POINTS,
    dynamic_range_dB: float = DYNAMIC_RANGE_dB,
) -> list[Peak]:
    """The lines of a spectrum that stand ``min_prominence_dB`` out of its noise, strongest first.

    A line is a local maximum that stands ``min_prominence_dB`` above the spectrum's noise floor, the
    running median over ``floor_points`` points, and as far above the valleys that part it from any
    stronger line (`scipy.signal.find_peaks`' prominence, in dB), so that a strong line's skirt is not
    taken for lines of its own, and no more than ``dynamic_range_dB`` below the strongest line (beyond
    the window's sidelobes a strong line's leakage shows lines of its own). Its position and amplitude are interpolated by the parabola through the
    logarithms of the three points around the maximum.

    The default of 15 dB: white noise's amplitude spectrum (Rayleigh distributed) exceeds its median
    by a factor k in a share exp(-k^2 ln 2) of its points, 1e-3 at 10 dB (a false line every thousand
    points), 3e-10 at 15 dB.

    Parameters
    ----------
    positions, amplitudes : array_like, shape (m,)
        A spectrum, as `amplitude_spectrum` or `order_spectrum` return it.
    min_prominence_dB : float
        The least prominence of a line [dB].
    max_peaks : int
        The most lines returned.
    min_position : float, optional
        Lines below this position are left out (e.g. the slow drift near 0); default: none.
    floor_points : int
        Points of the running median that is the noise floor (wide against a line's width).
    dynamic_range_dB : float
        How far below the strongest line a line may be [dB] (the default is the default window's).

    Returns
    -------
    list of Peak
        By amplitude, largest first.
    """
    w, a = finite_vector("positions", positions), finite_vector("amplitudes", amplitudes)
    if w.size != a.size:
        raise InputError(f"positions and amplitudes differ in length: {w.size} vs {a.size} points")
    if not max_peaks >= 1:
        raise InputError(f"max_peaks = {max_peaks} is invalid: expected an integer of at least 1")
    if not (isinstance(floor_points, int) and floor_points >= 3):
        raise InputError(f"floor_points = {floor_points!r} is invalid: expected an integer of at least 3")
    if not (math.isfinite(min_prominence_dB) and math.isfinite(dynamic_range_dB)):
        raise InputError(
            f"min_prominence_dB = {min_prominence_dB} and dynamic_range_dB = {dynamic_range_dB} are "
            "invalid: expected finite numbers [dB]"
        )
    tiny = max(float(a.max()), math.ulp(1.0)) * 1e-15  # (an exact zero would take the logarithm to -inf)
    level_dB = 20 * np.log10(np.maximum(a, tiny))
    floor_dB = 20 * np.log10(np.maximum(median_filter(a, size=floor_points, mode="reflect"), tiny))
    above_dB = level_dB - floor_dB
    index, props = find_peaks(above_dB, height=min_prominence_dB, prominence=min_prominence_dB)
    if index.size:
        strong = level_dB[index] >= level_dB[index].max() - dynamic_range_dB
        index, props = index[strong], {k: v[strong] for k, v in props.items()}
    prominence_dB = np.minimum(props["peak_heights"], props["prominences"])
    peaks = [_interpolated(w, level_dB, k, float(s)) for k, s in zip(index, prominence_dB)]
    if min_position is not None:
        peaks = [p for p in peaks if p.position >= min_position]
    return sorted(peaks, key=lambda p: p.amplitude, reverse=True)[:max_peaks]


def _interpolated(w: np.ndarray, level_dB: np.ndarray, k: int, prominence_dB: float) -> Peak:
    """The peak at point ``k`` (an interior local maximum), its position and level from the parabola
    through the three levels [dB] around it (exact for a Gaussian line)."""
    a, b, c = level_dB[k - 1 : k + 2]
    curvature = a - 2 * b + c
    shift = 0.5 * (a - c) / curvature if curvature < 0 else 0.0
    position = float(w[k] + shift * (w[k + 1] - w[k - 1]) / 2)
    return Peak(position, float(10 ** ((b - 0.25 * (a - c) * shift) / 20)), prominence_dB)


def _spectrum(name: str, abscissa, x, window, zero_pad: int) -> tuple[np.ndarray, np.ndarray]:
    """The amplitude spectrum of ``x`` over an increasing ``abscissa`` (time or angle), named ``name``
    in the messages; positions in radians per unit of the abscissa."""
    u, x = finite_vector(name, abscissa), finite_vector("x", x)
    if u.size != x.size:
        raise InputError(f"{name} and x differ in length: {u.size} vs {x.size} samples")
    if u.size < 8:
        raise InputError(f"{u.size} samples are too few for a spectrum: expected at least 8")
    if not (isinstance(zero_pad, int) and zero_pad >= 1):
        raise InputError(f"zero_pad = {zero_pad!r} is invalid: expected an integer of at least 1")
    step = np.diff(u)
    if not np.all(step > 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise InputError(
            f"{name}[{k + 1}] = {u[k + 1]:g} does not increase from {name}[{k}] = {u[k]:g}: "
            "a spectrum needs increasing sample positions"
        )
    du = float(np.median(step))
    if np.max(np.abs(step - du)) > MAX_SPACING_JITTER * du:
        grid = u[0] + du * np.arange(int((u[-1] - u[0]) / du * (1 + 1e-12)) + 1)
        x = np.interp(grid, u, x)
    try:
        h = get_window(window, x.size)
    except (ValueError, TypeError) as exc:
        raise InputError(f"window = {window!r} is invalid: {exc}") from None
    spectrum = np.abs(np.fft.rfft(h * (x - x.mean()), zero_pad * x.size)) * (2 / h.sum())
    spectrum[0] /= 2  # (the constant has no mirror line; the mean is removed, so it reads about 0)
    if zero_pad * x.size % 2 == 0:
        spectrum[-1] /= 2  # (nor has the Nyquist frequency's)
    return 2 * math.pi * np.fft.rfftfreq(zero_pad * x.size, du), spectrum
