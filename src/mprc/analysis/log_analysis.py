"""One signal of a log analysed: its ripple at given frequencies or tracked by order of an angle, its
frequency spectrum and order spectrum, their significant peaks and, with a configuration, each peak's
likely cause (`mprc.analysis.attribution`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mprc.analysis.attribution import Cause, attribute_frequency, attribute_order
from mprc.analysis.order_tracking import (
    REVERSAL_TOLERANCE_RAD,
    OrderComponent,
    check_monotonic,
    check_span,
    mechanical_order,
    order_spectrum,
    track_orders,
)
from mprc.analysis.spectrum_peaks import DEFAULT_ZERO_PAD, Peak, amplitude_spectrum, significant_peaks
from mprc.harmonics import fit_harmonics

__all__ = ["AngleTrack", "LabelledPeak", "LogAnalysis", "analyze_signal"]


@dataclass(frozen=True)
class AngleTrack:
    """The angle that orders refer to.

    Attributes
    ----------
    name : str
        The column it comes from.
    kind : str
        One of `mprc.analysis.order_tracking.ANGLE_KINDS`.
    source : str
        ``"angle column"`` (unwrapped) or ``"speed column"`` (integrated).
    angle_rad : numpy.ndarray
        The angle at each sample [rad].
    """

    name: str
    kind: str
    source: str
    angle_rad: np.ndarray

    def as_dict(self) -> dict[str, str]:
        return {"column": self.name, "kind": self.kind, "from": self.source}


@dataclass(frozen=True)
class LabelledPeak:
    """A significant peak of a spectrum and its likely cause (None without a configuration)."""

    peak: Peak
    cause: Cause | None

    def as_dict(self, key: str, unit: str) -> dict:
        """JSON-ready: the position under ``key`` (``"frequency_rad_s"``, ``"order"``), the amplitude
        (``amplitude_UNIT``), the prominence [dB], and the cause's ``kind``, ``label``, ``row`` and
        ``configured`` (None without a configuration)."""
        cause = self.cause
        return {
            key: self.peak.position,
            f"amplitude_{unit}" if unit else "amplitude": self.peak.amplitude,
            "prominence_dB": self.peak.prominence_dB,
            "cause": None
            if cause is None
            else {"kind": cause.kind, "label": cause.label, "row": cause.row, "configured": cause.configured},
        }


@dataclass(frozen=True)
class LogAnalysis:
    """What `analyze_signal` found in one signal of one log.

    Attributes
    ----------
    file, column, unit : str
        The log, the signal's column and its SI unit ("" for none).
    window_s : (float, float)
        The samples analysed [s], from the log's first sample.
    angle : AngleTrack or None
        The angle the components are orders of; None: they are frequencies.
    components : list of OrderComponent or of Harmonic
        The fitted ripple, one per order (or frequency) asked.
    spectrum : (ndarray, ndarray)
        Frequency spectrum: angular frequencies [rad/s] and amplitudes.
    order_spectrum : (ndarray, ndarray) or None
        Orders of the angle and amplitudes; None without an angle.
    peaks, order_peaks : list of LabelledPeak
        The significant peaks of each spectrum, largest first.
    speeds_rad_s : (float or None, float or None)
        The mean gimbal and rotor speeds [rad/s] the frequency peaks were attributed at.
    """

    file: str
    column: str
    unit: str
    window_s: tuple[float, float]
    angle: AngleTrack | None
    components: list
    spectrum: tuple[np.ndarray, np.ndarray]
    order_spectrum: tuple[np.ndarray, np.ndarray] | None
    peaks: list[LabelledPeak]
    order_peaks: list[LabelledPeak]
    speeds_rad_s: tuple[float | None, float | None]

    @property
    def key(self) -> str:
        """What a component's position is: ``"order"`` or ``"frequency_rad_s"``."""
        return "order" if self.angle is not None else "frequency_rad_s"

    def positions(self) -> list[float]:
        return [c.order if isinstance(c, OrderComponent) else c.frequency_rad_s for c in self.components]

    def unexplained(self) -> list[LabelledPeak]:
        """The peaks that no configured row explains (all of them without a configuration)."""
        return [p for p in self.peaks + self.order_peaks if p.cause is None or not p.cause.configured]

    def as_dict(self) -> dict:
        """The JSON object of `mprc analyze`'s new modes (see its --help)."""
        return {
            "file": self.file,
            "column": self.column,
            "unit": self.unit,
            "window_s": list(self.window_s),
            "angle": None if self.angle is None else self.angle.as_dict(),
            "speeds_rad_s": {"gimbal": self.speeds_rad_s[0], "rotor": self.speeds_rad_s[1]},
            "components": [c.as_dict(self.unit) for c in self.components],
            "peaks": [p.as_dict("frequency_rad_s", self.unit) for p in self.peaks],
            "order_peaks": [p.as_dict("order", self.unit) for p in self.order_peaks],
        }


