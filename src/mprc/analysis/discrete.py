"""Discrete-time loop model with the simulator's structure: G'cv0, G'cq0, torque to speed and eigenvalues."""

from __future__ import annotations

import math
from collections.abc import Sequence

import control as ct
import numpy as np

from mprc.analysis.lifted import INPUTS, FrozenResonator, PeriodicLoop
from mprc.config import Config
from mprc.config.bank import by_name
from mprc.config.schedules import Schedule, paper_schedule

__all__ = ["DiscreteLoop", "FrozenResonator", "frozen_resonators", "lifted_state_space", "speed_pi_c"]


def frozen_resonators(
    cfg: Config,
    omega_rad_s: float,
    rotor_speed_rad_s: float = 0.0,
    names: Sequence[str] | None = None,
    schedules: dict[str, Schedule] | None = None,
) -> list[FrozenResonator]:
    """The resonators ``names`` of the bank as the servo tunes them at constant speeds (core/control/src/servo.c).

    Each at its frequency (`mprc.config.bank.ResonatorDef.frequency_rad_s`), on its sites (the current
    loop's axes, or the speed loop), with the phase of its schedule and its gain into the loop at
    |omega| (`ResonatorDef.effective_gain`: eps f^2 when it fades, eps f when it hands over, eps
    otherwise). Resonators with zero gain (faded out, or held below their band: no input, so their
    phasor is an autonomous, decaying mode that the loop does not feed back) or at or above their
    loop's Nyquist frequency are left out.

    Parameters
    ----------
    cfg : Config
        The bank, gains and sampling rates.
    omega_rad_s : float
        Gimbal speed [rad/s].
    rotor_speed_rad_s : float
        External (high-speed rotor) speed Omega [rad/s].
    names : sequence of str, optional
        Which resonators of the bank run (default: all).
    schedules : dict of str -> Schedule, optional
        Phase schedule per name; default the paper's (34)-(36).

    Returns
    -------
    list of FrozenResonator
    """
    defs = by_name(cfg)
    names = tuple(defs) if names is None else names
    unknown = set(names) - set(defs)
    if unknown:
        raise ValueError(f"resonator {sorted(unknown)[0]!r} is unknown: expected one of {', '.join(defs)}")
    p = cfg["motor.pole_pairs"]
    out = []
    for name in names:
        d = defs[name]
        w0 = d.frequency_rad_s(p, omega_rad_s, rotor_speed_rad_s)
        T = cfg.T_current_s if d.loop == "current" else cfg.T_speed_s
        gain = d.effective_gain(abs(omega_rad_s))
        if gain == 0 or w0 * T >= math.pi:
            continue
        schedule = (schedules or {}).get(name) or paper_schedule(d, p)
        theta = float(schedule.theta(w0))
        out += [FrozenResonator(site, w0, theta, gain) for site in d.sites]
    return out


