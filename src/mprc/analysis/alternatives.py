"""The alternatives' loops on the discrete model: the ESO-compensated speed loop's margins and the
repetitive controller's per-harmonic stability condition.

Both use the lifted 1 kHz plant of `mprc.analysis.discrete.DiscreteLoop` (the simulator's structure: the
20 kHz current loop, delays and speed chain), so that they say what the simulator will do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from mprc.analysis.discrete import lifted_state_space, speed_pi_c
from mprc.analysis.lifted import PeriodicLoop
from mprc.config import Config
from mprc.controllers.from_config import eso_params, eso_speed_gains, rc_defs
from mprc.reference.eso import Eso, eso_frequencies

__all__ = [
    "EsoLoop",
    "eso_loop",
    "eso_loops_at_case_2",
    "eso_loop_parts",
    "eso_observer",
    "eso_error_matrix",
    "OBSERVER_SLACK",
    "eso_grid",
    "ESO_GRID_POINTS",
    "RcCheck",
    "rc_check",
    "rc_unstable_message",
    "RC_GRID_POINTS",
]


def _plant(cfg: Config, omega_rad_s: float) -> ct.StateSpace:
    """iq_ref at the speed instants [A] -> measured speed [rad/s], the speed PI out of the loop."""
    plant = PeriodicLoop(cfg, omega_rad_s, (), speed_pi=False)
    return lifted_state_space(plant, plant.monodromy())


def _speed_pi_response(cfg: Config, z: np.ndarray) -> np.ndarray:
    """Gv(z) of the speed PI [A per rad/s]."""
    tv, kvi = cfg.T_speed_s, cfg["speed.K_i_A_per_rad"]
    return cfg["speed.K_p_As_per_rad"] + speed_pi_c(cfg) * kvi * tv + kvi * tv / (z - 1.0)


@dataclass(frozen=True)
class EsoLoop:
    """The speed loop with the ESO's compensation, broken at iq_ref, on the lifted discrete model.

    Attributes
    ----------
    bandwidth_rad_s : float - the observer's w_o [rad/s]
    controller_bandwidth_rad_s : float - w_c of the ADRC law (0: the ESO beside the speed PI) [rad/s]
    spectral_radius : float - of the closed loop's eigenvalues; below 1: stable [-]
    phase_margin_deg : float - the smallest over the gain crossovers (NaN: none) [deg]
    crossover_rad_s : float - wcp, the crossover of that margin, where |L| = 1 [rad/s]
    gain_margin_db : float - the smallest over the phase crossovers with |L| < 1 (inf: none) [dB]
    harmonics_rad_s : tuple of float - the frequencies of the observer's active resonant terms [rad/s]
    observer_radius : float - the largest |pole| of the observer's estimation error with its gains [-]
    observer_placed_radius : float - where the gains were to put it: max(beta, beta_h) [-]
    """

    bandwidth_rad_s: float
    controller_bandwidth_rad_s: float
    spectral_radius: float
    phase_margin_deg: float
    crossover_rad_s: float
    gain_margin_db: float
    harmonics_rad_s: tuple[float, ...] = ()
    observer_radius: float = math.nan
    observer_placed_radius: float = math.nan

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def observer_well_placed(self) -> bool:
        """The observer's poles where its gains put them, to `OBSERVER_SLACK` of the way to the unit
        circle. All of them sit at one or two radii, and a pole of multiplicity 2K moves far under
        rounding: resonant terms crowded together or near Nyquist place them badly (noise gain grows,
        and in float the observer overflows)."""
        placed = self.observer_placed_radius
        return not self.observer_radius > placed + OBSERVER_SLACK * (1.0 - placed)


#: how far toward the unit circle the observer's largest pole may have moved from where its gains
#: place it, as a fraction of the way (measured: the bank's two terms over the default envelope move it
#: by at most 4.1e-4 of the way; the four terms of orders 60, 120 omega and Omega, 2 Omega by 0.036 to
#: 0.05 at omega 1-2 rad/s, where the simulator diverges with a spectral radius of 0.988, and 0.2 at 20 rad/s)
OBSERVER_SLACK = 0.01


def eso_error_matrix(o: Eso) -> np.ndarray:
    """(I - L C) A of the observer's model (eso.h) with its present gains, over its active states: the
    estimation error's transition matrix, whose eigenvalues the gains place."""
    ts, act = o.ts, [k for k in range(o.n_harm) if o.active[k]]
    n = 2 + 2 * len(act)
    a = np.eye(n)
    a[0, 1] = ts
    for i, k in enumerate(act):
        j = 2 + 2 * i
        a[0, j] = ts
        c, s = 1.0 + o.cm1[k], o.sn[k]
        a[j : j + 2, j : j + 2] = [[c, -s], [s, c]]
    gain = np.array([o.l1, o.l2] + [g for k in act for g in (o.lx[k], o.ly[k])])
    return (np.eye(n) - np.outer(gain, np.eye(n)[0])) @ a


