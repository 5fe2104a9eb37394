"""Predicted harmonics under PI and under MPRC+PI, and the convergence time constant of each resonant mode.

The disturbances of the plant (docs/loop-structure.md) at constant speeds are sinusoids in
time: cogging ``T_n sin(n Nco omega t + phi_n)``, the gyro torque
``-J_r A_r Omega^2 sin(Omega t + phi)``, and the flux harmonics, which give back-EMF voltages in
both axes and a torque through the operating current. Each enters the linear periodic loop of
`DiscreteLoop` as an exact per-tick increment of the plant state, and the steady-state
response's coefficient at the disturbance frequency (`PeriodicLoop.fundamental`) is what the
order-tracking fit of `Result.harmonics` measures in a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from mprc.analysis.discrete import DiscreteLoop, frozen_resonators
from mprc.analysis.envelope import CompleteLoop
from mprc.analysis.lifted import INPUTS
from mprc.analysis.loop_cache import g_prime
from mprc.analysis.resonator_loop import ResonatorLoop
from mprc.config import Config
from mprc.controllers.steady_state import steady_state
from mprc.config.schedules import Schedule
from mprc.config.bank import bank

__all__ = [
    "SIGNALS",
    "RIPPLE_SIGNALS",
    "Source",
    "disturbance_sources",
    "HarmonicPrediction",
    "predict_harmonics",
    "mprc_loop",
    "tick_responses",
    "time_constants",
]

#: predicted signals: Result channel name -> output of the periodic loop
#: (``i_q_error_A`` is ``i_q_ref_A - i_q_A``, the q current tracking error; ``u_d_V``, ``u_q_V``
#: the voltage commands before the inverter's limit, ``i_q_ref_A`` the speed loop's output)
SIGNALS = {
    "omega_rad_s": "omega",
    "i_d_A": "i_d",
    "i_q_A": "i_q",
    "i_q_error_A": "e_q",
    "u_d_V": "u_d",
    "u_q_V": "u_q",
    "i_q_ref_A": "iq_ref",
}
#: the signals `predict_harmonics` gives by default (those of ``mprc design``'s harmonics)
RIPPLE_SIGNALS = ("omega_rad_s", "i_d_A", "i_q_A", "i_q_error_A")


@dataclass(frozen=True)
class Source:
    """One sinusoidal disturbance, as phasors ``X`` of ``Im(X exp(j w t))``.

    Attributes
    ----------
    name : str
    frequency_rad_s : float
    torque_Nm : complex
        Disturbance torque T_d (``J domega/dt = ... - T_d``) [N m].
    v_d_V, v_q_V : complex
        Voltages added to the d and q voltage equations (minus the back-EMF harmonics) [V].
    """

    name: str
    frequency_rad_s: float
    torque_Nm: complex = 0j
    v_d_V: complex = 0j
    v_q_V: complex = 0j


def disturbance_sources(cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float) -> list[Source]:
    """The configured disturbances at constant gimbal speed ``omega`` and rotor speed ``Omega``, first order.

    Cogging row n at ``n Nco omega``; a load harmonic of order m at ``m omega``; the rotor-angle
    torques (`Config.rotor_torques`: the gyro torque first) at ``m Omega``; a flux harmonic of
    electrical order k at k p omega (theta_e = p omega t): back-EMF voltages
    ``-e_d = w_e (k psi_dk + psi_qk) sin k theta_e``, ``-e_q = -w_e (k psi_qk + psi_dk) cos k theta_e``
    and the torque ``1.5 p i_q0 (k psi_qk + psi_dk) cos k theta_e`` with the steady-state current
    ``i_q0``. Products of ripples (second order) are left out; runs start
    at theta = 0 and rotor angle 0, which fixes the phases.
    """
    omega, rotor = float(omega_rad_s), float(rotor_speed_rad_s)
    out = []
    if cfg["disturbance.cogging"] and omega != 0:
        for row in cfg["cogging"]:
            n, T, ph = row["n"], row["T_Nm"], row["phase_rad"]
            if T:
                out.append(
                    Source(f"cogging {n}", abs(n * cfg.n_cogging * omega), _sin_phasor(T, ph, n * omega))
                )
    if cfg["disturbance.load"] and omega != 0:
        for row in cfg["load"]:
            m, T, ph = row["order"], row["T_Nm"], row["phase_rad"]
            if T:
                out.append(Source(f"load {m}", abs(m * omega), _sin_phasor(T, ph, m * omega)))
    if cfg["disturbance.gyro"] and rotor != 0:
        for i, row in enumerate(cfg.rotor_torques):
            m, A = row["order"], row["JrAr_kgm2"] * rotor**2 + row["T_Nm"]
            if A:
                name = "gyro" if i == 0 else f"rotor torque {m}"
                out.append(Source(name, abs(m * rotor), _sin_phasor(-A, row["phase_rad"], m * rotor)))
    if cfg["disturbance.flux"] and omega != 0:
        p = cfg["motor.pole_pairs"]
        we, i_q0 = p * omega, steady_state(cfg, omega).i_q_A
        for row in cfg["flux"]:
            k, d, q = row["order"], row["psi_d_Wb"], row["psi_q_Wb"]
            if not (d or q):
                continue
            # sin(k theta_e) -> phasor 1, cos(k theta_e) -> phasor j (for omega > 0)
            v_d = we * (k * d + q)  # -e_d = we (k psi_dk + psi_qk) sin(k theta_e)
            v_q = -1j * we * (k * q + d)  # -e_q = -we (k psi_qk + psi_dk) cos(k theta_e)
            torque_e = 1j * 1.5 * p * i_q0 * (k * q + d)  # motor torque, enters as -T_d
            src = Source(f"flux {k}", abs(k * p * omega), -torque_e, v_d, v_q)
            out.append(src if omega > 0 else _mirror(src))
    return out


def _sin_phasor(amplitude: float, phase: float, w_signed: float) -> complex:
    """Phasor of ``amplitude sin(w t + phase)`` at the positive frequency |w|."""
    z = amplitude * complex(math.cos(phase), math.sin(phase))
    return z if w_signed >= 0 else -np.conj(z)


def _mirror(src: Source) -> Source:
    """A source written for ``w < 0`` at ``|w|``: sin(-x) = -sin x, cos(-x) = cos x."""

    def flip(z):
        return -np.conj(z)

    return Source(src.name, src.frequency_rad_s, flip(src.torque_Nm), flip(src.v_d_V), flip(src.v_q_V))


@dataclass(frozen=True)
class HarmonicPrediction:
    """Predicted steady-state harmonics at one operating point.

    Attributes
    ----------
    omega_rad_s, Omega_rad_s : float
        Operating point.
    rows : list of dict
        One per (signal, frequency): ``signal`` (a Result channel or ``i_q_error_A``),
        ``frequency_rad_s``, ``sources``, ``pi`` and ``mprc`` amplitudes and phases
        (``*_phase_rad``, of ``sin``), ``suppression_dB``.
    mprc_stable : bool
        The MPRC+PI loop is stable (else its amplitudes are NaN).
    """

    omega_rad_s: float
    Omega_rad_s: float
    rows: list[dict] = field(default_factory=list)
    mprc_stable: bool = True

    def amplitude(self, signal: str, frequency_rad_s: float, controller: str = "pi") -> float:
        """Predicted amplitude of ``signal`` at ``frequency_rad_s`` under ``pi`` or ``mprc``."""
        for row in self.rows:
            if row["signal"] == signal and math.isclose(
                row["frequency_rad_s"], frequency_rad_s, rel_tol=1e-9
            ):
                return row[controller]
        raise KeyError(f"no prediction of {signal} at {frequency_rad_s} rad/s")

    def as_dict(self) -> dict:
        return {
            "omega_rad_s": self.omega_rad_s,
            "Omega_rad_s": self.Omega_rad_s,
            "mprc_stable": self.mprc_stable,
            "harmonics": self.rows,
        }


def _increment(loop: DiscreteLoop, w: float, forcing: np.ndarray) -> np.ndarray:
    """Exact per-tick increment of the plant states for ``forcing exp(j w t)`` in ``dx/dt = A x + ...``."""
    A, T = loop.loop.A_c, loop.loop.T_current_s
    n = A.shape[0]
    big = np.zeros((n + 1, n + 1), dtype=complex)
    big[:n, :n], big[:n, n], big[n, n] = A, forcing, 1j * w
    return expm(big * T)[:n, n]


def _forcing(cfg: Config, src_sum: tuple[complex, complex, complex]) -> np.ndarray:
    T, vd, vq = src_sum
    return np.array(
        [vd / cfg["motor.L_d_H"], vq / cfg["motor.L_q_H"], -T / cfg["gimbal.J_kgm2"], 0.0], dtype=complex
    )


def _responses(loop: DiscreteLoop, w: float, forcing: np.ndarray, signals) -> dict[str, np.ndarray]:
    """``Y_j`` (`PeriodicLoop.periodic_responses`) of each of ``signals`` (keys of `SIGNALS`) at ``w``."""
    inputs = np.zeros((loop.loop.M, len(INPUTS)), dtype=complex)
    inputs[:, INPUTS.index("d_i_d") :] = _increment(loop, w, forcing)
    out = loop.loop.periodic_responses(w, inputs, {SIGNALS[s] for s in signals})
    return {s: out[SIGNALS[s]] for s in signals}


def _by_frequency(sources: list[Source]) -> dict[float, list[Source]]:
    """``sources`` grouped by frequency (equal to 1e-9)."""
    groups: dict[float, list[Source]] = {}
    for src in sources:
        key = next(
            (w for w in groups if math.isclose(w, src.frequency_rad_s, rel_tol=1e-9)), src.frequency_rad_s
        )
        groups.setdefault(key, []).append(src)
    return groups


def _sums(groups: dict[float, list[Source]]) -> dict[float, tuple[complex, complex, complex]]:
    """Per frequency, the sum of the sources' torques and voltages."""
    return {
        w: tuple(sum((getattr(s, a) for s in groups[w]), 0j) for a in ("torque_Nm", "v_d_V", "v_q_V"))
        for w in sorted(groups)
    }


