"""Frequency responses measured from an excitation run: cross-spectra with the known excitation.

With the excitation r injected into a loop (closed or open), the response from a signal u to a
signal y of the loop is ``H = S_ry / S_ru``: r is independent of the noise, so the estimate
is unbiased in a closed loop too, where the ratio ``S_uy / S_uu`` is not (the "indirect" or
joint input-output estimate). The spectra are Welch averages: Hann segments of ``nperseg``
samples with 50 % overlap, the detrended segments' DFTs evaluated at any frequency (at the
DFT's bins they equal ``scipy.signal.csd``'s), so that the resonators' own frequencies are
points of the estimate.

Random error (Bendat & Piersol, *Random Data*, 4th ed., 2010, sec. 9.2.3, eq. 9.73 and table
9.6): with coherence ``gamma^2`` between r and y and ``n_d`` averages, the normalized random
error of ``|H|`` is ``eps = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d))`` and the standard
deviation of the phase is about ``eps`` rad. The 95 % interval is ``|H| (1 +- 1.96 eps)`` and
``phase +- 1.96 eps``. The segments overlap by half, so ``n_d`` counts them as
``n_segments / 1.2`` independent averages (Welch's variance ratio for Hann at 50 %, about 1.2
for the overlap's correlation; Bendat & Piersol sec. 11.5.2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import get_window

from mprc.errors import InputError

__all__ = ["Frf", "Z95", "cross_spectra", "estimate_frf"]

#: the two-sided 95 % quantile of the normal distribution
Z95 = 1.959963984540054
#: Welch's variance ratio of 50 %-overlapped Hann segments: n_d = n_segments / this
_HANN_OVERLAP_RATIO = 1.2


@dataclass(frozen=True)
class Frf:
    """A measured frequency response H(j w) = S_ry / S_ru.

    Attributes
    ----------
    frequency_rad_s : numpy.ndarray
        Frequencies w [rad/s], increasing.
    response : numpy.ndarray
        H(j w), complex [unit of y per unit of u].
    coherence : numpy.ndarray
        gamma^2 between the excitation r and the output y [-], 0 to 1.
    averages : float
        n_d, the number of independent averages of the spectra.
    relative_error : numpy.ndarray
        eps, the gain's normalized random error and the phase's standard deviation [rad]:
        ``sqrt(eps_ry^2 + eps_ru^2)``, each ``eps = sqrt(1 - gamma^2) / (|gamma| sqrt(2 n_d))``
        (Bendat & Piersol eq. 9.73) of r with y and of r with u (0 when u is r).
    """

    frequency_rad_s: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    averages: float
    relative_error: np.ndarray

    @property
    def gain(self) -> np.ndarray:
        """|H| [unit of y per unit of u]."""
        return np.abs(self.response)

    @property
    def phase_rad(self) -> np.ndarray:
        """arg H, unwrapped along the frequencies [rad]."""
        return np.unwrap(np.angle(self.response))

    @property
    def gain_ci(self) -> tuple[np.ndarray, np.ndarray]:
        """The 95 % interval of |H|: (low, high), low clipped at 0."""
        eps = self.relative_error
        return np.maximum(self.gain * (1 - Z95 * eps), 0.0), self.gain * (1 + Z95 * eps)

    @property
    def phase_ci_rad(self) -> np.ndarray:
        """The half-width of the phase's 95 % interval [rad]."""
        return Z95 * self.relative_error


def cross_spectra(signals, rate_hz: float, w_rad_s, nperseg: int) -> tuple[np.ndarray, float]:
    """Welch cross-spectral matrix of ``signals`` at the frequencies ``w_rad_s``.

    Parameters
    ----------
    signals : sequence of array_like, each shape (n,)
        The sampled signals, equally spaced at ``rate_hz``.
    rate_hz : float
        Sample rate [Hz].
    w_rad_s : array_like
        Frequencies [rad/s], below the Nyquist frequency pi rate_hz.
    nperseg : int
        Samples per Hann segment; the segments overlap by half.

    Returns
    -------
    S : complex ndarray, shape (len(signals), len(signals), len(w_rad_s))
        ``S[a, b] = mean over segments of conj(X_a) X_b`` (one-sided scale left out: it cancels in
        every ratio and coherence).
    averages : float
        n_d, the independent averages (`Frf.averages`).
    """
    x = np.asarray([np.asarray(s, dtype=float) for s in signals])
    n = x.shape[1]
    if n < nperseg:
        raise InputError(f"the log holds {n} samples, fewer than one segment of {nperseg}")
    step = nperseg // 2
    starts = np.arange(0, n - nperseg + 1, step)
    window = get_window("hann", nperseg)  # scipy.signal.csd's
    w = np.asarray(w_rad_s, dtype=float)
    kernel = np.exp(-1j * np.outer(w / rate_hz, np.arange(nperseg))) * window  # (nw, nperseg)
    segments = np.stack([x[:, s : s + nperseg] for s in starts], axis=1)  # (ns, nseg, nperseg)
    segments = segments - segments.mean(axis=2, keepdims=True)
    X = segments @ kernel.T  # (ns, nseg, nw)
    S = np.einsum("asw,bsw->abw", np.conj(X), X) / len(starts)
    return S, len(starts) / _HANN_OVERLAP_RATIO if len(starts) > 1 else 1.0


def estimate_frf(r, u, y, rate_hz: float, w_rad_s, nperseg: int) -> Frf:
    """H = S_ry / S_ru from the excitation ``r`` (closed-loop safe), its coherence and averages.

    Parameters
    ----------
    r, u, y : array_like, shape (n,)
        The excitation, the response's input and output, sampled together at ``rate_hz``. With
        ``u`` the excitation itself, H is the response from r to y.
    rate_hz : float
        Sample rate [Hz].
    w_rad_s : array_like
        Frequencies [rad/s] to estimate at.
    nperseg : int
        Samples per Welch segment.

    Returns
    -------
    Frf
        Its coherence is that of r and y, which sets the random error of H (with u = r exact).
    """
    S, averages = cross_spectra([r, u, y], rate_hz, w_rad_s, nperseg)
    tiny = np.finfo(float).tiny
    power = np.maximum(np.real(np.diagonal(S, axis1=0, axis2=1)).T, tiny)  # (3, nw)

    def coherence(b):
        return np.clip(np.abs(S[0, b]) ** 2 / (power[0] * power[b]), 0.0, 1.0)

    def eps(g2):
        g2 = np.clip(g2, 1e-12, 1.0)
        return np.sqrt(1.0 - g2) / np.sqrt(2.0 * averages * g2)

    g2_ry, g2_ru = coherence(2), coherence(1)
    return Frf(
        frequency_rad_s=np.asarray(w_rad_s, dtype=float),
        response=S[0, 2] / np.where(S[0, 1] == 0, tiny, S[0, 1]),
        coherence=g2_ry,
        averages=float(averages),
        relative_error=np.hypot(eps(g2_ry), eps(g2_ru)),
    )