def eso_observer(cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float = 0.0) -> Eso:
    """The reference observer of ``cfg`` (`mprc.controllers.from_config.eso_params`), tuned to its harmonics'
    frequencies at gimbal speed |omega| and rotor speed |Omega| [rad/s] as the servo tunes it: its gains and
    active set."""
    p = eso_params(cfg)
    o = Eso.of(p, cfg.T_speed_s)
    if p.harmonics:
        o.tune(eso_frequencies(p, float(cfg["motor.pole_pairs"]), abs(omega_rad_s), abs(rotor_speed_rad_s)))
    return o


def _eso_controller(cfg: Config, o: Eso) -> ct.StateSpace:
    """u = Gv(r - y) - f^ / b0 as a state space [r, y] [rad/s] -> u [A], states z1, z2, the active harmonics'
    (x_k, y_k), (w,) u[n-1]: exactly the reference's arithmetic (`mprc.reference.eso.Eso` with the gains
    ``o`` holds, the controller `mprc.controllers.from_config.eso_speed_gains` in the speed PI's form; w,
    the PI's integral, only when K_vi > 0), linear once primed and switched on."""
    ts, b0 = cfg.T_speed_s, o.b0
    kvp, kvi = eso_speed_gains(cfg)
    kp = kvp + speed_pi_c(cfg) * kvi * ts
    act = [k for k in range(o.n_harm) if o.active[k]]
    n = 2 + 2 * len(act) + 2
    iw, iu = n - 2, n - 1
    # p = z1 + Ts (z2 + sum x_k) + Ts b0 up;  every state' = (its prediction) + (its gain) (y - p)
    p_row = np.zeros(n)
    p_row[0], p_row[1], p_row[iu] = 1.0, ts, ts * b0
    for i in range(len(act)):
        p_row[2 + 2 * i] = ts
    A, B = np.zeros((n, n)), np.zeros((n, 2))
    A[0], B[0, 1] = (1 - o.l1) * p_row, o.l1
    A[1], B[1, 1] = -o.l2 * p_row, o.l2
    A[1, 1] += 1.0
    f_row, f_y = A[1].copy(), B[1, 1]
    for i, k in enumerate(act):
        ix, iy = 2 + 2 * i, 3 + 2 * i
        A[ix], A[iy] = -o.lx[k] * p_row, -o.ly[k] * p_row
        A[ix, ix] += 1.0 + o.cm1[k]
        A[ix, iy] -= o.sn[k]
        A[iy, ix] += o.sn[k]
        A[iy, iy] += 1.0 + o.cm1[k]
        B[ix, 1], B[iy, 1] = o.lx[k], o.ly[k]
        f_row, f_y = f_row + A[ix], f_y + B[ix, 1]  # f^' = z2' + sum x_k'
    A[iw, iw], B[iw] = 1.0, [kvi * ts, -kvi * ts]
    # u = kp (r - y) + w - f^' / b0;  up' = u
    u_row = -f_row / b0
    u_row[iw] += 1.0
    d = np.array([kp, -kp - f_y / b0])
    A[iu], B[iu] = u_row, d
    keep = list(range(n)) if kvi > 0.0 else [i for i in range(n) if i != iw]
    return ct.ss(A[np.ix_(keep, keep)], B[keep], u_row[None, keep], d[None, :], ts)


def _margins(loop: np.ndarray, w: np.ndarray) -> tuple[float, float, float]:
    """(phase margin [deg], its crossover [rad/s], gain margin [dB]) of the loop gain L(e^{j w Ts})
    on the grid ``w``: the smallest over every crossing of |L| = 1, and over the crossings of the phase
    through -180 deg with |L| < 1."""
    mag = np.abs(loop)
    cross = np.where(np.diff(np.sign(mag - 1.0)) != 0)[0]
    pm, wcp = math.nan, math.nan
    for i in cross:  # the angle from L to -1 at the crossing: 180 - |arg L| (arg in (-180, 180])
        m = 180.0 - abs(math.degrees(float(np.angle(loop[i]))))
        if math.isnan(pm) or m < pm:
            pm, wcp = m, float(w[i])
    # the phase crosses -180 deg where Im L changes sign with Re L < 0; the margin to a gain increase
    # is at the crossings with |L| < 1
    flips = np.where((np.diff(np.sign(loop.imag)) != 0) & (loop.real[:-1] < 0) & (mag[:-1] < 1.0))[0]
    gm = min((-20 * math.log10(float(mag[i])) for i in flips), default=math.inf)
    return pm, wcp, gm