def mprc_loop(
    cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float, schedules: dict[str, Schedule] | None = None
) -> DiscreteLoop:
    """The MPRC+PI loop at constant speeds, every resonator frozen, as `predict_harmonics` solves it.

    At rest (Omega = 0) the external-angle resonators run at w0 = 0 (with theta = -pi/2 in both the
    paper's and the automatic schedules: the output stays zero) and their states sit at eigenvalue
    1, so they are left out.
    """
    running = [d.name for d in bank(cfg) if not d.external or rotor_speed_rad_s != 0]
    return DiscreteLoop(cfg, omega_rad_s, rotor_speed_rad_s, running, schedules)


def tick_responses(
    cfg: Config,
    omega_rad_s: float,
    rotor_speed_rad_s: float,
    schedules: dict[str, Schedule] | None = None,
    signals=RIPPLE_SIGNALS,
):
    """The configured disturbances' steady-state response of MPRC+PI at every tick of a speed period.

    First order (`disturbance_sources`, sources at one frequency added).

    Parameters
    ----------
    cfg : Config
    omega_rad_s, rotor_speed_rad_s : float
        Constant gimbal speed and rotor speed [rad/s].
    schedules : dict of str -> Schedule, optional
        Phases of the resonators (default the paper's).
    signals : sequence of str
        Keys of `SIGNALS`.

    Returns
    -------
    dict of float -> dict of str -> ndarray, or None
        Per disturbance frequency [rad/s] and signal, ``Y_j`` of
        `PeriodicLoop.periodic_responses` (shape ``(M,)``, the signal's unit); None when the
        loop is unstable.
    """
    loop = mprc_loop(cfg, omega_rad_s, rotor_speed_rad_s, schedules)
    if not loop.is_stable():
        return None
    sums = _sums(_by_frequency(disturbance_sources(cfg, omega_rad_s, rotor_speed_rad_s)))
    return {w: _responses(loop, w, _forcing(cfg, f), signals) for w, f in sums.items()}


