"""Scenarios: the inputs of a run (speed reference, rotor speed, switch-on times, duration)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mprc.errors import InputError

__all__ = ["Profile", "Scenario", "RPM"]

#: rad/s per rpm
RPM = 2.0 * math.pi / 60.0


@dataclass(frozen=True)
class Profile:
    """A signal of time: through ``points`` (t [s], value), plus an optional sinusoid.

    ``hold=True`` holds each point's value until the next point (steps); ``hold=False``
    interpolates linearly (ramps). Before the first point the first value holds, after the
    last point the last. The sinusoid ``sine_amplitude sin(2 pi sine_frequency_Hz t + sine_phase_rad)``
    is added on top.
    """

    points: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    hold: bool = True
    sine_amplitude: float = 0.0
    sine_frequency_Hz: float = 0.0
    sine_phase_rad: float = 0.0

    def __post_init__(self) -> None:
        pts = tuple((float(t), float(v)) for t, v in self.points)
        object.__setattr__(self, "points", pts)
        values = [x for p in pts for x in p] + [self.sine_amplitude, self.sine_frequency_Hz, self.sine_phase_rad]
        if not pts or not all(math.isfinite(x) for x in values):
            raise InputError(f"profile {self} is invalid: expected at least one point and finite numbers")
        times = [t for t, _ in pts]
        if any(b < a for a, b in zip(times, times[1:])):
            raise InputError(f"profile times {times} are invalid: expected non-decreasing times")

    @classmethod
    def constant(cls, value: float) -> "Profile":
        return cls(((0.0, value),))

    @classmethod
    def steps(cls, points) -> "Profile":
        """Value ``v`` from time ``t`` on, for each ``(t, v)``."""
        return cls(tuple(points), hold=True)

    @classmethod
    def ramps(cls, points) -> "Profile":
        """Linear between the ``(t, v)`` points."""
        return cls(tuple(points), hold=False)

    @classmethod
    def sinusoid(cls, amplitude: float, frequency_Hz: float, offset: float = 0.0,
                 phase_rad: float = 0.0) -> "Profile":
        return cls(((0.0, offset),), True, amplitude, frequency_Hz, phase_rad)

    @classmethod
    def parse(cls, spec: str, option: str, scale: float = 1.0) -> "Profile":
        """A profile from text: ``V`` (constant), ``sine:AMP,HZ[,OFFSET]``, ``steps:T=V,T=V,...``
        (V from time T on) or ``ramps:T=V,T=V,...`` (linear between), values times ``scale``."""
        kind, sep, rest = spec.partition(":")
        bad = InputError(f"{option} {spec!r} is invalid: expected a number, sine:AMP,HZ[,OFFSET], "
                         f"steps:T=V,T=V,... or ramps:T=V,T=V,...")
        try:
            if not sep:
                return cls.constant(float(spec) * scale)
            if kind == "sine":
                amp, hz, *offset = (float(v) for v in rest.split(","))
                if len(offset) > 1:
                    raise ValueError
                return cls.sinusoid(amp * scale, hz, (offset[0] if offset else 0.0) * scale)
            if kind in ("steps", "ramps"):
                points = [(float(t), float(v) * scale) for t, v in (item.split("=") for item in rest.split(","))]
                return cls(tuple(points), hold=kind == "steps")
        except ValueError:
            raise bad from None
        raise bad

    @property
    def is_constant(self) -> bool:
        return self.sine_amplitude == 0.0 and len({v for _, v in self.points}) == 1

    def __call__(self, t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        if self.is_constant:  # (the kernel samples the profiles every window: keep this one cheap)
            return np.full(t.shape, self.points[0][1])
        times = np.array([p[0] for p in self.points])
        values = np.array([p[1] for p in self.points])
        if self.hold:
            out = values[np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(values) - 1)]
        else:
            out = np.interp(t, times, values)
        if self.sine_amplitude:
            out = out + self.sine_amplitude * np.sin(2 * np.pi * self.sine_frequency_Hz * t + self.sine_phase_rad)
        return out


@dataclass(frozen=True)
class Scenario:
    """The inputs of one run.

    Attributes
    ----------
    duration_s : float - simulated time [s]
    speed_ref : Profile - gimbal speed reference omega_ref(t) [rad/s], sampled at the speed loop
    rotor_speed : Profile - high-speed rotor speed Omega(t) [rad/s]
    current_mprc_on_s, speed_mprc_on_s : float - when the current and speed resonators switch
        on [s]; ``inf`` (the default) keeps them off, 0 runs them from the start
    record_every : int - keep every n-th current-loop tick in the result
    steady_from_s : float or None - start of the steady-state window for summaries [s]
        (None: the second half of the run)
    """

    duration_s: float = 1.0
    speed_ref: Profile = field(default_factory=lambda: Profile.constant(1.0))
    rotor_speed: Profile = field(default_factory=lambda: Profile.constant(0.0))
    current_mprc_on_s: float = math.inf
    speed_mprc_on_s: float = math.inf
    record_every: int = 1
    steady_from_s: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InputError(f"duration = {self.duration_s!r} s is invalid: expected a positive number")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise InputError(f"record_every = {self.record_every!r} is invalid: expected an integer >= 1")
        for name in ("current_mprc_on_s", "speed_mprc_on_s"):
            value = getattr(self, name)
            if math.isnan(value) or value < 0:
                raise InputError(f"{name} = {value!r} is invalid: expected a time >= 0 s (inf: never)")
        if self.steady_from_s is not None and not (0 <= self.steady_from_s < self.duration_s):
            raise InputError(f"steady_from_s = {self.steady_from_s!r} is invalid: expected a time "
                             f"in [0, {self.duration_s:g}) s")

    @property
    def steady_window_s(self) -> tuple[float, float]:
        start = self.duration_s / 2 if self.steady_from_s is None else self.steady_from_s
        return (start, self.duration_s)