#: the frequency grid of the ESO loop's margins: 4000 points, log-spaced from 1 rad/s to Nyquist
ESO_GRID_POINTS = 4000


def eso_loop(
    cfg: Config,
    omega_rad_s: float = 1.0,
    bandwidth_rad_s: float | None = None,
    model: Config | None = None,
    rotor_speed_rad_s: float = 0.0,
) -> EsoLoop:
    """Stability and margins of the ESO-compensated speed loop at gimbal speed ``omega_rad_s`` and rotor
    speed ``rotor_speed_rad_s``, with the observer's resonant terms (``eso.harmonics``) at the frequencies
    those speeds give them.

    Parameters
    ----------
    cfg : Config
        The plant (and, without ``model``, the controller: b0 = K_T / J, `eso_speed_gains`).
    omega_rad_s : float
        Operating gimbal speed [rad/s].
    bandwidth_rad_s : float, optional
        w_o [rad/s]; default ``eso.bandwidth_rad_s``.
    model : Config, optional
        The configuration the controller is designed from (a plant mismatch).
    rotor_speed_rad_s : float
        Operating rotor speed Omega [rad/s] (the external-angle harmonics').

    Returns
    -------
    EsoLoop
    """
    ctrl = model or cfg
    w_o = float(bandwidth_rad_s if bandwidth_rad_s is not None else ctrl["eso.bandwidth_rad_s"])
    if bandwidth_rad_s is not None:
        ctrl = ctrl.replace({"eso.bandwidth_rad_s": w_o})
    plant = _plant(cfg, omega_rad_s)
    o = eso_observer(ctrl, omega_rad_s, rotor_speed_rad_s)
    k = _eso_controller(ctrl, o)[:, 1]
    closed = ct.feedback(plant, k, sign=1)  # u = K y: positive feedback of K
    rho = float(np.abs(np.linalg.eigvals(closed.A)).max())
    w = eso_grid(cfg, o)
    z = np.exp(1j * w * cfg.T_speed_s)
    pm, wcp, gm = _margins(-_frequency_response(k, z) * _frequency_response(plant, z), w)  # L = -K_y P
    active = tuple(float(o.w[k]) for k in range(o.n_harm) if o.active[k])
    placed = max(o.beta, o.beta_h) if active else o.beta
    radius = float(np.abs(np.linalg.eigvals(eso_error_matrix(o))).max())
    return EsoLoop(
        w_o, float(ctrl["eso.controller_bandwidth_rad_s"]), rho, pm, wcp, gm, active, radius, placed
    )


def eso_loops_at_case_2(cfg: Config) -> list[EsoLoop]:
    """`eso_loop` at omega 1 rad/s and the case 2 rotor speeds, 6000 and 10000 rpm, where the observer has
    resonant terms (``eso.harmonics``); without them the loop does not depend on the rotor: one loop."""
    from mprc.controllers.from_config import eso_harmonics
    from mprc.units import RPM

    return [
        eso_loop(cfg, 1.0, rotor_speed_rad_s=rpm * RPM)
        for rpm in ((6000, 10000) if eso_harmonics(cfg) else (0,))
    ]