def _flux_factors(cfg: Config, omega_rad_s: float) -> list[tuple[float, complex, complex]]:
    """The flux harmonics' torque factors: ``T_e = 1.5 p (F_d i_d + F_q i_q)`` with, per harmonic k,
    ``F_d = -(k psi_dk + psi_qk) sin k theta_e`` and ``F_q = (k psi_qk + psi_dk) cos k theta_e``,
    as (frequency, phasor of F_d, phasor of F_q)."""
    if not cfg["disturbance.flux"] or omega_rad_s == 0:
        return []
    p, out = cfg["motor.pole_pairs"], []
    for row in cfg["flux"]:
        k, d, q = row["order"], row["psi_d_Wb"], row["psi_q_Wb"]
        fd, fq = -(k * d + q) + 0j, 1j * (k * q + d)
        if omega_rad_s < 0:
            fd, fq = -np.conj(fd), -np.conj(fq)
        if fd or fq:
            out.append((abs(k * p * omega_rad_s), fd, fq))
    return out


def _cogging_factors(cfg: Config, omega_rad_s: float) -> list[tuple[float, complex]]:
    """d T_d / d theta of each cogging harmonic, ``n Nco T_n cos(n Nco theta + phi_n)``, as (frequency, phasor):
    the cogging torque the angle ripple adds."""
    if not cfg["disturbance.cogging"] or omega_rad_s == 0:
        return []
    out = []
    for row in cfg["cogging"]:
        n, T, ph = row["n"], row["T_Nm"], row["phase_rad"]
        z = 1j * n * cfg.n_cogging * T * complex(math.cos(ph), math.sin(ph))  # cos -> j
        out.append((abs(n * cfg.n_cogging * omega_rad_s), z if omega_rad_s > 0 else -np.conj(z)))
    return out