def analyze_signal(
    t_s: np.ndarray,
    x: np.ndarray,
    window: Sequence[float],
    *,
    file: str,
    column: str,
    unit: str,
    freqs_rad_s: Sequence[float] = (),
    angle: AngleTrack | None = None,
    orders: Sequence[float] = (),
    cfg=None,
    speeds_rad_s: tuple[float | None, float | None] = (None, None),
) -> LogAnalysis:
    """Analyse ``x`` over ``window`` [s]: at ``freqs_rad_s`` [rad/s] (`fit_harmonics`), or, with an
    ``angle``, at its ``orders`` (`track_orders`, after the reversal and span checks); both spectra and
    their significant peaks; with ``cfg``, each peak's cause (`attribute_frequency` at the mean
    ``speeds_rad_s`` (gimbal, rotor) [rad/s], `attribute_order` for a mechanical or electrical angle).
    InputError for an angle that reverses or turns less than one period of the lowest order."""
    inside = (t_s >= window[0]) & (t_s <= window[1])
    t_w, x_w = t_s[inside], x[inside]
    span_s = float(np.ptp(t_w)) if t_w.size else 0.0
    order_spec, order_peaks = None, []
    if angle is not None:
        track = angle.angle_rad[inside]
        check_monotonic(t_w, track, REVERSAL_TOLERANCE_RAD / max(orders), angle.name)
        check_span(track, orders, angle.name)
        components: list = track_orders(t_w, x_w, track, orders)
        order_spec = order_spectrum(track, x_w, min(orders))
        turns = float(np.ptp(track)) / (2 * math.pi)
        order_peaks = [
            LabelledPeak(p, _order_cause(p.position, angle, cfg, span_s, turns, speeds_rad_s))
            for p in significant_peaks(*order_spec, min_position=_above_drift(order_spec[0]))
        ]
    else:
        components = fit_harmonics(t_w, x_w, list(freqs_rad_s))
    spectrum = amplitude_spectrum(t_w, x_w)
    omega, rotor = speeds_rad_s
    peaks = [
        LabelledPeak(
            p,
            attribute_frequency(p.position, omega or 0.0, rotor or 0.0, cfg) if cfg is not None else None,
        )
        for p in significant_peaks(*spectrum, min_position=_above_drift(spectrum[0]))
    ]
    return LogAnalysis(
        file, column, unit, (float(window[0]), float(window[1])), angle, components, spectrum, order_spec,
        peaks, order_peaks, speeds_rad_s,
    )  # fmt: skip


def _above_drift(positions: np.ndarray) -> float:
    """The lowest position a peak is looked for at: two FFT lines of the record (`DEFAULT_ZERO_PAD`
    points each) above 0, clear of the drift and of the removed mean."""
    return 2 * DEFAULT_ZERO_PAD * float(positions[1] - positions[0])


def _order_cause(order, angle: AngleTrack, cfg, span_s, turns, speeds_rad_s) -> Cause | None:
    """The cause of a peak at ``order`` of ``angle``: of the mechanical angle (`attribute_order`), or,
    for an external angle, at the frequency it has at the angle's mean rate (``turns`` over ``span_s``)
    as the rotor's (`attribute_frequency`)."""
    if cfg is None:
        return None
    if angle.kind == "external":
        rate = 2 * math.pi * turns / span_s
        return attribute_frequency(order * rate, speeds_rad_s[0] or 0.0, rate, cfg)
    return attribute_order(mechanical_order(order, angle.kind, cfg["motor.pole_pairs"]), cfg)
