"""The simulated loop of docs/loop-structure.md as an exact linear 20 kHz periodic model and its 1 kHz lift."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from mprc.config import Config
from mprc.controllers.steady_state import steady_state

__all__ = [
    "INPUTS",
    "PLANT_STATES",
    "TEMP_OUTPUTS",
    "FrozenResonator",
    "linear_plant",
    "pi_step",
    "PeriodicLoop",
]

#: plant states of the linear model, in order (theta is only integrated into the speed chain)
PLANT_STATES = ("i_d", "i_q", "omega", "theta")
#: inputs of the periodic model: speed-rate injection into iq_ref [A], current-rate injection
#: into u_q [V], and per-tick increments of the four plant states (a discretized disturbance)
INPUTS = ("r_iq", "v_uq", "d_i_d", "d_i_q", "d_omega", "d_theta")
#: per speed chain: its states (the first one integrates theta) and the state it reads as omega_m
#: (phi, the angle since the last speed sample, is read as phi / Tv; eps = theta - theta_hat)
_CHAINS = {
    "sample": ((), "omega"),
    "position_difference": (("phi",), "phi"),
    "tracking_observer": (("eps", "omega_hat"), "omega_hat"),
}
_TEMPS = ("omega_m", "e_v", "iq_new", "e_d", "e_q", "u_d", "u_q", "ua_d", "ua_q")
#: temporaries of the current task that `PeriodicLoop.fundamental` can give besides the states:
#: the q current error ``iq_ref - i_q`` and the voltage commands (before the inverter's delay
#: and limit) [A, V]
TEMP_OUTPUTS = ("e_q", "u_d", "u_q")


@dataclass(frozen=True)
class FrozenResonator:
    """One phase-shift resonator frozen at its resonant frequency (core/control/include/mprc/resonator.h).

    ``z[n] = e^{j w0 T} z[n-1] + T gain e^{j theta} e[n]``, output ``Re z[n]``, with ``T`` the
    period of its loop.

    Attributes
    ----------
    site : {"speed", "current_q", "current_d"}
        ``speed``: 1 kHz, error ``omega_ref - omega_m`` [rad/s], output added to iq_ref [A].
        ``current_q`` / ``current_d``: 20 kHz, error ``iq_ref - i_q`` / ``-i_d`` [A], output
        added to u_q / u_d [V].
    w0_rad_s : float
        Resonant frequency w0 [rad/s].
    theta_rad : float
        Phase shift theta [rad].
    gain : float
        The effective gain: eps f^2 for the current resonators (the C form weighs input and
        output by the fade f), eps f for the 6p omega speed resonator (only its input fades)
        [A/rad for speed, V/(A s) for current].
    """

    site: str
    w0_rad_s: float
    theta_rad: float
    gain: float

    def __post_init__(self) -> None:
        if self.site not in ("speed", "current_q", "current_d"):
            raise ValueError(
                f"FrozenResonator site = {self.site!r} is invalid: expected speed, current_q or current_d"
            )


def linear_plant(cfg: Config, omega_rad_s: float):
    """The plant linearized at gimbal speed ``omega_rad_s``, ``i_d = 0`` and the PI steady-state ``i_q``.

    States (i_d [A], i_q [A], omega [rad/s], theta [rad]); flux harmonics and cogging are
    left out (they are disturbances), Coulomb friction enters by the slope of its tanh.

    Parameters
    ----------
    cfg : Config
        Motor, gimbal and friction parameters (``disturbance.friction`` off removes friction).
    omega_rad_s : float
        Operating gimbal speed omega0 [rad/s].

    Returns
    -------
    A : ndarray, shape (4, 4)
        State matrix [1/s].
    B : ndarray, shape (4, 2)
        Input matrix of (u_d, u_q) [A/(V s)].
    E : ndarray, shape (4,)
        Input vector of the disturbance torque T_d, which enters as ``-T_d/J`` [rad/(N m s^2)].
    """
    p, L_d, L_q, R = cfg["motor.pole_pairs"], cfg["motor.L_d_H"], cfg["motor.L_q_H"], cfg["motor.R_s_ohm"]
    J, psi, KT = cfg["gimbal.J_kgm2"], cfg.psi_f_Wb, cfg["motor.K_T_Nm_per_A"]
    i_q0 = steady_state(cfg, omega_rad_s).i_q_A
    B_eff = 0.0
    if cfg["disturbance.friction"]:
        w_c = cfg["gimbal.omega_coulomb_rad_s"]
        slope = (1 - math.tanh(omega_rad_s / w_c) ** 2) / w_c
        B_eff = cfg["gimbal.B_Nms_per_rad"] + cfg["gimbal.T_coulomb_Nm"] * slope
    w_e = p * omega_rad_s
    A = np.array(
        [
            [-R / L_d, w_e * L_q / L_d, p * L_q * i_q0 / L_d, 0.0],
            [-w_e * L_d / L_q, -R / L_q, -p * psi / L_q, 0.0],
            [1.5 * p * (L_d - L_q) * i_q0 / J, KT / J, -B_eff / J, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    B = np.array([[1 / L_d, 0.0], [0.0, 1 / L_q], [0.0, 0.0], [0.0, 0.0]])
    E = np.array([0.0, 0.0, -1 / J, 0.0])
    return A, B, E


def pi_step(form: str, x: str, e: str, e_prev: str, kp: float, ki_ts: float):
    """One step of the PI ``C(s) = Kp + Ki/s`` in ``form`` (core/control/include/mprc/pi.h) as linear assignments.

    - ``backward``: x[n] = x[n-1] + Ki Ts e[n];  u[n] = Kp e[n] + x[n]
    - ``forward``:  u[n] = Kp e[n] + x[n-1];  x[n] = x[n-1] + Ki Ts e[n],
      i.e. u[n] = (Kp - Ki Ts) e[n] + x[n]
    - ``tustin``:   x[n] = x[n-1] + Ki Ts (e[n] + e[n-1]) / 2;  u[n] = Kp e[n] + x[n]

    Parameters
    ----------
    form : {"backward", "forward", "tustin"}
    x, e, e_prev : str
        Names of the integrator state, the error and (Tustin only, a state) e[n-1].
    kp, ki_ts : float
        Kp and Ki Ts.

    Returns
    -------
    update : dict
        Simultaneous assignments of x (and e_prev) for `_Program.let`.
    kp_out : float
        The proportional coefficient over the updated state: ``u[n] = kp_out e[n] + x[n]``.
    """
    if form == "tustin":
        return {x: {x: 1.0, e: 0.5 * ki_ts, e_prev: 0.5 * ki_ts}, e_prev: {e: 1.0}}, kp
    if form not in ("backward", "forward"):
        raise ValueError(f"PI form {form!r} is invalid: expected backward, forward or tustin")
    return {x: {x: 1.0, e: ki_ts}}, kp - ki_ts if form == "forward" else kp


def _expm_block(A: np.ndarray, B: np.ndarray, F: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """exp([[A, B], [0, F]] T) as (e^{A T}, its upper right block)."""
    n, m = A.shape[0], F.shape[0]
    big = np.zeros((n + m, n + m), dtype=np.result_type(A, B, F))
    big[:n, :n], big[:n, n:], big[n:, n:] = A, B, F
    out = expm(big * T)
    return out[:n, :n], out[:n, n:]


class _Program:
    """Straight-line linear program: every variable as a row over the values at the start of a tick."""

    def __init__(self, names: list[str]):
        self.at = {name: i for i, name in enumerate(names)}
        self.rows = np.eye(len(names))

    def let(self, assignments: dict[str, dict[str, float]]) -> None:
        """Simultaneous ``target <- sum(coef * source)`` for each ``target: {source: coef}``."""
        new = {
            t: sum(c * self.rows[self.at[s]] for s, c in terms.items()) for t, terms in assignments.items()
        }
        for target, row in new.items():
            self.rows[self.at[target]] = row


class PeriodicLoop:
    """The linear loop of docs/loop-structure.md, tick by tick over one speed period.

    ``X[n+1] = A_j X[n] + B_j w[n]`` with ``j = n mod M``, ``X`` at ``t_n`` before the tick's
    sampling and ``w`` the `INPUTS`. Voltage and current limits, anti-windup and quantization
    are left out; the reference omega_ref is zero (deviation from the operating point).

    Parameters
    ----------
    cfg : Config
        Gains, rates, delays and the speed chain.
    omega_rad_s : float
        Operating gimbal speed [rad/s] (see `linear_plant`).
    resonators : sequence of FrozenResonator
        Resonators in the loop, frozen.
    speed_pi : bool
        False leaves the speed PI out of iq_ref (the speed loop broken at the PI's output).
    """

    def __init__(self, cfg: Config, omega_rad_s: float, resonators=(), speed_pi: bool = True):
        self.M, self.T_current_s, self.T_speed_s = cfg.speed_divider, cfg.T_current_s, cfg.T_speed_s
        self.A_c, B_c, self.E_c = linear_plant(cfg, omega_rad_s)
        self.Phi, self.Gamma = _expm_block(self.A_c, B_c, np.zeros((2, 2)), self.T_current_s)
        self.chain = cfg["sensors.speed_chain"]
        tustin_i, tustin_v = cfg["current.form"] == "tustin", cfg["speed.form"] == "tustin" and speed_pi
        self.states = [
            "i_d",
            "i_q",
            "omega",
            *_CHAINS[self.chain][0],
            "x_d",
            "x_q",
            *(["e_d_prev", "e_q_prev"] if tustin_i else []),
            *[f"u_{ax}_{k}" for k in range(1, cfg["inverter.delay_periods"] + 1) for ax in "dq"],
            "iq_ref",
            *(["iq_pending"] if cfg["sampling.speed_delay_ticks"] else []),
            *(["x_v"] if speed_pi else []),
            *(["e_v_prev"] if tustin_v else []),
            *[f"z{i}{c}" for i in range(len(resonators)) for c in "xy"],
        ]
        self.resonators = tuple(resonators)
        self._cfg, self._speed_pi = cfg, speed_pi
        # a tick depends on its index j only through the speed task (j = 0) and the arrival of a
        # delayed iq_ref (j = delay mod M): the ticks of one kind share one computation
        delay = cfg["sampling.speed_delay_ticks"]
        kinds = [(j == 0, bool(delay) and j == delay % self.M) for j in range(self.M)]
        by_kind = {kind: self._tick(*kind) for kind in dict.fromkeys(kinds)}
        self.A, self.B, rows = zip(*(by_kind[kind] for kind in kinds))
        self._temp_rows = {name: [r[name] for r in rows] for name in TEMP_OUTPUTS}

    def index(self, name: str) -> int:
        """Position of state ``name`` in ``X``."""
        return self.states.index(name)

    def omega_m_row(self) -> np.ndarray:
        """Row C with ``omega_m = C X`` at the speed instant (the measured speed) [rad/s per state unit]."""
        row = np.zeros(len(self.states))
        name = _CHAINS[self.chain][1]
        row[self.index(name)] = 1 / self.T_speed_s if name == "phi" else 1.0
        return row

    def _resonator_step(self, k: int, error: str, T: float) -> dict[str, dict[str, float]]:
        r = self.resonators[k]
        c, s = math.cos(r.w0_rad_s * T), math.sin(r.w0_rad_s * T)
        g = T * r.gain
        x, y = f"z{k}x", f"z{k}y"
        return {
            x: {x: c, y: -s, error: g * math.cos(r.theta_rad)},
            y: {x: s, y: c, error: g * math.sin(r.theta_rad)},
        }

    def _resonators_at(self, site: str) -> list[int]:
        return [k for k, r in enumerate(self.resonators) if r.site == site]

    def _tick(self, speed_task: bool, iq_ref_arrives: bool) -> tuple[np.ndarray, np.ndarray, dict]:
        """``A_j``, ``B_j`` and the rows of `TEMP_OUTPUTS` (``e_q``, ``u_d``, ``u_q``) over (states, inputs)
        of a tick ``j``: ``speed_task`` for ``j = 0``, ``iq_ref_arrives`` for ``j = delay mod M``."""
        cfg, Ti, Tv = self._cfg, self.T_current_s, self.T_speed_s
        prog = _Program(self.states + list(_TEMPS) + list(INPUTS))
        delay = cfg["sampling.speed_delay_ticks"]
        # 1. a delayed iq_ref comes into use
        if iq_ref_arrives:
            prog.let({"iq_ref": {"iq_pending": 1.0}})
        # 2. speed task: e = 0 - omega_m; iq_new = PI + speed resonators + injection
        if speed_task:
            row = self.omega_m_row()
            prog.let({"omega_m": {s: c for s, c in zip(self.states, row) if c}})
            prog.let({"e_v": {"omega_m": -1.0}})
            iq_new = {"r_iq": 1.0}
            if self._speed_pi:  # the speed PI in its form (pi_step)
                update, kp_v = pi_step(
                    cfg["speed.form"],
                    "x_v",
                    "e_v",
                    "e_v_prev",
                    cfg["speed.K_p_As_per_rad"],
                    cfg["speed.K_i_A_per_rad"] * Tv,
                )
                prog.let(update)
                iq_new |= {"x_v": 1.0, "e_v": kp_v}
            for k in self._resonators_at("speed"):
                prog.let(self._resonator_step(k, "e_v", Tv))
                iq_new[f"z{k}x"] = 1.0
            prog.let({"iq_new": iq_new})
            prog.let({"iq_pending" if delay else "iq_ref": {"iq_new": 1.0}})
            if self.chain == "position_difference":
                prog.let({"phi": {}})
        # tracking observer, on theta - theta_hat: th^ += Ti (w^ + 2 b e), w^ += Ti b^2 e
        if self.chain == "tracking_observer":
            b = cfg["sensors.observer_bandwidth_rad_s"]
            prog.let(
                {
                    "eps": {"eps": 1 - 2 * b * Ti, "omega_hat": -Ti},
                    "omega_hat": {"omega_hat": 1.0, "eps": Ti * b * b},
                }
            )
        # 3. current task, PI plus resonators on each axis (id_ref = 0), u_q injection
        kp, ki_ti = cfg["current.K_p_V_per_A"], cfg["current.K_i_V_per_As"] * Ti
        prog.let({"e_d": {"i_d": -1.0}, "e_q": {"iq_ref": 1.0, "i_q": -1.0}})
        error_q = prog.rows[prog.at["e_q"]].copy()
        for ax in "dq":  # the current PIs in their form (pi_step)
            update, kp_i = pi_step(cfg["current.form"], f"x_{ax}", f"e_{ax}", f"e_{ax}_prev", kp, ki_ti)
            prog.let(update)
        u = {"u_d": {"e_d": kp_i, "x_d": 1.0}, "u_q": {"e_q": kp_i, "x_q": 1.0, "v_uq": 1.0}}
        for ax in "dq":
            for k in self._resonators_at(f"current_{ax}"):
                prog.let(self._resonator_step(k, f"e_{ax}", Ti))
                u[f"u_{ax}"][f"z{k}x"] = 1.0
        prog.let(u)
        commands = {ax: prog.rows[prog.at[ax]].copy() for ax in ("u_d", "u_q")}
        # 4. inverter: the command of tick k - delay_periods
        for ax in "dq":
            line = [f"u_{ax}", *(f"u_{ax}_{k}" for k in range(1, cfg["inverter.delay_periods"] + 1))]
            prog.let({f"ua_{ax}": {line[-1]: 1.0}})
            prog.let({dst: {src: 1.0} for src, dst in zip(line, line[1:])})
        # 5. plant over [t_k, t_k+1): exact ZOH; theta's increment feeds the speed chain's angle
        plant = {}
        for i, name in enumerate(PLANT_STATES):
            terms = {s: self.Phi[i, m] for m, s in enumerate(PLANT_STATES[:3])}
            terms |= {"ua_d": self.Gamma[i, 0], "ua_q": self.Gamma[i, 1], f"d_{name}": 1.0}
            if name != "theta":
                plant[name] = terms
            elif _CHAINS[self.chain][0]:
                angle = _CHAINS[self.chain][0][0]
                plant[angle] = terms | {angle: 1.0}
        prog.let(plant)
        S, U = [prog.at[s] for s in self.states], [prog.at[s] for s in INPUTS]
        rows = prog.rows[S]
        assert not rows[:, [prog.at[s] for s in _TEMPS]].any(), "a temporary was read before it was written"
        return rows[:, S], rows[:, U], {"e_q": error_q[S + U], **{k: v[S + U] for k, v in commands.items()}}

    def monodromy(self) -> np.ndarray:
        """``Phi_L = A_{M-1} ... A_0``: the state transition over one speed period (the lifted model)."""
        out = np.eye(len(self.states))
        for A in self.A:
            out = A @ out
        return out

    def lifted_input(self, name: str) -> np.ndarray:
        """Column of the lifted model for an input held at tick 0 only (``r_iq``) [state unit per input unit]."""
        g = self.B[0][:, INPUTS.index(name)]
        for A in self.A[1:]:
            g = A @ g
        return g

    def disturbance_increment(self, w_rad_s: float) -> np.ndarray:
        """Exact increment of the plant states over one tick for ``T_d = exp(j w t)`` from ``t_n``.

        ``int_0^Ti e^{A (Ti - s)} E e^{j w s} ds``; the tick at ``t_n`` gets it times
        ``exp(j w t_n)`` [state unit per N m].
        """
        _, g = _expm_block(
            self.A_c.astype(complex),
            self.E_c[:, None].astype(complex),
            np.array([[1j * w_rad_s]]),
            self.T_current_s,
        )
        return g[:, 0]

    def fundamental(self, w_rad_s: float, inputs: np.ndarray, output: str) -> complex:
        """Fundamental response at ``w`` of the periodic loop, sampled every tick.

        The input at tick ``n = k M + j`` is ``inputs[j] exp(j w n Ti)`` (a vector over
        `INPUTS`); the steady-state output is ``Y_j exp(j w n Ti)`` with ``Y`` periodic in
        ``j`` (`periodic_responses`), and the mean of ``Y`` over the ``M`` phases is the
        coefficient of ``exp(j w t)`` (the images at ``w + 2 pi m / Tv`` average out).
        ``w_rad_s`` and ``inputs`` as `periodic_responses`, ``output`` one of its outputs.

        Returns
        -------
        complex
            Output per unit input, the phase relative to the input [output unit per input unit].
        """
        return complex(np.mean(self.periodic_responses(w_rad_s, inputs, (output,))[output]))

    def periodic_responses(self, w_rad_s: float, inputs: np.ndarray, outputs) -> dict[str, np.ndarray]:
        """``Y_j`` of each output: the steady state at tick ``n = k M + j`` is ``Y_j exp(j w n Ti)``.

        The periodic steady state is solved once for all the outputs. ``max_j |Y_j|`` is the
        output's amplitude with the images at ``w + 2 pi m / Tv`` that the speed task's hold adds
        (the steps of iq_ref, which the current PI's proportional gain turns into voltage steps).

        Parameters
        ----------
        w_rad_s : float
            Frequency [rad/s].
        inputs : ndarray, shape (M, len(INPUTS))
            Complex input amplitude at each tick of the period.
        outputs : sequence of str
            States (e.g. ``omega``, ``i_q``, ``iq_ref``) at ``t_n``, or `TEMP_OUTPUTS`: the q
            current error ``iq_ref - i_q`` (``e_q``) or the voltage commands ``u_d``, ``u_q``
            the current task computes at tick ``n``.

        Returns
        -------
        dict of str -> ndarray of complex, shape (M,)
            Per output, ``Y_j`` per unit input [output unit per input unit].
        """
        mu = np.exp(1j * w_rad_s * self.T_current_s)
        n = len(self.states)
        P, q = np.eye(n, dtype=complex), np.zeros(n, dtype=complex)
        phases = []
        for A, B, u in zip(self.A, self.B, inputs):
            phases.append((P, q))
            P, q = A @ P / mu, (A @ q + B @ u) / mu
        x0 = np.linalg.solve(np.eye(n) - P, q)
        X = [np.concatenate([Pj @ x0 + qj, u]) for (Pj, qj), u in zip(phases, inputs)]
        out = {}
        for output in outputs:
            rows = (
                self._temp_rows[output]
                if output in TEMP_OUTPUTS
                else [np.eye(n + len(INPUTS))[self.index(output)]] * self.M
            )
            out[output] = np.array([row @ x for row, x in zip(rows, X)])
        return out