def _product(a: float, A: complex, b: float, B: complex) -> list[tuple[float, complex]]:
    """``Im(A e^{j a t}) Im(B e^{j b t})`` as sin phasors at ``|a - b|`` and ``a + b`` (DC dropped)."""
    out = []
    for w, Z in ((a - b, 0.5 * A * np.conj(B)), (a + b, -0.5 * A * B)):
        if abs(w) > 1e-12 * max(a, b, 1.0):
            out.append((abs(w), 1j * (Z if w > 0 else np.conj(Z))))
    return out


def predict_harmonics(
    cfg: Config,
    omega_rad_s: float,
    rotor_speed_rad_s: float,
    schedules: dict[str, Schedule] | None = None,
    torques: dict[float, complex] | None = None,
    sources: list[Source] | None = None,
    signals=RIPPLE_SIGNALS,
    second_order: bool = True,
) -> HarmonicPrediction:
    """Steady-state harmonic amplitudes of speed and currents under PI and under MPRC+PI.

    Parameters
    ----------
    cfg : Config
        The configuration; its disturbance amplitudes are used unless ``torques`` or
        ``sources`` is given.
    omega_rad_s, rotor_speed_rad_s : float
        Constant gimbal speed and rotor speed [rad/s].
    schedules : dict of str -> Schedule, optional
        Phases of the resonators (default the paper's).
    torques : dict of float -> complex, optional
        Disturbance torques instead of the configured ones: frequency [rad/s] ->
        amplitude of ``T_d`` [N m] (complex: the phasor of ``Im(X exp(j w t))``).
    sources : list of Source, optional
        Disturbances instead of the configured ones (see `disturbance_sources`).
    signals : sequence of str
        Keys of `SIGNALS` (default `RIPPLE_SIGNALS`).
    second_order : bool
        Add the torque of the flux harmonics times the current ripple (``1.5 p F_q i_q``, with
        the 60 omega current the speed loop sets against the cogging this is 3% of the
        cogging torque at 60 omega and most of the 120 omega speed ripple) and the cogging's
        modulation by the angle ripple (``Nco T cos(Nco theta) delta theta``), at the frequencies
        of the sources and at 6, 12, 18 and 24 p omega (which then get rows too), by
        fixed-point iteration (three passes). Only with the configured disturbances.

    Returns
    -------
    HarmonicPrediction
        Amplitudes at each disturbance frequency (sources at one frequency add up).
    """
    configured = sources is None and torques is None
    if sources is None:
        sources = (
            [Source(f"torque {w:g}", float(w), complex(T)) for w, T in torques.items()]
            if torques is not None
            else disturbance_sources(cfg, omega_rad_s, rotor_speed_rad_s)
        )
    unknown = [s for s in signals if s not in SIGNALS]
    if unknown:
        raise ValueError(f"signal {unknown[0]!r} is unknown: expected one of {', '.join(SIGNALS)}")
    groups = _by_frequency(sources)
    factors = _flux_factors(cfg, omega_rad_s) if (second_order and configured) else []
    cogging = _cogging_factors(cfg, omega_rad_s) if (second_order and configured) else []
    p = cfg["motor.pole_pairs"]
    if factors:  # the products also land on 18 p omega and 24 p omega, which feed back on the others
        for k in (6, 12, 18, 24):
            w = abs(k * p * omega_rad_s)
            if not any(math.isclose(w, x, rel_tol=1e-9) for x in groups):
                groups[w] = []
    freqs = sorted(groups)
    first = _sums(groups)

    def solve(loop: DiscreteLoop) -> dict[float, dict[str, complex]]:
        extra = {w: 0j for w in freqs}  # second-order torque T_d at each frequency
        for _ in range(3 if factors else 1):
            out = {}
            for w in freqs:
                T, vd, vq = first[w]
                forcing = _forcing(cfg, (T + extra[w], vd, vq))
                out[w] = {
                    sig: complex(np.mean(y))
                    for sig, y in _responses(
                        loop, w, forcing, set(signals) | {"i_d_A", "i_q_A", "omega_rad_s"}
                    ).items()
                }
            if not (factors or cogging):
                break
            extra = {w: 0j for w in freqs}

            def add(w, Z, extra=extra):
                key = next((x for x in freqs if math.isclose(x, w, rel_tol=1e-9)), None)
                if key is not None:
                    extra[key] += Z

            for wm in freqs:
                for wf, fd, fq in factors:
                    for F, current in ((fd, out[wm]["i_d_A"]), (fq, out[wm]["i_q_A"])):
                        for w, Z in _product(wf, F, wm, current):
                            add(w, -1.5 * p * Z)  # a motor torque enters as -T_d
                angle = out[wm]["omega_rad_s"] / (1j * wm)  # the angle ripple
                for wc, dT in cogging:
                    for w, Z in _product(wc, dT, wm, angle):
                        add(w, Z)
        return out

    pi = DiscreteLoop(cfg, omega_rad_s, rotor_speed_rad_s)
    mp = mprc_loop(cfg, omega_rad_s, rotor_speed_rad_s, schedules)
    stable = mp.is_stable()
    res_pi = solve(pi)
    res_mp = solve(mp) if stable else None
    rows = []
    for w in freqs:
        for signal in signals:
            a = res_pi[w][signal]
            b = res_mp[w][signal] if stable else complex(math.nan, math.nan)
            rows.append(
                {
                    "signal": signal,
                    "frequency_rad_s": w,
                    "sources": [s.name for s in groups[w]] + (["flux x current"] if factors else []),
                    "pi": abs(a),
                    "pi_phase_rad": float(np.angle(a)),
                    "mprc": abs(b),
                    "mprc_phase_rad": float(np.angle(b)),
                    "suppression_dB": 20 * math.log10(abs(b) / abs(a))
                    if abs(a) > 0 and stable and abs(b) > 0
                    else math.nan,
                }
            )
    return HarmonicPrediction(float(omega_rad_s), float(rotor_speed_rad_s), rows, stable)


