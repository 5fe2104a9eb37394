"""Scenarios: the inputs of a run (speed reference, rotor speed, switch-on times, duration)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from mprc.controllers.methods import CONTROLLERS, method as registered
from mprc.errors import InputError
from mprc.excitation import Excitation
from mprc.units import RPM

__all__ = ["Profile", "Scenario", "scenario_from_options", "SIMULATE_OPTIONS"]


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
        values = [x for p in pts for x in p] + [
            self.sine_amplitude,
            self.sine_frequency_Hz,
            self.sine_phase_rad,
        ]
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
    def sinusoid(
        cls, amplitude: float, frequency_Hz: float, offset: float = 0.0, phase_rad: float = 0.0
    ) -> "Profile":
        return cls(((0.0, offset),), True, amplitude, frequency_Hz, phase_rad)

    @classmethod
    def parse(cls, spec: str, option: str, scale: float = 1.0) -> "Profile":
        """A profile from text: ``V`` (constant), ``sine:AMP,HZ[,OFFSET]``, ``steps:T=V,T=V,...``
        (V from time T on) or ``ramps:T=V,T=V,...`` (linear between), values times ``scale``."""
        kind, sep, rest = spec.partition(":")
        bad = InputError(
            f"{option} {spec!r} is invalid: expected a number, sine:AMP,HZ[,OFFSET], "
            f"steps:T=V,T=V,... or ramps:T=V,T=V,..."
        )
        try:
            if not sep:
                return cls.constant(float(spec) * scale)
            if kind == "sine":
                amp, hz, *offset = (float(v) for v in rest.split(","))
                if len(offset) > 1:
                    raise ValueError
                return cls.sinusoid(amp * scale, hz, (offset[0] if offset else 0.0) * scale)
            if kind in ("steps", "ramps"):
                points = [
                    (float(t), float(v) * scale) for t, v in (item.split("=") for item in rest.split(","))
                ]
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
            out = out + self.sine_amplitude * np.sin(
                2 * np.pi * self.sine_frequency_Hz * t + self.sine_phase_rad
            )
        return out


@dataclass(frozen=True)
class Scenario:
    """The inputs of one run.

    Attributes
    ----------
    duration_s : float - simulated time [s]
    speed_ref : Profile or float - gimbal speed reference omega_ref(t) [rad/s], sampled at the speed
        loop; a number is a constant profile
    rotor_speed : Profile or float - high-speed rotor speed Omega(t) [rad/s]; a number is a constant
        profile
    current_compensation_on_s, speed_compensation_on_s : float - when the method's compensation of the current
        and the speed loop switches on [s]; ``inf`` (the default) keeps it off, 0 runs it from the start
    record_every : int - keep every n-th current-loop tick in the result
    steady_from_s : float or None - start of the steady-state window for summaries [s]
        (None: the second half of the run)
    method : str - the method of the registry (`mprc.controllers.methods`, one of its ``CONTROLLERS``, or an
        alias) whose compensation switches on at the switch-on times: ``pi`` (none: the PI cascade alone),
        ``mprc`` (the resonator bank, both loops), ``pr`` (the bank without phase shift: the
        classical proportional-resonant controller), ``eso`` (the disturbance observer's compensation of
        iq_ref), ``rc`` (the angle-domain repetitive controller), ``ff`` (the calibrated feedforward table),
        ``ff+mprc`` (the table and the bank); eso, rc and ff run without the bank, in the speed loop. The
        switch-on time of a loop the method does not switch (`Method.loops`) is stored as ``inf``
    excitation : Excitation or None - a signal injected into the loop (`mprc.excitation`), recorded as the
        ``excitation`` channel; it must end within the run
    """

    duration_s: float = 1.0
    speed_ref: Profile = field(default_factory=lambda: Profile.constant(1.0))
    rotor_speed: Profile = field(default_factory=lambda: Profile.constant(0.0))
    current_compensation_on_s: float = math.inf
    speed_compensation_on_s: float = math.inf
    record_every: int = 1
    steady_from_s: float | None = None
    method: str = "mprc"
    excitation: Excitation | None = None

    def __post_init__(self) -> None:
        for name in ("speed_ref", "rotor_speed"):
            value = getattr(self, name)
            if _is_number(value) and math.isfinite(value):
                object.__setattr__(self, name, Profile.constant(float(value)))
            elif not isinstance(value, Profile):
                raise InputError(
                    f"{name} = {value!r} is invalid: expected a finite number [rad/s] or a Profile"
                )
        m = registered(self.method, allowed=CONTROLLERS)
        object.__setattr__(self, "method", m.name)
        if not (_is_number(self.duration_s) and math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InputError(f"duration = {self.duration_s!r} s is invalid: expected a positive number")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise InputError(f"record_every = {self.record_every!r} is invalid: expected an integer >= 1")
        for name in ("current_compensation_on_s", "speed_compensation_on_s"):
            value = getattr(self, name)
            if not _is_number(value) or math.isnan(value) or value < 0:
                raise InputError(f"{name} = {value!r} is invalid: expected a time >= 0 s (inf: never)")
        for loop in ("current", "speed"):
            if loop not in m.loops:
                object.__setattr__(self, f"{loop}_compensation_on_s", math.inf)
        if self.steady_from_s is not None and not (
            _is_number(self.steady_from_s) and 0 <= self.steady_from_s < self.duration_s
        ):
            raise InputError(
                f"steady_from_s = {self.steady_from_s!r} is invalid: expected a time "
                f"in [0, {self.duration_s:g}) s"
            )

        exc = self.excitation
        if exc is not None:
            if not isinstance(exc, Excitation):
                raise InputError(f"excitation = {exc!r} is invalid: expected an Excitation or None")
            if exc.start_s + exc.duration_s > self.duration_s * (1 + 1e-12):
                raise InputError(
                    f"excitation start + duration = {exc.start_s + exc.duration_s:g} s is invalid: expected "
                    f"the excitation to end within the {self.duration_s:g} s run (it would be cut)"
                )

    @property
    def steady_window_s(self) -> tuple[float, float]:
        start = self.duration_s / 2 if self.steady_from_s is None else self.steady_from_s
        return (start, self.duration_s)


def _is_number(value) -> bool:
    """A real number, not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


