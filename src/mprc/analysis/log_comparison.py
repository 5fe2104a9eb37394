"""Before and after: the suppression of each order or frequency between two logs (a PI run and an
MPRC run of the same rig), 20 log10(A_after / A_before) [dB]: negative where the ripple went down."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["Suppression", "suppression_dB", "suppressions"]


@dataclass(frozen=True)
class Suppression:
    """One order or frequency in both logs.

    Attributes
    ----------
    position : float
        The order (cycles per turn of the angle) or the angular frequency [rad/s].
    before, after : float
        Its amplitude in each log, in the unit of the signal.
    suppression_dB : float
        ``20 log10(after / before)`` [dB]; NaN where either amplitude is 0.
    """

    position: float
    before: float
    after: float
    suppression_dB: float

    def as_dict(self, key: str, unit: str = "") -> dict[str, float | None]:
        """JSON-ready: the position under ``key`` (``"order"``, ``"frequency_rad_s"``), the amplitudes
        as ``amplitude_before[_UNIT]`` and ``amplitude_after[_UNIT]``, the suppression (None for NaN)."""
        suffix = f"_{unit}" if unit else ""
        return {
            key: self.position,
            f"amplitude_before{suffix}": self.before,
            f"amplitude_after{suffix}": self.after,
            "suppression_dB": None if math.isnan(self.suppression_dB) else self.suppression_dB,
        }


def suppression_dB(before: float, after: float) -> float:
    """``20 log10(after / before)`` [dB]: negative where ``after`` is the smaller; NaN where either is 0."""
    return 20.0 * math.log10(after / before) if after > 0 and before > 0 else math.nan


def suppressions(
    positions: Sequence[float], before: Sequence[float], after: Sequence[float]
) -> list[Suppression]:
    """The `Suppression` at each position, from the amplitudes of the same positions in both logs."""
    if not len(positions) == len(before) == len(after):
        raise ValueError(f"{len(positions)} positions, {len(before)} and {len(after)} amplitudes")
    return [
        Suppression(float(p), float(b), float(a), suppression_dB(b, a))
        for p, b, a in zip(positions, before, after)
    ]