def eso_grid(cfg: Config, o: Eso) -> np.ndarray:
    """The margins' frequency grid [rad/s]: ESO_GRID_POINTS log-spaced from 1 rad/s to Nyquist, and
    ESO_GRID_POINTS / 4 more within +-20 % of each active harmonic (where |L| passes 1 on each side of its
    resonance)."""
    nyq = math.pi / cfg.T_speed_s
    parts = [np.logspace(0.0, math.log10(nyq), ESO_GRID_POINTS)]
    for k in range(o.n_harm):
        if o.active[k]:
            parts.append(np.linspace(0.8 * o.w[k], min(1.2 * o.w[k], nyq), ESO_GRID_POINTS // 4))
    return np.unique(np.concatenate(parts))


def eso_loop_parts(
    cfg: Config,
    omega_rad_s: float,
    w_rad_s: np.ndarray,
    model: Config | None = None,
    rotor_speed_rad_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, K_r, K_y) at each frequency of ``w_rad_s``: the lifted plant iq_ref -> measured speed and
    the ESO controller's two inputs (u = K_r r + K_y y), its harmonics tuned at |omega| and |Omega|. The
    loop gain is L = -K_y P, the reference's closed loop H = P K_r / (1 - P K_y); from a simulated H,
    P = H / (K_r + H K_y)."""
    ctrl = model or cfg
    z = np.exp(1j * np.asarray(w_rad_s, dtype=float) * cfg.T_speed_s)
    k = _eso_controller(ctrl, eso_observer(ctrl, omega_rad_s, rotor_speed_rad_s))
    return (
        _frequency_response(_plant(cfg, omega_rad_s), z),
        _frequency_response(k[:, 0], z),
        _frequency_response(k[:, 1], z),
    )


def _frequency_response(sys: ct.StateSpace, z: np.ndarray) -> np.ndarray:
    """C (z I - A)^-1 B + D of a SISO state space at each z, vectorized."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    m = z[:, None, None] * np.eye(a.shape[0])[None] - a[None]
    x = np.linalg.solve(m, np.broadcast_to(b, (z.size,) + b.shape).astype(complex))
    return (c[None] @ x)[:, 0, 0] + d[0, 0]


def _spectral_radius_2x2(m: np.ndarray) -> np.ndarray:
    """Largest |eigenvalue| of each 2 x 2 complex matrix of ``m`` (shape (n, 2, 2)):
    lambda = tr / 2 +- sqrt(tr^2 / 4 - det)."""
    tr = m[:, 0, 0] + m[:, 1, 1]
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    root = np.sqrt(tr * tr / 4.0 - det)
    return np.maximum(np.abs(tr / 2.0 + root), np.abs(tr / 2.0 - root))


@dataclass(frozen=True)
class RcCheck:
    """The repetitive controllers' sufficient stability condition at one pair of constant speeds.

    At constant speeds each table is a delay of one period of its angle, tau_i = 2 pi / (order_i
    speed_i), plugged into the speed PI's error: table i learns u_i <- Q_i e^{-j w tau_i} (u_i + k_i
    a_i e^{j w m_i Ts} e), with Q_i = q_i (zero phase), a_i(w) = sinc^4(w tau_i / (2 pi N_i)) the
    linear interpolation's read and write, and e = -T (u_1 + u_2), T = Gv P / (1 + Gv P) the
    discrete loop from the RC's output to the speed (the lifted 1 kHz model). With one table the
    loop is stable for any period when (Tomizuka, Tsao and Chew, ASME JDSMC 111, 1989; Longman,
    Int. J. Control 73(10), 2000)

        |Q(e^{j w Ts}) (1 - k_r a(w) e^{j w m Ts} T(e^{j w Ts}))| < 1   for all 0 < w <= pi / Ts.

    With two tables the loop is det(I - D(w) M(w)) = 0, D = diag(e^{-j w tau_1}, e^{-j w tau_2}),
    M_ij = Q_i (delta_ij - k_i a_i e^{j w m_i Ts} T); it is stable when the spectral radius of D M is
    below 1 at every w (scaled by eps in [0, 1] from the stable loop without the tables, no root
    can cross the unit circle). ``factor`` is |M_11| (one table) or rho(D M) (two) over a grid
    of w. The bound for two tables of independent periods (max over D, the structured singular
    value) is far more conservative: it fails at the default gain that the simulator settles.

    Attributes
    ----------
    angles : tuple of str - the tables' angles (mechanical, external)
    orders : tuple of int - periods per turn of each angle
    speeds_rad_s : tuple of float - each angle source's speed (|omega| or |Omega|) [rad/s]
    frequency_rad_s : ndarray - the grid of w, up to the speed loop's Nyquist frequency [rad/s]
    factor : ndarray - the bound at each w; below 1 everywhere: stable [-]
    bins_per_sample : tuple of float - |dphi| N / 2 pi per table; above 1 the update skips bins [-]
    """

    angles: tuple[str, ...]
    orders: tuple[int, ...]
    speeds_rad_s: tuple[float, ...]
    frequency_rad_s: np.ndarray
    factor: np.ndarray
    bins_per_sample: tuple[float, ...]

    @property
    def worst(self) -> tuple[float, float]:
        """(w [rad/s], factor) of the largest factor."""
        if not self.factor.size:
            return (math.nan, 0.0)
        i = int(np.argmax(self.factor))
        return float(self.frequency_rad_s[i]), float(self.factor[i])

    @property
    def stable(self) -> bool:
        return bool(np.all(self.factor < 1.0))


#: points of the frequency grid of `rc_check` (uniform in w up to Nyquist)
RC_GRID_POINTS = 4000
#: relative band of gimbal speeds about the checked one (9 points): with two tables the verdict
#: turns on their delays' relative phase, which the measured speed's ripple moves. Measured
#: (tests/test_alternatives.py): at 6000 rpm the simulator's largest stable rc.gain is 0.6023-0.6031,
#: the condition at exactly 1 rad/s says 0.6042 (+0.2 %, not conservative), over +-1 % 0.6026, over
#: +-2 % 0.6010.
RC_SPEED_BAND = 0.02


def rc_check(cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float = 0.0) -> RcCheck:
    """The plug-in RC condition of every table of `mprc.controllers.from_config.rc_defs` at constant gimbal speed
    ``omega_rad_s`` (and over +-RC_SPEED_BAND of it: the factor is the largest) and rotor speed
    ``rotor_speed_rad_s`` (see `RcCheck`)."""
    defs = rc_defs(cfg)
    ts = cfg.T_speed_s
    w = np.linspace(math.pi / ts / RC_GRID_POINTS, math.pi / ts, RC_GRID_POINTS)
    z = np.exp(1j * w * ts)
    p = _frequency_response(_plant(cfg, omega_rad_s), z)
    gv = _speed_pi_response(cfg, z)
    t = gv * p / (1.0 + gv * p)
    factor = np.zeros_like(w)
    for scale in np.linspace(1.0 - RC_SPEED_BAND, 1.0 + RC_SPEED_BAND, 9) if len(defs) > 1 else (1.0,):
        speeds = tuple(abs(rotor_speed_rad_s if d.angle == "external" else omega_rad_s * scale) for d in defs)
        factor = np.maximum(factor, _rc_factor(defs, speeds, w, ts, t))
    speeds = tuple(abs(rotor_speed_rad_s if d.angle == "external" else omega_rad_s) for d in defs)
    return RcCheck(
        tuple(d.angle for d in defs),
        tuple(d.order for d in defs),
        speeds,
        w,
        factor,
        tuple(d.order * sp * ts * d.n_bins / (2 * math.pi) for d, sp in zip(defs, speeds)),
    )


def rc_unstable_message(cfg: Config, check: RcCheck, omega_rad_s: float, rotor_speed_rad_s: float) -> str:
    """The one line of bad input for a `rc_check` that fails at ``omega_rad_s`` and ``rotor_speed_rad_s``
    (`mprc simulate --controller rc`, `mprc compare`, `mprc design --controller rc`): the gains, the
    tables, the speeds and the worst factor."""
    w, f = check.worst
    n = len(check.angles)
    return (
        f"rc.q = {cfg['rc.q']:g} with rc.gain = {cfg['rc.gain']:g} makes the {' and '.join(check.angles)}-angle "
        f"table{'s' if n > 1 else ''} unstable at omega {omega_rad_s:.4g} rad/s, Omega {rotor_speed_rad_s:.4g} "
        f"rad/s: the plug-in condition is {f:.4f} at {w:.4g} rad/s; expected below 1 at every frequency "
        f"(lower rc.gain or rc.q, or change the lead)"
    )


def _rc_factor(defs, speeds, w: np.ndarray, ts: float, t: np.ndarray) -> np.ndarray:
    """|M_11| (one table) or rho(D M) (two) at each w, for the tables ``defs`` at ``speeds``."""
    rows = []
    for d, speed in zip(defs, speeds):
        # a(w) = sinc^4(h / N), h = w / (order speed) the harmonic of the table's period; at rest: 0
        a = np.sinc(w / (d.order * speed * d.n_bins)) ** 4 if speed > 0 else np.zeros_like(w)
        rows.append(d.q * d.gain * a * np.exp(1j * w * d.lead_samples * ts) * t)
    if len(defs) == 1:
        return np.abs(defs[0].q - rows[0])
    m = np.empty((w.size, 2, 2), dtype=complex)
    for i, (d, speed) in enumerate(zip(defs, speeds)):
        delay = np.exp(-1j * w * 2 * math.pi / (d.order * speed)) if speed > 0 else 1.0
        m[:, i, :] = -(delay * rows[i])[:, None]
        m[:, i, i] += delay * d.q
    return _spectral_radius_2x2(m)