class DiscreteLoop:
    """The linear loop of docs/loop-structure.md at an operating point, exact at the sampling instants.

    The plant, linearized at gimbal speed omega0 (back-EMF and dq cross-coupling included,
    Coulomb friction by its slope, flux harmonics and cogging left out), is discretized
    exactly with a zero-order hold at the current-loop period Ti; the 20 kHz current PIs,
    the inverter delay, the speed PI at every M-th tick, the speed-command delay and the
    speed chain follow the simulator tick by tick, and one speed period is lifted into an
    exact LTI model at Tv = M Ti. Voltage and current limits, anti-windup and quantization
    are left out. Resonators, if any, are frozen at their frequencies.

    Parameters
    ----------
    cfg : Config
        The configuration (``sensors.speed_chain``, ``sampling.speed_delay_ticks``,
        ``inverter.delay_periods``, gains, motor and gimbal).
    omega_rad_s : float
        Operating gimbal speed omega0 [rad/s].
    rotor_speed_rad_s : float
        High-speed rotor speed Omega0 [rad/s]; it only sets the ``speed_ext_1`` resonator.
    resonators : sequence of str or FrozenResonator
        Resonators in the loop besides PI: names of the bank's resonators (tuned by
        `frozen_resonators` at omega0 and Omega0) or explicit `FrozenResonator` objects. Default
        none: the PI baseline. For the G' of one resonator, pass the others.
    schedules : dict of str -> Schedule, optional
        Phase schedules for named resonators (default the paper's).
    """

    def __init__(
        self,
        cfg: Config,
        omega_rad_s: float,
        rotor_speed_rad_s: float = 0.0,
        resonators: Sequence[str | FrozenResonator] = (),
        schedules: dict[str, Schedule] | None = None,
    ):
        names = [r for r in resonators if isinstance(r, str)]
        self.cfg = cfg
        self.omega_rad_s = float(omega_rad_s)
        self.resonators = tuple(r for r in resonators if isinstance(r, FrozenResonator)) + tuple(
            frozen_resonators(cfg, omega_rad_s, rotor_speed_rad_s, names, schedules)
        )
        self.loop = PeriodicLoop(cfg, omega_rad_s, self.resonators)
        self._monodromy = self.loop.monodromy()

    @property
    def T_speed_s(self) -> float:
        """Speed-loop period Tv, the sampling period of the lifted model [s]."""
        return self.loop.T_speed_s

    # --- the lifted 1 kHz model --------------------------------------------------------------
    def eigenvalues(self) -> np.ndarray:
        """Closed-loop eigenvalues of the lifted model (z-plane, per speed period Tv) [-]."""
        return np.linalg.eigvals(self._monodromy)

    def spectral_radius(self) -> float:
        """Largest eigenvalue magnitude of the lifted model; below 1 when the loop is stable [-]."""
        return float(np.abs(self.eigenvalues()).max())

    def is_stable(self) -> bool:
        """True when every eigenvalue of the lifted model lies inside the unit circle."""
        return self.spectral_radius() < 1.0

    def speed_prime_ss(self) -> ct.StateSpace:
        """Discrete G'cv0 as a state-space model with ``dt = Tv``.

        Input: current added to iq_ref at the speed instants (the speed resonators' output)
        [A]; output: the measured speed omega_m at the speed instants [rad/s].
        """
        return lifted_state_space(self.loop, self._monodromy)

    def speed_prime(self, w_rad_s) -> np.ndarray:
        """Discrete G'cv0(e^{j w Tv}): iq_ref injection [A] -> measured speed omega_m [rad/s].

        Every loop other than the injection closed (PI and the given resonators). The speed
        resonators see ``e = omega_ref - omega_m``, so their loop is ``1 + R(z) G'cv0(z)``
        as in eq. (29), and the emergence condition (33) applies to ``arg G'cv0``.

        Parameters
        ----------
        w_rad_s : float or array_like
            Frequency [rad/s], below the speed-loop Nyquist frequency pi/Tv.

        Returns
        -------
        complex ndarray, the shape of ``w_rad_s``
            [rad/s per A].
        """
        sys = self.speed_prime_ss()
        return _over(w_rad_s, lambda w: complex(sys(np.exp(1j * w * self.T_speed_s))))

    def speed_open_loop_ss(self) -> ct.StateSpace:
        """The speed loop broken at the PI's output, ``Gv(z) P(z)``, with ``dt = Tv``, for margins.

        ``P``: iq_ref [A] -> omega_m [rad/s] with the speed PI out of the loop (all else as
        in the closed loop); ``Gv(z)`` the speed PI in its form ``speed.form``:
        ``Kvp + Kvi Tv z/(z - 1)`` (backward), ``Kvp + Kvi Tv /(z - 1)`` (forward) or
        ``Kvp + (Kvi Tv / 2)(z + 1)/(z - 1)`` (Tustin), i.e. ``Kvp + c Kvi Tv + Kvi Tv /(z - 1)``
        with ``c`` = 1, 0 and 1/2. Negative feedback: the closed loop is ``1 + Gv P = 0``, so
        `control.margin` applies.
        """
        plant = PeriodicLoop(self.cfg, self.omega_rad_s, self.resonators, speed_pi=False)
        Tv, Kvi = self.T_speed_s, self.cfg["speed.K_i_A_per_rad"]
        c = speed_pi_c(self.cfg)
        pi = ct.ss([[1.0]], [[1.0]], [[Kvi * Tv]], [[self.cfg["speed.K_p_As_per_rad"] + c * Kvi * Tv]], Tv)
        return pi * lifted_state_space(plant, plant.monodromy())

    # --- periodic 20 kHz responses -----------------------------------------------------------
    def current_prime(self, w_rad_s, output: str = "error") -> np.ndarray:
        """Discrete G'cq0: voltage added to u_q at every tick [V] -> q current, fundamental.

        All other loops closed, the speed loop too (its reaction through the back-EMF and
        iq_ref), unlike the paper's eq. (19), which leaves the mechanics out. The q current
        resonators see ``e_q = iq_ref - i_q``, so the G' of their loop ``1 + R(z) G' = 0``
        (condition 23) is the transfer to ``-e_q = i_q - iq_ref`` (``output="error"``). It
        equals the transfer to i_q only while iq_ref holds still, as in eq. (19); with the
        speed loop closed iq_ref follows the injection below the speed-loop bandwidth, and
        ``output="i_q"`` (the measured current) is much smaller there and says nothing about
        the resonator's stability. The loop is periodic in Tv, so the response to
        ``exp(j w n Ti)`` holds images at ``w + 2 pi m / Tv``; this is the coefficient at
        ``w`` itself (`PeriodicLoop.fundamental`).

        Parameters
        ----------
        w_rad_s : float or array_like
            Frequency [rad/s], below pi/Ti.
        output : {"error", "i_q"}
            ``error``: ``i_q - iq_ref`` as the current task sees it; ``i_q``: the measured current.

        Returns
        -------
        complex ndarray, the shape of ``w_rad_s``
            [A per V].
        """
        if output not in ("error", "i_q"):
            raise ValueError(f"output = {output!r} is invalid: expected error or i_q")
        inputs = np.zeros((self.loop.M, len(INPUTS)), dtype=complex)
        inputs[:, INPUTS.index("v_uq")] = 1.0
        if output == "i_q":
            return _over(w_rad_s, lambda w: self.loop.fundamental(w, inputs, "i_q"))
        return _over(w_rad_s, lambda w: -self.loop.fundamental(w, inputs, "e_q"))

    def torque_to_speed(self, w_rad_s) -> np.ndarray:
        """True speed (every tick) per disturbance torque ``T_d = sin(w t)`` [N m], fundamental.

        ``J domega/dt = ... - T_d``; the sinusoid is discretized exactly over each tick (no
        hold). The result ``G`` means ``omega = |G| sin(w t + arg G)``: the harmonic that
        ``Result.harmonics("omega_rad_s", [w])`` fits, cogging ``T_1 sin(Nco theta)`` giving
        ``T_1 G`` and the gyro torque ``-JrAr Omega^2 sin(Omega t)`` giving ``-JrAr Omega^2 G``.
        Valid for a stable loop.

        Parameters
        ----------
        w_rad_s : float or array_like
            Frequency [rad/s].

        Returns
        -------
        complex ndarray, the shape of ``w_rad_s``
            [rad/s per N m].
        """

        def one(w):
            inputs = np.zeros((self.loop.M, len(INPUTS)), dtype=complex)
            inputs[:, INPUTS.index("d_i_d") :] = self.loop.disturbance_increment(w)
            return self.loop.fundamental(w, inputs, "omega")

        return _over(w_rad_s, one)


def speed_pi_c(cfg: Config) -> float:
    """c of the speed PI's form: ``Gv(z) = Kvp + c Kvi Tv + Kvi Tv / (z - 1)``, c = 1 (backward
    Euler), 0 (forward) or 1/2 (Tustin): `DiscreteLoop.speed_open_loop_ss`."""
    return {"backward": 1.0, "forward": 0.0, "tustin": 0.5}[cfg["speed.form"]]


def lifted_state_space(loop: PeriodicLoop, monodromy: np.ndarray) -> ct.StateSpace:
    """iq_ref injection at the speed instants -> omega_m, as a StateSpace with dt = Tv."""
    return ct.ss(
        monodromy, loop.lifted_input("r_iq")[:, None], loop.omega_m_row()[None, :], [[0.0]], loop.T_speed_s
    )


def _over(w_rad_s, fn) -> np.ndarray:
    """``fn`` at each frequency, as a complex array of the shape of ``w_rad_s``."""
    w = np.asarray(w_rad_s, dtype=float)
    return np.array([fn(float(x)) for x in w.ravel()], dtype=complex).reshape(w.shape)