#: the names `scenario_from_options` gives its arguments in its messages: `mprc simulate`'s options
SIMULATE_OPTIONS = {
    "duration": "--duration",
    "compensation_on": "--on",
    "speed": "--speed",
    "rotor_rpm": "--rotor-rpm",
}
#: the ranges a profile may reach: gimbal speed [rad/s], rotor speed [rpm]
SPEED_RANGE_RAD_S = (-100.0, 100.0)
ROTOR_RANGE_RPM = (0.0, 1e5)


def scenario_from_options(
    duration_s: float,
    speed,
    rotor_rpm,
    controller: str = "pi",
    compensation_on_s: float = 0.0,
    record_every: int = 1,
    steady_from_s: float | None = None,
    names: dict[str, str] = SIMULATE_OPTIONS,
    excitation: Excitation | None = None,
) -> Scenario:
    """The Scenario of `mprc simulate`'s options (and of a sweep's ``[scenario]`` table): the gimbal
    speed [rad/s] and the rotor speed [rpm] as numbers or profile strings (`Profile.parse`), the
    compensation of ``controller`` (one of `mprc.controllers.methods.CONTROLLERS`) switched on at
    ``compensation_on_s`` (``"pi"``: never).
    InputError naming the option (``names``: argument -> option name) on bad input."""
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"{names['duration']} = {duration_s!r} is invalid: expected a finite number > 0")
    on_s = compensation_on_s
    if not (isinstance(on_s, (int, float)) and math.isfinite(on_s) and 0 <= on_s < duration_s):
        raise InputError(
            f"{names['compensation_on']} = {on_s!r} is invalid: expected a time in [0, {duration_s:g}) s, "
            f"within the run"
        )
    profiles = {
        "speed": Profile.parse(str(speed), names["speed"]),
        "rotor_rpm": Profile.parse(str(rotor_rpm), names["rotor_rpm"], RPM),
    }
    grid = np.linspace(0.0, duration_s, 10001)
    for key, (lo, hi), unit, given in (
        ("speed", SPEED_RANGE_RAD_S, 1.0, speed),
        ("rotor_rpm", ROTOR_RANGE_RPM, RPM, rotor_rpm),
    ):
        values = profiles[key](grid) / unit
        if values.min() < lo or values.max() > hi:
            raise InputError(
                f"{names[key]} {given!r} is invalid: it reaches "
                f"{values.min() if values.min() < lo else values.max():g}, expected values in [{lo:g}, {hi:g}]"
            )
    controller = registered(controller, "--controller", CONTROLLERS).name
    return Scenario(
        duration_s=duration_s,
        speed_ref=profiles["speed"],
        rotor_speed=profiles["rotor_rpm"],
        current_compensation_on_s=compensation_on_s,
        speed_compensation_on_s=compensation_on_s,
        record_every=record_every,
        steady_from_s=steady_from_s,
        method=controller,
        excitation=excitation,
    )