def time_constants(
    cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float, schedules: dict[str, Schedule] | None = None
) -> dict[str, dict]:
    """Convergence time constant of each resonant mode at an operating point, three ways.

    - ``tau_first_order_s``: from eqs. (22)/(32), the root moves from j w0 by
      ``-(eps/2) e^{j theta} G'(w0)``, so ``tau = 1 / ((eps/2) |G'| cos(arg G' + theta))``
      (discrete G' of the PI loop);
    - ``tau_alone_s``: from the eigenvalue nearest ``exp(j w0 T)`` shifted so, of the loop with
      that resonator alone beside PI (``tau = -T / ln|lambda|``, T the speed period);
    - ``tau_s``: the slowest mode of the complete loop (every resonator) in which this
      resonator's states take part most (participation factors); ``share`` is that part.

    Returns
    -------
    dict of str -> dict
        Per running resonator: ``w0_rad_s``, ``theta_rad``, ``eps`` (the effective gain, see ``FrozenResonator.gain``),
        the three time constants [s] (inf when undamped, negative when unstable) and ``share``.
    """
    omega, rotor = float(omega_rad_s), float(rotor_speed_rad_s)
    T = cfg.T_speed_s
    complete = CompleteLoop(cfg, schedules, omega)
    lam, shares = complete.modes(rotor)
    out = {}
    for d in bank(cfg):
        name = d.name
        res = frozen_resonators(cfg, omega, rotor, [name], schedules)
        if not res or res[0].w0_rad_s <= 0:
            continue
        r = res[0]
        G = g_prime(cfg, d.loop, omega, r.w0_rad_s)
        s = 1j * r.w0_rad_s - 0.5 * r.gain * np.exp(1j * r.theta_rad) * G
        alone = ResonatorLoop(cfg, name, r.w0_rad_s, omega).eigenvalues(r.gain, r.theta_rad)
        z_alone = alone[np.argmin(np.abs(alone - np.exp(s * T)))]
        share = shares.get(name, np.zeros(lam.size))
        mine = np.flatnonzero(share >= 0.3) if np.any(share >= 0.3) else np.array([int(np.argmax(share))])
        k = int(mine[np.argmax(np.abs(lam[mine]))])
        out[name] = {
            "w0_rad_s": r.w0_rad_s,
            "theta_rad": r.theta_rad,
            "eps": r.gain,
            "tau_first_order_s": _tau_s(s),
            "tau_alone_s": _tau_z(z_alone, T),
            "tau_s": _tau_z(lam[k], T),
            "share": float(share[k]),
        }
    return out


def _tau_s(s: complex) -> float:
    return math.inf if s.real == 0 else -1.0 / s.real


def _tau_z(z: complex, T: float) -> float:
    m = abs(z)
    return math.inf if m == 1.0 else -T / math.log(m)
