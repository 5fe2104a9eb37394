"""Harmonic analysis: amplitude and phase of given frequencies by a joint least-squares fit."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mprc.errors import InputError

__all__ = [
    "Harmonic",
    "fit_harmonics",
    "fit_angle_harmonics",
    "SAMPLES_PER_PARAMETER",
    "default_harmonics",
    "summary_harmonics",
    "left_out_note",
    "finite_vector",
]

SAMPLES_PER_PARAMETER = 3
"""Fewest samples in the window per fitted parameter."""


@dataclass(frozen=True)
class Harmonic:
    """One fitted component ``amplitude * sin(frequency_rad_s * t + phase_rad)``.

    Attributes
    ----------
    frequency_rad_s : float
        Angular frequency [rad/s].
    amplitude : float
        Peak amplitude, in the unit of the fitted signal.
    phase_rad : float
        Phase [rad], in [-pi, pi], referred to t = 0 (not to the start of the window).
    """

    frequency_rad_s: float
    amplitude: float
    phase_rad: float

    def as_dict(self, unit: str = "") -> dict[str, float]:
        """Return the fields as a JSON-ready dict.

        Parameters
        ----------
        unit : str, optional
            Unit suffix of the amplitude key: ``"rad_s"`` gives ``"amplitude_rad_s"``. Empty
            (the default, for a signal of unknown unit) gives ``"amplitude"``.

        Returns
        -------
        dict
            ``{"frequency_rad_s": ..., "amplitude[_unit]": ..., "phase_rad": ...}``
        """
        key = f"amplitude_{unit}" if unit else "amplitude"
        return {"frequency_rad_s": self.frequency_rad_s, key: self.amplitude, "phase_rad": self.phase_rad}


def fit_harmonics(
    t_s: ArrayLike,
    x: ArrayLike,
    freqs_rad_s: ArrayLike,
    window: Sequence[float] | None = None,
    detrend: bool = False,
) -> list[Harmonic] | list[list[Harmonic]]:
    """Fit sinusoids of known frequencies to samples, jointly, by linear least squares.

    The model is ``x(t) = c [+ d t] + sum_k a_k cos(w_k t) + b_k sin(w_k t)``; each pair is
    reported as ``A_k sin(w_k t + phi_k)`` with ``A_k = hypot(a_k, b_k)`` and
    ``phi_k = atan2(a_k, b_k)``, so a pure ``sin(w t)`` has phase 0 and ``cos(w t)`` has
    phase pi/2. Time stamps may be in any order and spacing.

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Sample times [s].
    x : array_like, shape (n,) or (k, n)
        Samples, any unit; or ``k`` signals on the same sample times (a sweep's PI reference and
        its MPRC run), fitted with one design matrix: each row's fit is the one it would get
        alone, to the bit.
    freqs_rad_s : array_like, shape (m,)
        Distinct, positive angular frequencies [rad/s]. The constant is always fitted, so
        0 is not allowed.
    window : (float, float), optional
        ``(t0, t1)`` [s]: fit only the samples with ``t0 <= t <= t1``. Default: all.
    detrend : bool, optional
        Also fit a linear trend ``d t`` (default False).

    Returns
    -------
    list of Harmonic, or list of k such lists for a 2-D ``x``
        One per frequency, in the order given (for each signal, in the order of ``x``'s rows).

    Raises
    ------
    InputError
        For empty, mismatched or non-finite samples; non-positive, non-finite or repeated
        frequencies; a window with fewer than ``SAMPLES_PER_PARAMETER`` samples per fitted
        parameter or shorter than the period of a frequency; frequencies the samples cannot
        tell apart (aliases).
    """
    t, w = finite_vector("t_s", t_s), finite_vector("freqs_rad_s", freqs_rad_s)
    x = _signals("x", x)
    if t.size != x.shape[-1]:
        raise InputError(f"t_s and x differ in length: {t.size} vs {x.shape[-1]} samples")
    if np.any(w <= 0):
        raise InputError(
            f"harmonic frequency {w[w <= 0][0]:g} rad/s is not positive (the constant is always fitted)"
        )
    values, counts = np.unique(w, return_counts=True)
    if np.any(counts > 1):
        raise InputError(f"harmonic frequency {values[counts > 1][0]:g} rad/s is listed twice")
    if window is not None:
        t0, t1 = window
        if not t0 < t1:
            raise InputError(f"window ({t0:g}, {t1:g}) s is empty: it needs t0 < t1")
        inside = (t >= t0) & (t <= t1)
        if not inside.all():  # (a window that holds every sample needs no copies)
            t, x = t[inside], np.ascontiguousarray(x[..., inside])  # (a mask on the last axis gives F order)
    n_params = 1 + bool(detrend) + 2 * w.size
    if t.size < SAMPLES_PER_PARAMETER * n_params:
        raise InputError(
            f"{t.size} samples in the window, need at least "
            f"{SAMPLES_PER_PARAMETER * n_params} to fit {n_params} parameters"
        )
    span_s = float(t.max() - t.min())
    if 2 * math.pi / w.min() > span_s:
        raise InputError(
            f"harmonic {w.min():g} rad/s has period {2 * math.pi / w.min():.4g} s, "
            f"longer than the {span_s:.4g} s window: it cannot be resolved"
        )

    nyquist = math.pi / float(np.median(np.diff(t if np.all(t[1:] >= t[:-1]) else np.sort(t))))
    if w.max() >= nyquist:
        raise InputError(
            f"harmonic {w.max():g} rad/s is at or above the Nyquist frequency {nyquist:.6g} rad/s "
            "of these samples: it would alias"
        )
    trend = (t - 0.5 * (t.min() + t.max())) / span_s if detrend else None
    equations, rhs = _normal_equations(np.atleast_2d(x), lambda rows: np.outer(t[rows], w), w, trend)
    fits = [_solve(equations, r) for r in rhs]
    return fits if x.ndim == 2 else fits[0]


def fit_angle_harmonics(
    t_s: ArrayLike, x: ArrayLike, angles_rad: Sequence[ArrayLike], window: Sequence[float] | None = None
) -> list[Harmonic]:
    """Fit components periodic in given angles (order tracking), jointly, by least squares.

    For ripple periodic in a rotating angle whose speed varies (cogging in 60 theta, the gyro
    torque in the rotor angle): ``x = c + d t + sum_k A_k sin(angle_k(t) + phi_k)``.

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Sample times [s].
    x : array_like, shape (n,)
        Samples, any unit.
    angles_rad : sequence of array_like, each shape (n,)
        The angle track of each component [rad], e.g. ``60 * theta`` or the rotor angle.
    window : (float, float), optional
        ``(t0, t1)`` [s]: fit only the samples with ``t0 <= t <= t1``.

    Returns
    -------
    list of Harmonic
        One per angle; ``frequency_rad_s`` is the angle's mean absolute rate over the window (the
        angle it travels, back and forth, per second). An angle that reverses (case 4's sine) is
        resolved as long as it covers a whole period.
    """
    t, x = finite_vector("t_s", t_s), finite_vector("x", x)
    angles = [finite_vector(f"angles_rad[{i}]", a) for i, a in enumerate(angles_rad)]
    if any(a.size != t.size for a in angles) or x.size != t.size:
        raise InputError(
            f"t_s, x and the angle tracks differ in length: {t.size}, {x.size}, "
            f"{', '.join(str(a.size) for a in angles)}"
        )
    if window is not None:
        inside = (t >= window[0]) & (t <= window[1])
        if not inside.all():  # (a window that holds every sample needs no copies)
            t, x, angles = t[inside], x[inside], [a[inside] for a in angles]
    if t.size < SAMPLES_PER_PARAMETER * (2 + 2 * len(angles)):
        raise InputError(f"{t.size} samples in the window are too few for {len(angles)} angle tracks")
    span_s = float(t.max() - t.min())
    if any(np.ptp(a) < 2 * math.pi for a in angles):
        raise InputError("an angle track covers less than one period in the window: it cannot be resolved")
    travel = np.array([np.abs(np.diff(a)).sum() for a in angles])  # = |net turn| while it never reverses
    equations, rhs = _normal_equations(
        x[np.newaxis],
        lambda rows: np.column_stack([a[rows] for a in angles]),
        travel / span_s,
        (t - 0.5 * (t.min() + t.max())) / span_s,
    )
    return _solve(equations, rhs[0])


#: rows of the design matrix formed at once (the fit's memory does not grow with the samples)
_BLOCK_ROWS = 1 << 16
#: the largest condition number of the design matrix for which harmonics count as told apart
MAX_CONDITION = 1e6


@dataclass
class _NormalEquations:
    """The equilibrated normal matrix of a fit's design matrix ``D`` and the column scale."""

    freqs: np.ndarray
    scale: np.ndarray
    normal: np.ndarray


def _normal_equations(
    x: np.ndarray, angles, freqs: np.ndarray, trend: np.ndarray | None
) -> tuple[_NormalEquations, np.ndarray]:
    """The normal equations ``D^T D c = D^T x_i`` of the design matrix ``D = [1, trend, cos(angles),
    sin(angles)]``, checked, and their right-hand sides, one row per signal ``x_i`` of ``x``
    (shape (k, n): the signals on the same samples share ``D``).

    ``angles(rows)`` gives the angle columns of a slice of the samples. The equations are summed
    block by block, so memory does not grow with the samples; each signal's right-hand side is
    summed block by block as it would be alone (the same numbers, to the bit). Sinusoids over
    whole periods are nearly orthogonal (cond(D) of a few); a condition number above
    ``MAX_CONDITION`` (its square for D^T D) means components the samples cannot tell apart.
    """
    m = len(freqs)
    n_cols = 1 + (trend is not None) + 2 * m
    gram, rhs = np.zeros((n_cols, n_cols)), np.zeros((x.shape[0], n_cols))
    for start in range(0, x.shape[1], _BLOCK_ROWS):
        rows = slice(start, start + _BLOCK_ROWS)
        a = angles(rows)
        block = np.empty((a.shape[0], n_cols))  # the columns written in place (no stacking copies)
        block[:, 0] = 1.0
        if trend is not None:
            block[:, 1] = trend[rows]
        np.cos(a, out=block[:, n_cols - 2 * m : n_cols - m])
        np.sin(a, out=block[:, n_cols - m :])
        gram += block.T @ block
        for i, signal in enumerate(x):
            rhs[i] += block.T @ signal[rows]
    scale = 1.0 / np.sqrt(np.diag(gram))  # equilibrate, so the condition is that of the columns' shapes
    normal = gram * np.outer(scale, scale)
    eig = np.linalg.eigvalsh(normal)
    if not eig[0] > eig[-1] / MAX_CONDITION**2:
        raise InputError(
            f"harmonics {', '.join(f'{f:g}' for f in freqs)} rad/s cannot be told "
            "apart on these samples (aliases of each other or of the constant)"
        )
    return _NormalEquations(freqs, scale, normal), rhs


def _solve(equations: _NormalEquations, rhs: np.ndarray) -> list[Harmonic]:
    """The fitted components of the normal equations ``equations`` with right-hand side ``rhs``."""
    m = len(equations.freqs)
    coef = equations.scale * np.linalg.solve(equations.normal, rhs * equations.scale)
    a, b = coef[-2 * m : -m], coef[-m:]
    return [
        Harmonic(float(f), float(math.hypot(ak, bk)), float(math.atan2(ak, bk)))
        for f, ak, bk in zip(equations.freqs, a, b)
    ]


def _signals(name: str, values: ArrayLike) -> np.ndarray:
    """Return ``values`` as a finite, C-contiguous float array of one signal (shape (n,)) or of several
    (k, n), n > 0, or raise InputError. (Contiguous: each signal's sums then run as they do alone; BLAS
    sums a strided vector in another order.)"""
    array = np.ascontiguousarray(values, dtype=float)
    if array.ndim == 1:
        return finite_vector(name, array)
    if array.ndim != 2 or array.size == 0:
        raise InputError(
            f"{name} must be a non-empty 1-D array or a 2-D array of signals, got shape {array.shape}"
        )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        i, j = bad[0]
        raise InputError(f"{name}[{i}, {j}] is {array[i, j]}, not a finite number")
    return array


def finite_vector(name: str, values: ArrayLike) -> np.ndarray:
    """``values`` as a non-empty, finite 1-D float array, or an InputError naming ``name``."""
    array = np.asarray(values, dtype=float)
    if array.ndim != 1 or array.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D array, got shape {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] is {array[bad[0]]}, not a finite number")
    return array


def default_harmonics(cfg, omega_rad_s: float, rotor_speed_rad_s: float) -> list[float]:
    """The frequencies the resonators target, 6p|omega|, 12p|omega| and |Omega|; the cogging's
    first four multiples n Nco |omega| (fitted too, so that they do not leak into the others);
    and those of every configured disturbance row (`Config.disturbance_orders`); the
    non-zero ones, sorted, without repeats (for the paper's motor Nco = 6p: 60, 120, 180, 240
    times |omega| and |Omega|)."""
    p, w, W = cfg["motor.pole_pairs"], abs(omega_rad_s), abs(rotor_speed_rad_s)
    theta_orders, rotor_orders = cfg.disturbance_orders()
    freqs = (
        [6 * n * p * w for n in (1, 2)]
        + [n * cfg.n_cogging * w for n in (1, 2, 3, 4)]
        + [k * w for k in theta_orders]
        + [W]
        + [k * W for k in rotor_orders]
    )
    out: list[float] = []
    for f in sorted(f for f in freqs if f > 0):
        if not out or f > out[-1] * (1 + 1e-9):
            out.append(f)
    return out


def summary_harmonics(
    cfg, omega_rad_s: float, rotor_speed_rad_s: float, span_s: float
) -> tuple[list[float], list[float]]:
    """The frequencies `mprc simulate`'s summary and `mprc analyze` fit by default: `default_harmonics`
    at constant speeds, split into those whose period fits in a window of ``span_s`` [s] and
    those left out (longer in period)."""
    candidates = default_harmonics(cfg, omega_rad_s, rotor_speed_rad_s)
    kept = [f for f in candidates if 2 * math.pi / f <= span_s]
    return kept, [f for f in candidates if f not in kept]


def left_out_note(left_out_rad_s: Sequence[float], span_s: float, fit: str, window: str) -> str:
    """The note on the frequencies `summary_harmonics` left out (longer in period than the
    ``span_s`` [s] window): ``fit`` names what they are left out of and ``window`` the window
    (for `mprc simulate`: "the summary", "steady window"); "" when none is."""
    if not left_out_rad_s:
        return ""
    return (
        f"note: {', '.join(f'{f:g}' for f in left_out_rad_s)} rad/s left out of {fit}: longer in period "
        f"than the {span_s:g} s {window}"
    )
