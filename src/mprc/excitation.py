"""Excitation signals for measuring a loop's frequency response in a run: what is injected, where, and
how it maps onto the C generator (core/control/include/mprc/excitation.h, which documents each signal).

An `Excitation` is a stepped sine, a logarithmic chirp, a PRBS or a multisine added to the speed
reference (rad/s), to the current reference iq_ref (A) or to the load torque (N m) from ``start_s`` on
for ``duration_s``. ``Excitation.parse`` reads the text form of ``mprc simulate --excite``::

    chirp:at=current_ref,amplitude=0.05,band=10-3000,duration=30
    stepped-sine:at=speed_ref,amplitude=0.5,band=20-2000,duration=20,ppd=5,settle=5,dwell=20
    prbs:at=torque,amplitude=0.01,band=10-3000,duration=10
    multisine:at=current_ref,amplitude=0.1,band=10-3000,duration=10,lines=24

band in rad/s (``LO-HI``), amplitude the peak in the injection's unit (PRBS: +-amplitude, so its RMS
too; multisine: each of its lines amplitude / lines, so the peak is at most amplitude).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass

from mprc.errors import InputError

__all__ = ["Excitation", "KINDS", "INJECTIONS", "KIND_CODES", "INJECTION_CODES"]

#: the kinds, and their codes in the C enum mprc_excitation_kind (0: off)
KINDS = ("stepped-sine", "chirp", "prbs", "multisine")
KIND_CODES = {kind: i + 1 for i, kind in enumerate(KINDS)}
#: where it enters the loop, the unit of its amplitude, and the code of the C enum mprc_injection
INJECTIONS = {"speed_ref": "rad/s", "current_ref": "A", "torque": "N m"}
INJECTION_CODES = {at: i for i, at in enumerate(INJECTIONS)}
#: limits of the C generator (mprc/excitation.h)
LINES_MAX = 32
PRBS_ORDERS = (2, 31)
#: share of a PRBS's power clock frequency that lies below its -3 dB point (sinc^2(0.443) = 1/2)
PRBS_HALF_POWER = 0.443
#: the text form's keys -> field names
_KEYS = {
    "at": "at",
    "amplitude": "amplitude",
    "band": "band_rad_s",
    "duration": "duration_s",
    "start": "start_s",
    "ppd": "points_per_decade",
    "settle": "settle_periods",
    "dwell": "dwell_periods",
    "order": "prbs_order",
    "divider": "prbs_divider",
    "lines": "lines",
}


def _number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


@dataclass(frozen=True)
class Excitation:
    """An excitation of a run.

    Attributes
    ----------
    kind : str - one of ``KINDS``
    at : str - where it is added: ``speed_ref`` [rad/s], ``current_ref`` (iq_ref, after the speed loop) [A]
        or ``torque`` (to the load torque) [N m]
    amplitude : float - peak in that unit (PRBS: +-amplitude; multisine: the peak's bound, each line
        amplitude / lines)
    band_rad_s : (float, float) - band edges [rad/s]: the stepped sine's first step and last one, the chirp's
        start and end, the multisine's first and last line; the PRBS's clock and register length are chosen
        from it (`prbs_clock`) unless ``prbs_divider`` / ``prbs_order`` are given
    duration_s, start_s : float - how long, and from when in the run [s]
    points_per_decade, settle_periods, dwell_periods : int - stepped sine: steps per decade, and periods of
        each step to settle and to measure
    prbs_order, prbs_divider : int - PRBS: register bits (2..31) and samples per clock; 0: from the band
    lines : int - multisine: number of lines (1..32), log-spaced, Schroeder phases
    """

    kind: str
    at: str
    amplitude: float
    band_rad_s: tuple[float, float]
    duration_s: float
    start_s: float = 0.0
    points_per_decade: int = 10
    settle_periods: int = 5
    dwell_periods: int = 20
    prbs_order: int = 0
    prbs_divider: int = 0
    lines: int = 20

    def __post_init__(self) -> None:
        def bad(field: str, value, allowed: str) -> InputError:
            return InputError(f"excitation {field} = {value!r} is invalid: expected {allowed}")

        if self.kind not in KINDS:
            raise bad("kind", self.kind, "one of " + ", ".join(KINDS))
        if self.at not in INJECTIONS:
            raise bad("at", self.at, "one of " + ", ".join(INJECTIONS))
        if not (_number(self.amplitude) and self.amplitude >= 0):
            raise bad("amplitude", self.amplitude, f"a number >= 0 [{INJECTIONS[self.at]}]")
        band = self.band_rad_s
        if not (
            isinstance(band, (tuple, list))
            and len(band) == 2
            and all(_number(b) for b in band)
            and 0 < band[0] <= band[1]
            and (self.kind != "chirp" or band[0] < band[1])
        ):
            raise bad(
                "band", band, "LO-HI [rad/s] with 0 < LO " + ("< HI" if self.kind == "chirp" else "<= HI")
            )
        object.__setattr__(self, "band_rad_s", (float(band[0]), float(band[1])))
        if not (_number(self.duration_s) and self.duration_s > 0):
            raise bad("duration", self.duration_s, "a time > 0 s")
        if not (_number(self.start_s) and self.start_s >= 0):
            raise bad("start", self.start_s, "a time >= 0 s")
        for name, key, lo, hi in (
            ("points_per_decade", "ppd", 1, 1000),
            ("settle_periods", "settle", 0, 10**6),
            ("dwell_periods", "dwell", 1, 10**6),
            ("lines", "lines", 1, LINES_MAX),
        ):
            value = getattr(self, name)
            if not (_int(value) and lo <= value <= hi):
                raise bad(key, value, f"an integer in {lo}..{hi}")
        if not (
            _int(self.prbs_order)
            and (self.prbs_order == 0 or PRBS_ORDERS[0] <= self.prbs_order <= PRBS_ORDERS[1])
        ):
            raise bad(
                "order",
                self.prbs_order,
                f"an integer in {PRBS_ORDERS[0]}..{PRBS_ORDERS[1]} (0: from the band)",
            )
        if not (_int(self.prbs_divider) and self.prbs_divider >= 0):
            raise bad("divider", self.prbs_divider, "an integer >= 1 (0: from the band)")

    @classmethod
    def parse(cls, spec: str, option: str = "--excite") -> "Excitation":
        """An Excitation from ``KIND:key=value,...`` (the module's doc lists the keys); InputError
        naming the field, its value and what is allowed."""
        kind, sep, rest = spec.partition(":")
        if kind not in KINDS or not sep:
            raise InputError(
                f"{option} {spec!r} is invalid: expected KIND:key=value,... with KIND one of {', '.join(KINDS)}"
            )
        fields: dict = {"kind": kind}
        ints = {"points_per_decade", "settle_periods", "dwell_periods", "prbs_order", "prbs_divider", "lines"}
        for item in rest.split(","):
            key, eq, value = item.partition("=")
            if not eq or key not in _KEYS:
                raise InputError(
                    f"{option} field {item!r} is invalid: expected key=value with key one of {', '.join(_KEYS)}"
                )
            name = _KEYS[key]
            try:
                if name == "at":
                    fields[name] = value
                elif name == "band_rad_s":
                    lo, dash, hi = value.partition("-")
                    if not dash:
                        raise ValueError
                    fields[name] = (float(lo), float(hi))
                elif name in ints:
                    fields[name] = int(value)
                else:
                    fields[name] = float(value)
            except ValueError:
                allowed = (
                    "LO-HI [rad/s]"
                    if name == "band_rad_s"
                    else ("an integer" if name in ints else "a number")
                )
                raise InputError(f"{option} {key} = {value!r} is invalid: expected {allowed}") from None
        for key in ("at", "amplitude", "band", "duration"):
            if _KEYS[key] not in fields:
                raise InputError(f"{option} {spec!r} is invalid: expected {key}=... among its fields")
        return cls(**fields)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["band_rad_s"] = list(self.band_rad_s)
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Excitation":
        return cls(**{**d, "band_rad_s": tuple(d["band_rad_s"])})

    @property
    def unit(self) -> str:
        """The unit of the amplitude and of the recorded ``excitation`` channel."""
        return INJECTIONS[self.at]

    def prbs_clock(self, ts_s: float) -> tuple[int, int]:
        """(order, divider) of the PRBS at sample period ``ts_s``: the divider the largest with the
        half-power point, 0.443 of the clock, at or above the band's top; the order the least whose
        period, (2^order - 1) clocks, is at least one period of the band's bottom."""
        divider = self.prbs_divider or max(
            1, int(PRBS_HALF_POWER * 2 * math.pi / (self.band_rad_s[1] * ts_s))
        )
        clocks = 2 * math.pi / (self.band_rad_s[0] * divider * ts_s)
        order = self.prbs_order or min(PRBS_ORDERS[1], max(PRBS_ORDERS[0], math.ceil(math.log2(clocks + 1))))
        return order, divider

    def c_params(self, ts_s: float) -> dict:
        """The fields of the C mprc_excitation_params for a generator called every ``ts_s`` [s]."""
        order, divider = self.prbs_clock(ts_s) if self.kind == "prbs" else (0, 0)
        return {
            "kind": KIND_CODES[self.kind],
            "amplitude": self.amplitude,
            "f_low_rad_s": self.band_rad_s[0],
            "f_high_rad_s": self.band_rad_s[1],
            "duration_s": self.duration_s,
            "ts_s": ts_s,
            "points_per_decade": self.points_per_decade,
            "settle_periods": self.settle_periods,
            "dwell_periods": self.dwell_periods,
            "prbs_order": order,
            "prbs_divider": divider,
            "n_lines": self.lines,
        }

    def lines_rad_s(self, ts_s: float) -> list[float]:
        """The frequencies it excites [rad/s] at sample period ``ts_s``: the stepped sine's steps and the
        multisine's lines as the generator computes them; the band's edges for the chirp and the PRBS's
        band (its period's fundamental to the half-power point of its clock)."""
        from mprc.reference.excitation import lines_rad_s, status

        params = self.c_params(ts_s)
        if self.kind == "prbs":
            order, divider = params["prbs_order"], params["prbs_divider"]
            w_clock = 2 * math.pi / (divider * ts_s)
            return [w_clock / (2**order - 1), PRBS_HALF_POWER * w_clock]
        if self.kind == "chirp":
            return list(self.band_rad_s)
        if status(params):
            return []
        return lines_rad_s(params)
