"""Order tracking: ripple periodic in a rotating angle whose speed varies, by order of that angle.

The angle comes from a column of a log (unwrapped when it is wrapped into one turn) or is integrated
from a speed column. Each order k is fitted as ``A sin(k angle + phase)`` (`fit_angle_harmonics`):
right while the speed varies, where a fit at a fixed frequency smears the same ripple over the
frequencies the speed sweeps. The order spectrum is the amplitude spectrum of the signal resampled
uniformly in the angle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mprc.errors import InputError
from mprc.harmonics import default_harmonics, fit_angle_harmonics

__all__ = [
    "ANGLE_KINDS",
    "REVERSAL_TOLERANCE_RAD",
    "OrderComponent",
    "angle_from_speed",
    "unwrapped_angle",
    "check_monotonic",
    "check_span",
    "configured_orders",
    "mechanical_order",
    "track_orders",
    "order_spectrum",
]

#: what an angle is the angle of: the gimbal's (mechanical), its electrical angle (pole pairs times
#: the mechanical), or another rotating part's, e.g. the high-speed rotor (external)
ANGLE_KINDS = ("mechanical", "electrical", "external")
#: how far the angle of the highest order tracked may step back [rad of that order's angle]
#: before the angle counts as reversing (an encoder's quantization and noise stay below it)
REVERSAL_TOLERANCE_RAD = 0.05  # (quoted in `mprc analyze --help`)


@dataclass(frozen=True)
class OrderComponent:
    """One tracked order: ``amplitude * sin(order * angle + phase_rad)``.

    Attributes
    ----------
    order : float
        Cycles per turn of the angle.
    amplitude : float
        Peak amplitude, in the unit of the signal.
    phase_rad : float
        Phase in [-pi, pi] [rad], referred to angle = 0.
    mean_frequency_rad_s : float
        The order's mean angular frequency over the window [rad/s]: order times the angle's mean rate.
    """

    order: float
    amplitude: float
    phase_rad: float
    mean_frequency_rad_s: float

    def as_dict(self, unit: str = "") -> dict[str, float]:
        """The fields as a JSON-ready dict, the amplitude's key ``amplitude_UNIT`` (``amplitude``
        for a signal of unknown unit)."""
        key = f"amplitude_{unit}" if unit else "amplitude"
        return {
            "order": self.order,
            key: self.amplitude,
            "phase_rad": self.phase_rad,
            "mean_frequency_rad_s": self.mean_frequency_rad_s,
        }


def angle_from_speed(t_s: np.ndarray, speed_rad_s: np.ndarray) -> np.ndarray:
    """The angle [rad] of a speed [rad/s] sampled at ``t_s`` [s], integrated by the trapezoid rule, 0 at
    the first sample."""
    from scipy.integrate import cumulative_trapezoid

    return cumulative_trapezoid(
        np.asarray(speed_rad_s, dtype=float), np.asarray(t_s, dtype=float), initial=0.0
    )


def unwrapped_angle(angle_rad: np.ndarray) -> np.ndarray:
    """An angle column [rad] made continuous: a step of more than pi between two samples (a wrapped
    angle going round from 2 pi to 0, or from pi to -pi) is taken as a whole turn. A continuous
    angle is returned as it is (it moves less than half a turn per sample)."""
    return np.unwrap(np.asarray(angle_rad, dtype=float))


def check_monotonic(t_s: np.ndarray, angle_rad: np.ndarray, tolerance_rad: float, name: str) -> None:
    """InputError when ``angle_rad`` reverses: when it steps back from the furthest it has reached, in
    the direction it first turns, by more than ``tolerance_rad`` [rad]. The message says where (time and
    sample) and by how much. An angle that never moves is refused too."""
    angle = np.asarray(angle_rad, dtype=float)
    moved = np.flatnonzero(np.abs(angle - angle[0]) > tolerance_rad)
    if not moved.size:
        raise InputError(
            f"angle {name} does not turn (it stays within {tolerance_rad:.3g} rad): expected a rotating angle"
        )
    along = angle if angle[moved[0]] > angle[0] else -angle  # the way it first turns
    back = np.maximum.accumulate(along) - along
    over = np.flatnonzero(back > tolerance_rad)
    if over.size:
        i = int(over[0])
        start = int(np.argmax(along[: i + 1]))  # where it turned back
        raise InputError(
            f"angle {name} reverses at t = {t_s[start]:.6g} s (sample {start}): it goes back "
            f"{back[i]:.3g} rad by t = {t_s[i]:.6g} s, more than the {tolerance_rad:.3g} rad tolerance: "
            f"order tracking needs an angle that turns one way (analyze a window where it does, --window T0,T1)"
        )


def check_span(angle_rad: np.ndarray, orders: Sequence[float], name: str) -> None:
    """InputError when ``angle_rad`` travels less than one period of the lowest of ``orders`` (2 pi /
    order [rad]): that order cannot be resolved."""
    travel = float(np.ptp(angle_rad))
    lowest = min(orders)
    if travel < 2 * math.pi / lowest:
        raise InputError(
            f"angle {name} turns {travel:.4g} rad over the window, less than one period of order {lowest:g} "
            f"({2 * math.pi / lowest:.4g} rad): give a longer log or window, or higher --orders"
        )


def configured_orders(cfg, kind: str) -> list[float]:
    """The orders of an angle of ``kind`` (`ANGLE_KINDS`) that ``cfg``'s disturbances and resonators
    have: for the mechanical angle those of `default_harmonics` at a gimbal speed of 1 rad/s (6p, 12p,
    the cogging's first four multiples of Nco and the configured disturbance rows' orders), for the
    electrical angle the same divided by the pole pairs, for an external angle (the rotor's) those at
    a rotor speed of 1 rad/s (1 and the rotor rows' orders)."""
    if kind == "external":
        return default_harmonics(cfg, 0.0, 1.0)
    orders = default_harmonics(cfg, 1.0, 0.0)
    return [k / cfg["motor.pole_pairs"] for k in orders] if kind == "electrical" else orders


def mechanical_order(order: float, kind: str, pole_pairs: int) -> float:
    """An order of an angle of ``kind`` (mechanical or electrical) as an order of the mechanical angle."""
    return order * pole_pairs if kind == "electrical" else order


def track_orders(
    t_s: np.ndarray,
    x: np.ndarray,
    angle_rad: np.ndarray,
    orders: Sequence[float],
    window: Sequence[float] | None = None,
) -> list[OrderComponent]:
    """Amplitude and phase of ``x`` at each of ``orders`` of ``angle_rad``, fitted jointly with a
    constant and a linear trend over ``window`` [s] (`fit_angle_harmonics`), in the order given."""
    fits = fit_angle_harmonics(t_s, x, [k * np.asarray(angle_rad) for k in orders], window)
    return [
        OrderComponent(float(k), h.amplitude, h.phase_rad, h.frequency_rad_s) for k, h in zip(orders, fits)
    ]


def order_spectrum(angle_rad: np.ndarray, x: np.ndarray, lowest_order: float = 1.0):
    """The amplitude spectrum of ``x`` against the order of ``angle_rad``
    (`mprc.analysis.spectrum_peaks.order_spectrum`: resampled uniformly in the angle), over whole turns
    from the first sample, or, when the angle turns less than once, over whole periods of
    ``lowest_order``. A step back within the reversal tolerance is taken out (only the samples where the angle
    goes beyond the furthest it has reached are kept). Returns ``(orders, amplitudes)``.
    """
    from mprc.analysis.spectrum_peaks import order_spectrum as resampled_spectrum

    angle = np.asarray(angle_rad, dtype=float)
    along = angle - angle[0] if angle[-1] >= angle[0] else angle[0] - angle
    period = 2 * math.pi if along[-1] >= 2 * math.pi else 2 * math.pi / lowest_order
    periods = math.floor(along[-1] / period)
    if periods < 1:
        raise InputError(
            f"the angle turns {along[-1]:.4g} rad, less than one period of order {lowest_order:g}: "
            f"no order spectrum"
        )
    furthest_before = np.concatenate(([-math.inf], np.maximum.accumulate(along)[:-1]))
    keep = (along > furthest_before) & (along <= periods * period)
    return resampled_spectrum(along[keep], np.asarray(x, dtype=float)[keep])
