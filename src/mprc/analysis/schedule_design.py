"""Phase schedules computed from the loop models: arg G' per resonator, automatic and piecewise schedules, gain limits.

Each resonator of the bank sees the baseline loop G' from its injection point to its error (eqs.
19, 29): a current-loop one the current loop (`DiscreteLoop.current_prime`, the q axis), a speed-loop
one the speed loop (`DiscreteLoop.speed_prime`). Its resonant root
leaves +-j w0 into the stable region iff ``-pi/2 < arg G'(w0) + theta < pi/2`` (eqs. 23, 33),
and the small-gain damping is largest at ``theta = -arg G'(w0)``.

Operating points: the gimbal-angle resonators are evaluated at the gimbal speed that puts them
at w0 (``omega = w0 / multiple``, e.g. ``w0 / (6 p)``), the external-angle ones at a nominal gimbal speed
(1 rad/s; its G' changes by less than 0.1 degree between 0.1 and 2 rad/s, since the gimbal speed
only enters through the back-EMF cross-coupling and the friction slope).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from threadpoolctl import threadpool_limits

from mprc.sim.binding import SCHEDULE_MAX
from mprc.analysis.continuous import current_loop, speed_loop
from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.lifted import FrozenResonator, PeriodicLoop
from mprc.config import Config
from mprc.config.bank import ResonatorDef, bank, by_name
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S, Schedule, paper_schedule

__all__ = [
    "GIMBAL_RANGE_RAD_S",
    "ROTOR_RANGE_RAD_S",
    "MODELS",
    "NOMINAL_OMEGA_RAD_S",
    "gain_field",
    "frequency_range",
    "table_frequencies",
    "operating_speed",
    "resonator_gain",
    "resonator_phases",
    "phase_margin_deg",
    "admissible_intervals",
    "ResonatorLoop",
    "speed_resonator_closure",
    "auto_schedules",
    "piecewise_schedules",
    "largest_stable_eps",
    "root_locus_discrete",
]

#: the loop models a design can use
MODELS = ("discrete", "continuous")
#: gimbal speed at which the rotor resonator's G' is evaluated [rad/s]
NOMINAL_OMEGA_RAD_S = 1.0
_CACHE: dict = {}
_CACHE_MAX = 512


def _def(cfg: Config, name: str) -> ResonatorDef:
    defs = by_name(cfg)
    if name not in defs:
        raise ValueError(f"resonator {name!r} is unknown: expected one of {', '.join(defs)}")
    return defs[name]


def gain_field(cfg: Config, name: str) -> str:
    """The configuration field that sets resonator ``name``'s gain: its row's ``resonator[i].gain``, or
    for a row without one ``mprc.eps_i``, ``mprc.eps_v`` or (external angle, speed loop, eq. 24)
    ``mprc.eps_Omega``, relative to eps_v."""
    d = _def(cfg, name)
    i = [e.name for e in bank(cfg)].index(name)
    if cfg["resonator"][i]["gain"] is not None:
        return f"resonator[{i + 1}].gain"
    if d.loop == "current":
        return "mprc.eps_i"
    return "mprc.eps_Omega" if d.external else "mprc.eps_v"


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is invalid: expected one of {', '.join(MODELS)}")


def _cfg_key(cfg: Config) -> tuple:
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in cfg.as_dict().items()))


def _cached(key: tuple, make):
    """``make()`` memoized under ``key`` (the loop models are pure functions of cfg and speeds)."""
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_MAX:
            _CACHE.clear()
        _CACHE[key] = make()
    return _CACHE[key]


def _baseline(cfg: Config, omega_rad_s: float) -> DiscreteLoop:
    """The PI loop at gimbal speed ``omega_rad_s`` (memoized)."""
    return _cached(("baseline", _cfg_key(cfg), float(omega_rad_s)), lambda: DiscreteLoop(cfg, omega_rad_s))


# --- ranges and operating points -------------------------------------------------------------

def frequency_range(cfg: Config, name: str, omega_range_rad_s=GIMBAL_RANGE_RAD_S,
                    rotor_range_rad_s=ROTOR_RANGE_RAD_S) -> tuple[float, float]:
    """Resonant frequencies [rad/s] the resonator ``name`` covers over the operating ranges.

    Its multiple (`mprc.config.bank.ResonatorDef.multiple`) of the gimbal speed range, or of the rotor's.
    """
    d = _def(cfg, name)
    k = d.multiple(cfg["motor.pole_pairs"])
    lo, hi = rotor_range_rad_s if d.external else omega_range_rad_s
    return k * float(lo), k * float(hi)


def table_frequencies(cfg: Config, name: str, points: int = SCHEDULE_MAX, **ranges) -> np.ndarray:
    """Table breakpoints over the resonator's range: geometric for the gimbal resonators, linear for the rotor's."""
    if not 2 <= points <= SCHEDULE_MAX:
        raise ValueError(f"points = {points!r} is invalid: expected an integer in [2, {SCHEDULE_MAX}]")
    lo, hi = frequency_range(cfg, name, **ranges)
    return np.linspace(lo, hi, points) if _def(cfg, name).external or lo <= 0 else np.geomspace(lo, hi, points)


def operating_speed(cfg: Config, name: str, w0_rad_s, nominal_omega_rad_s: float = NOMINAL_OMEGA_RAD_S):
    """Gimbal speed [rad/s] at which resonator ``name`` runs at ``w0_rad_s`` (nominal on the external angle)."""
    d = _def(cfg, name)
    w = np.asarray(w0_rad_s, dtype=float)
    if d.external:
        return np.full(w.shape, float(nominal_omega_rad_s))
    return w / d.multiple(cfg["motor.pole_pairs"])


def resonator_gain(cfg: Config, name: str) -> float:
    """The resonator's gain eps at full fade [A/rad for speed, V/(A s) for current]."""
    return _def(cfg, name).gain


def _gain_to_field(cfg: Config, name: str, gain):
    """A gain eps as the value of the resonator's configuration field (`gain_field`: eps_Omega = gain / eps_v)."""
    if gain_field(cfg, name) != "mprc.eps_Omega":
        return gain
    if cfg["mprc.eps_v"] == 0:
        raise ValueError("mprc.eps_v = 0: the rotor resonator's limit cannot be given as eps_Omega")
    return np.asarray(gain) / cfg["mprc.eps_v"]


# --- arg G' and the emergence margin ---------------------------------------------------------

def resonator_phases(cfg: Config, name: str, freqs_rad_s, model: str = "discrete",
                     nominal_omega_rad_s: float = NOMINAL_OMEGA_RAD_S) -> np.ndarray:
    """arg G'(w0) [rad] that resonator ``name`` sees at each resonant frequency, unwrapped along ``freqs_rad_s``.

    Discrete (default): `DiscreteLoop.current_prime` (to ``i_q - iq_ref``) or `DiscreteLoop.speed_prime`
    (to the measured speed) of the PI loop at the operating speed of `operating_speed`; continuous:
    eq. (19) or eq. (29). At ``w0 = 0`` (the rotor at rest) G' vanishes and the phase is its limit
    from above (taken at 1e-3 of the largest frequency, or 1e-3 rad/s).

    Parameters
    ----------
    cfg : Config
    name : str
        A resonator of the bank.
    freqs_rad_s : array_like
        Increasing resonant frequencies [rad/s], below the resonator loop's Nyquist frequency.
    model : {"discrete", "continuous"}
    nominal_omega_rad_s : float
        Gimbal speed for the external-angle resonators [rad/s].

    Returns
    -------
    ndarray
        Phase [rad], the shape of ``freqs_rad_s``.
    """
    d = _def(cfg, name)
    _check_model(model)
    w = np.atleast_1d(np.asarray(freqs_rad_s, dtype=float))
    if np.any(np.diff(w) <= 0) or np.any(w < 0):
        raise ValueError("freqs_rad_s must be non-negative and strictly increasing")
    floor = 1e-3 * max(float(w.max()), 1.0)
    w_eval = np.maximum(w, floor)
    current = d.loop == "current"
    if model == "continuous":
        G = current_loop(cfg).Gcq0_prime if current else speed_loop(cfg).Gcv0_prime
        response = np.asarray(ct.evalfr(G, 1j * w_eval), dtype=complex)
    elif d.external and not current:
        response = _baseline(cfg, nominal_omega_rad_s).speed_prime(w_eval)
    else:
        omegas = operating_speed(cfg, name, w, nominal_omega_rad_s)
        response = np.array([_g_prime(cfg, name, float(o), float(x)) for o, x in zip(omegas, w_eval)])
    phase = np.unwrap(np.angle(response))
    return phase.reshape(np.shape(freqs_rad_s)) if np.ndim(freqs_rad_s) else float(phase[0])


def _g_prime(cfg: Config, name: str, omega_rad_s: float, w0_rad_s: float) -> complex:
    """Discrete G' of resonator ``name`` at ``w0`` in the PI loop at gimbal speed ``omega`` (memoized)."""
    loop = _baseline(cfg, omega_rad_s)
    if name.startswith("current"):
        return _cached(("gq", _cfg_key(cfg), omega_rad_s, w0_rad_s), lambda: complex(loop.current_prime(w0_rad_s)))
    return _cached(("gv", _cfg_key(cfg), omega_rad_s, w0_rad_s), lambda: complex(loop.speed_prime(w0_rad_s)))


def _wrap(angle_rad):
    return math.pi - np.mod(math.pi - np.asarray(angle_rad, dtype=float), 2 * math.pi)


def phase_margin_deg(phase_rad, theta_rad):
    """Margin of eqs. (23)/(33): 90 - |arg G' + theta| in degrees (wrapped), positive when stable for small eps."""
    return 90.0 - np.degrees(np.abs(_wrap(np.asarray(phase_rad) + np.asarray(theta_rad))))


def admissible_intervals(freqs_rad_s, ok) -> list[tuple[float, float]]:
    """Maximal runs of ``freqs_rad_s`` where ``ok`` holds, as ``[(first, last), ...]`` [rad/s]."""
    w, ok = np.asarray(freqs_rad_s, dtype=float), np.asarray(ok, dtype=bool)
    out, start = [], None
    for i, flag in enumerate(ok):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == len(ok) - 1):
            end = i if flag else i - 1
            out.append((float(w[start]), float(w[end])))
            start = None
    return out


# --- the frozen loop with one resonator, as a family in eps e^{j theta} ------------------------

class ResonatorLoop:
    """The discrete PI loop with resonator ``name`` frozen at ``w0`` (both current axes), for any gain and phase.

    The lifted (per speed period) state matrix is the product of the per-tick matrices, each
    affine in ``(eps cos theta, eps sin theta)``; the speed resonators act only at the speed
    instant, so theirs is the lifted G'cv0 (`DiscreteLoop.speed_prime_ss`) closed by the
    resonator, affine in the same pair. Eigenvalues for many gains or phases then cost one
    batched product and eigendecomposition (no loop rebuilt). Equals `DiscreteLoop` with that
    `FrozenResonator` (``tests/test_design.py``).

    Parameters
    ----------
    cfg : Config
    name : str
        The resonator.
    w0_rad_s : float
        Its resonant frequency [rad/s].
    omega_rad_s : float, optional
        Gimbal speed [rad/s]; default `operating_speed`.
    others : sequence of str, optional
        Speed resonators only: other resonators of the bank (names) in the loop besides PI,
        frozen by `frozen_resonators` at ``omega`` with ``w0`` as the rotor speed (the complete
        loop for an order-1 external resonator with the rest). Default none: the resonator alone.
    schedules : dict of str -> Schedule, optional
        The phases of ``others`` (default the paper's).
    """

    def __init__(self, cfg: Config, name: str, w0_rad_s: float, omega_rad_s: float | None = None,
                 others=(), schedules: dict[str, Schedule] | None = None):
        d = _def(cfg, name)
        if others and d.loop == "current":
            raise ValueError(f"others = {list(others)} is invalid for {name}: only a speed resonator's "
                             "loop takes other resonators")
        self.cfg, self.name, self.w0_rad_s = cfg, name, float(w0_rad_s)
        self.omega_rad_s = float(operating_speed(cfg, name, w0_rad_s) if omega_rad_s is None else omega_rad_s)
        self.T_speed_s = cfg.T_speed_s
        if d.loop == "current":
            res = [FrozenResonator(s, self.w0_rad_s, 0.0, 1.0) for s in d.sites]
            loop_cos = PeriodicLoop(cfg, self.omega_rad_s, res)  # eps e^{j theta} = 1
            loop_sin = PeriodicLoop(cfg, self.omega_rad_s, [FrozenResonator(r.site, r.w0_rad_s, math.pi / 2, 1.0)
                                                            for r in res])  # = j
            with_cos, with_sin = np.array(loop_cos.A), np.array(loop_sin.A)
            # eps sin(theta) only drives the imaginary parts z_y, eps cos(theta) the real parts and
            # everything they feed: A0 is loop_sin's matrix with loop_cos's z_y rows
            imag = [loop_cos.index(f"z{k}y") for k in range(len(res))]
            A0 = with_sin.copy()
            A0[:, imag, :] = with_cos[:, imag, :]
            self._ticks = (A0, with_cos - A0, with_sin - A0)
            self._lifted = None
        else:
            loop = DiscreteLoop(cfg, self.omega_rad_s, self.w0_rad_s, tuple(others), schedules) if others else \
                _baseline(cfg, self.omega_rad_s)
            self._lifted = speed_resonator_closure(loop.speed_prime_ss(), self.w0_rad_s)
            self._ticks = None

    def matrices(self, gain, theta_rad) -> np.ndarray:
        """Lifted state matrices, shape ``broadcast(gain, theta).shape + (n, n)``."""
        g, th = np.broadcast_arrays(np.asarray(gain, dtype=float), np.asarray(theta_rad, dtype=float))
        gc, gs = (g * np.cos(th)).ravel()[:, None, None], (g * np.sin(th)).ravel()[:, None, None]
        if self._lifted is not None:
            base, dc, ds = self._lifted
            out = base + gc * dc + gs * ds
        else:
            A0, Ac, As = self._ticks
            out = None
            for j in range(A0.shape[0]):
                step = A0[j] + gc * Ac[j] + gs * As[j]
                out = step if out is None else step @ out
        return out.reshape(g.shape + out.shape[-2:])

    def eigenvalues(self, gain, theta_rad) -> np.ndarray:
        """Closed-loop eigenvalues (z-plane, per speed period), shape ``broadcast.shape + (n,)``."""
        return np.linalg.eigvals(self.matrices(gain, theta_rad))

    def spectral_radius(self, gain, theta_rad) -> np.ndarray:
        """Largest eigenvalue magnitude for each (gain, theta); below 1 when stable."""
        return np.abs(self.eigenvalues(gain, theta_rad)).max(axis=-1)

    def largest_stable_gain(self, theta_rad: float, gain_ref: float, decades: float = 4.0) -> float:
        """Largest gain below which the loop is stable at phase ``theta`` (the first crossing from 0).

        Scans ``gain_ref * 10**[-decades, decades]`` geometrically (8 per decade), then refines
        the first bracket to about 1e-4 relative. 0.0 if already unstable at the smallest gain (the emergence
        condition fails), ``inf`` if stable at the largest.
        """
        scan = gain_ref * np.logspace(-decades, decades, int(8 * decades) + 1)
        bad = np.flatnonzero(self.spectral_radius(scan, theta_rad) >= 1.0)
        if bad.size == 0:
            return math.inf
        if bad[0] == 0:
            return 0.0
        lo, hi = scan[bad[0] - 1], scan[bad[0]]
        for _ in range(3):
            grid = np.geomspace(lo, hi, 14)
            unstable = np.flatnonzero(self.spectral_radius(grid, theta_rad) >= 1.0)
            lo, hi = grid[unstable[0] - 1], grid[unstable[0]]
        return float(lo)


def speed_resonator_closure(sys: ct.StateSpace, w0_rad_s: float):
    """A speed resonator at ``w0`` closed around the lifted loop ``sys`` (iq_ref injection -> omega_m, dt = Tv).

    State ``(x[k], z[k-1])``: ``z[k] = R z[k-1] - T eps e^{j theta} C x[k]`` (the error is
    ``-omega_m``), ``x[k+1] = A x[k] + B Re z[k]``, with ``R`` the rotation by ``w0 T``. The state
    matrix is ``base + eps cos(theta) d_cos + eps sin(theta) d_sin``.

    Returns
    -------
    (base, d_cos, d_sin) : ndarrays, shape (n + 2, n + 2)
    """
    A, B, C = np.asarray(sys.A), np.asarray(sys.B)[:, 0], np.asarray(sys.C)[0]
    n, T = A.shape[0], float(sys.dt)
    c, s = math.cos(w0_rad_s * T), math.sin(w0_rad_s * T)
    base = np.zeros((n + 2, n + 2))
    base[:n, :n] = A
    base[:n, n:] = np.outer(B, [c, -s])
    base[n:, n:] = [[c, -s], [s, c]]
    d_cos = np.zeros_like(base)
    d_cos[:n, :n] = -T * np.outer(B, C)
    d_cos[n, :n] = -T * C
    d_sin = np.zeros_like(base)
    d_sin[n + 1, :n] = -T * C
    return base, d_cos, d_sin


def _resonator_loop(cfg: Config, name: str, w0_rad_s: float) -> ResonatorLoop:
    return _cached(("family", _cfg_key(cfg), name, float(w0_rad_s)), lambda: ResonatorLoop(cfg, name, w0_rad_s))


# --- continuous single-resonator loop ---------------------------------------------------------

def _continuous_max_real(cfg: Config, name: str, w0_rad_s: float, gain: float, thetas) -> np.ndarray:
    """Largest real part of the roots of (s^2 + w0^2) D + eps (s cos th - w0 sin th) N = 0 (eq. 20/30)."""
    G = current_loop(cfg).Gcq0_prime if _def(cfg, name).loop == "current" else speed_loop(cfg).Gcv0_prime
    num, den = np.asarray(G.num[0][0], dtype=float), np.asarray(G.den[0][0], dtype=float)
    left = np.polymul([1.0, 0.0, w0_rad_s**2], den)
    out = []
    for th in np.atleast_1d(thetas):
        right = gain * np.polymul([math.cos(th), -w0_rad_s * math.sin(th)], num)
        out.append(np.roots(np.polyadd(left, right)).real.max())
    return np.array(out)


# --- schedules ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Table:
    freqs: np.ndarray
    owners: tuple[str, ...]   # the resonator whose loop and gain set each point
    phase: np.ndarray         # arg G' [rad]
    theta: np.ndarray         # chosen theta [rad]
    correction: np.ndarray    # theta - (-phase) [rad]


def _table_points(cfg: Config, group: tuple[str, ...], points: int, ranges: dict) -> tuple[np.ndarray, tuple[str, ...]]:
    """Breakpoints of one table and the resonator that owns each.

    One resonator: `table_frequencies`. A shared table (gimbal-angle and external-angle resonators
    of one loop, `_groups`): a third of the points geometric over the gimbal-angle resonators'
    frequency range (owned by the first of them), the rest linear over the rest of the external
    ones' range (owned by the first external one), and that range's lower end if below.
    """
    if len(group) == 1:
        f = table_frequencies(cfg, group[0], points, **ranges)
        return f, (group[0],) * len(f)
    defs = by_name(cfg)
    gimbal = [n for n in group if not defs[n].external]
    external = [n for n in group if defs[n].external]
    lo_g = min(frequency_range(cfg, n, **ranges)[0] for n in gimbal)
    hi_g = max(frequency_range(cfg, n, **ranges)[1] for n in gimbal)
    lo = min(frequency_range(cfg, n, **ranges)[0] for n in external)
    hi = max(frequency_range(cfg, n, **ranges)[1] for n in external)
    below = [lo] if lo < lo_g else []
    n_g = max(2, points // 3)
    n_rest = points - n_g - len(below)
    above = list(np.linspace(hi_g, hi, n_rest + 1)[1:]) if hi > hi_g and n_rest > 0 else []
    f = np.array(below + list(np.geomspace(lo_g, hi_g, n_g)) + above)
    owners = (external[0],) * len(below) + (gimbal[0],) * n_g + (external[0],) * len(above)
    return f, owners


def _table_phases(cfg: Config, freqs: np.ndarray, owners: tuple[str, ...], model: str) -> np.ndarray:
    """arg G' at each breakpoint, in its owner's loop and operating point, unwrapped along the table."""
    out = np.zeros(len(freqs))
    owners_arr = np.array(owners)
    for name in dict.fromkeys(owners):
        mask = owners_arr == name
        out[mask] = np.atleast_1d(resonator_phases(cfg, name, freqs[mask], model))
    return np.unwrap(out)


def _auto_table(cfg: Config, group: tuple[str, ...], model: str, corrected: bool, max_correction_deg: float,
                min_improvement: float, points: int, ranges: dict) -> _Table:
    freqs, owners = _table_points(cfg, group, points, ranges)
    phase = _table_phases(cfg, freqs, owners, model)
    theta0 = -phase
    correction = np.zeros_like(theta0)
    if corrected and max_correction_deg > 0:
        coarse = np.radians(np.linspace(-max_correction_deg, max_correction_deg, 31))
        step = coarse[1] - coarse[0]
        shared = len(group) > 1
        for i, (w0, th0, name) in enumerate(zip(freqs, theta0, owners)):
            gain = resonator_gain(cfg, name)
            if w0 <= 0 or gain <= 0 or (shared and not by_name(cfg)[name].external):
                continue  # the shared band keeps the small-gain phase (see auto_schedules)
            if model == "discrete":
                loop = _resonator_loop(cfg, name, float(w0))

                def rate(d):  # decay rate of the slowest mode [1/s]
                    return -np.log(loop.spectral_radius(gain, th0 + d)) / loop.T_speed_s
            else:
                def rate(d):
                    return -_continuous_max_real(cfg, name, float(w0), gain, th0 + np.atleast_1d(d))
            r = rate(coarse)
            k = int(np.argmax(r))
            fine = np.clip(coarse[k] + np.linspace(-step, step, 17), coarse[0], coarse[-1])
            rf = rate(fine)
            best, best_rate = float(fine[np.argmax(rf)]), float(rf.max())
            small_gain = float(rate(np.array([0.0]))[0])
            if best_rate > small_gain + min_improvement * abs(small_gain):
                correction[i] = best
    return _Table(freqs, owners, phase, theta0 + correction, correction)


def _groups(cfg: Config, ranges: dict) -> list[tuple[str, ...]]:
    """Resonators that get one schedule together: those of one loop that can meet at one frequency at
    one time inside the envelope, i.e. a gimbal-angle and an external-angle one whose frequency ranges
    overlap (two gimbal-angle ones, or two external ones, of different multiples never meet), joined
    transitively; every other resonator alone. In bank order."""
    defs = bank(cfg)
    parent = list(range(len(defs)))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    spans = [frequency_range(cfg, d.name, **ranges) for d in defs]
    for i, a in enumerate(defs):
        for j, b in enumerate(defs[:i]):
            if a.loop == b.loop and a.external != b.external and spans[i][0] <= spans[j][1] and spans[j][0] <= spans[i][1]:
                parent[root(i)] = root(j)
    groups: dict[int, list[str]] = {}
    for i, d in enumerate(defs):
        groups.setdefault(root(i), []).append(d.name)
    return [tuple(g) for g in groups.values()]


def auto_schedules(cfg: Config, model: str = "discrete", corrected: bool = True, *,
                   max_correction_deg: float = 25.0, min_improvement: float = 0.02,
                   points: int = SCHEDULE_MAX, omega_range_rad_s=GIMBAL_RANGE_RAD_S,
                   rotor_range_rad_s=ROTOR_RANGE_RAD_S) -> dict[str, Schedule]:
    """Phase schedules theta(w0) = -arg G'(w0) as interpolated lookup tables, one per resonator.

    The small-gain choice ``-arg G'`` damps each resonant mode most for small eps (eqs. 22, 32).
    With ``corrected``, at each table point the phase within ``max_correction_deg`` of it that
    gives the frozen loop with that resonator at the configured eps the fastest slowest mode
    (smallest spectral radius; in the continuous model, the largest decay rate of the roots of
    eq. 20/30) replaces it where it decays at least ``min_improvement`` faster. The bound keeps
    the schedule at least ``90 - max_correction_deg`` degrees inside the +-90 degree condition at
    the table points (65 by default, and above 60 between them), so it stays stable when the
    gain shrinks (the low-speed fade) and is robust to phase errors of the model.

    The two speed resonators get one table, the speed loop's: their ranges overlap (6p omega
    up to 120 rad/s, Omega from 0), and two resonators on one loop near one frequency with
    different phases are unstable on one side of the coincidence (each one's G' is then
    dominated by the other's resonance). Over the 6p omega range its points are speed_mech_60's
    (geometric) and keep the small-gain phase: a correction there, however good for one
    resonator alone, misaligns the two when Omega passes 6p omega (with the corrected preset,
    speed_mech_60's best correction, -30 degrees, leaves the complete loop unstable at omega = 2
    rad/s for Omega = 125-175 rad/s). Above it the points are the rotor resonator's (linear,
    corrected with eps_v eps_Omega). G'cv0 depends on the gimbal speed by less than 0.002
    degree, so both resonators see the same phase.

    Parameters
    ----------
    cfg : Config
        Loop, gains and speed chain.
    model : {"discrete", "continuous"}
        Loop model for arg G' (discrete: the simulator's structure).
    corrected : bool
        Apply the large-gain correction.
    max_correction_deg : float
        Largest departure from -arg G' [deg].
    min_improvement : float
        Relative gain in decay rate that a correction must bring.
    points : int
        Table points per table, at most ``SCHEDULE_MAX`` (48, the C limit).
    omega_range_rad_s, rotor_range_rad_s : (float, float)
        Operating ranges of the gimbal and of the rotor [rad/s].

    Returns
    -------
    dict of str -> Schedule
        Every resonator of the bank, by name; interpolated, clamped
        outside the tables.
    """
    _check_model(model)
    if not (isinstance(points, (int, np.integer)) and 6 <= points <= SCHEDULE_MAX):
        raise ValueError(f"points = {points!r} is invalid: expected an integer in [6, {SCHEDULE_MAX}]")
    ranges = {"omega_range_rad_s": omega_range_rad_s, "rotor_range_rad_s": rotor_range_rad_s}
    out = {}
    with one_blas_thread():  # the same schedules whatever the machine's load (see one_blas_thread)
        groups = [(g, _auto_table(cfg, g, model, corrected, max_correction_deg, min_improvement, points, ranges))
                  for g in _groups(cfg, ranges)]
    for group, table in groups:
        schedule = Schedule(tuple(table.freqs), tuple(table.theta), interpolate=True)
        out |= {name: schedule for name in group}
    return {d.name: out[d.name] for d in bank(cfg)}


def one_blas_thread():
    """BLAS on one thread: the loop matrices are 4x4 to 30x30, so OpenBLAS's threads only cost time (on
    a loaded 2-core machine they double it), and their reductions in another order change the last
    bits of an eigenvalue, which can move a correction's argmax to the next grid point (the schedules
    of a design would then depend on the machine's load)."""
    return threadpool_limits(limits=1, user_api="blas")


def _min_spread_partition(phase: np.ndarray, segments: int) -> list[tuple[int, int]]:
    """Split ``phase`` into at most ``segments`` runs minimizing the largest (max - min) of a run."""
    def greedy(limit):
        runs, start, lo, hi = [], 0, phase[0], phase[0]
        for i in range(1, len(phase)):
            lo2, hi2 = min(lo, phase[i]), max(hi, phase[i])
            if hi2 - lo2 > limit:
                runs.append((start, i - 1))
                start, lo, hi = i, phase[i], phase[i]
            else:
                lo, hi = lo2, hi2
        return runs + [(start, len(phase) - 1)]

    lo, hi = 0.0, float(np.ptp(phase))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if len(greedy(mid)) <= segments else (mid, hi)
    return greedy(hi)


def piecewise_schedules(cfg: Config, segments: int, model: str = "discrete", *, levels=None,
                        omega_range_rad_s=GIMBAL_RANGE_RAD_S, rotor_range_rad_s=ROTOR_RANGE_RAD_S,
                        dense: int = 400) -> dict[str, Schedule]:
    """The best piecewise-constant schedules with ``segments`` pieces (the paper's style).

    Minimax: the breakpoints minimize the largest ``|arg G' + theta|`` over the range. A piece
    over which arg G' spans ``D`` is best served by ``theta = -(max + min) / 2``, with margin
    ``90 - D/2`` degrees; the partition minimizing the largest span is found by bisection on
    the span with a greedy split (optimal for this bottleneck problem). With ``levels`` (e.g.
    the paper's ``(-pi/2, 0, pi/2)``) theta is instead restricted to those values, the nearest
    to ``-arg G'`` at each frequency, and ``segments`` is ignored: the breakpoints are where
    the best level changes (for the paper's levels, where arg G' crosses +-45 degrees).

    The two speed resonators share one schedule over the union of their ranges, as in
    `auto_schedules` (the paper's (35) and (36) agree on their overlap too: -pi/2).
    arg G' is computed on the `auto_schedules` table points and interpolated linearly to
    ``dense`` frequencies for the partition; breakpoints lie halfway between dense frequencies.

    Returns
    -------
    dict of str -> Schedule
        Piecewise constant (``interpolate=False``).
    """
    _check_model(model)
    if levels is None and not (isinstance(segments, (int, np.integer)) and 1 <= segments <= SCHEDULE_MAX):
        raise ValueError(f"segments = {segments!r} is invalid: expected an integer in [1, {SCHEDULE_MAX}]")
    ranges = {"omega_range_rad_s": omega_range_rad_s, "rotor_range_rad_s": rotor_range_rad_s}
    out = {}
    for group in _groups(cfg, ranges):
        coarse, owners = _table_points(cfg, group, SCHEDULE_MAX, ranges)
        phase_coarse = _table_phases(cfg, coarse, owners, model)
        linear = coarse[0] <= 0 or any(by_name(cfg)[n].external for n in group)
        w = np.linspace(coarse[0], coarse[-1], dense) if linear else np.geomspace(coarse[0], coarse[-1], dense)
        w = np.union1d(w, coarse)
        phase = np.interp(w, coarse, phase_coarse)
        if levels is not None:
            lv = np.asarray(levels, dtype=float)
            pick = np.argmin(np.abs(_wrap(lv[None, :] + phase[:, None])), axis=1)
            starts = [0] + [i for i in range(1, len(w)) if pick[i] != pick[i - 1]]
            thetas = [float(lv[pick[i]]) for i in starts]
        else:
            runs = _min_spread_partition(phase, int(segments))
            starts = [a for a, _ in runs]
            thetas = [-0.5 * float(phase[a:b + 1].max() + phase[a:b + 1].min()) for a, b in runs]
        breaks = [float(w[0])] + [0.5 * float(w[i - 1] + w[i]) for i in starts[1:]]
        if len(breaks) > SCHEDULE_MAX:
            raise ValueError(f"the schedule of {', '.join(group)} needs {len(breaks)} pieces: "
                             f"expected at most {SCHEDULE_MAX}")
        schedule = Schedule(tuple(breaks), tuple(thetas), interpolate=False)
        out |= {name: schedule for name in group}
    return {d.name: out[d.name] for d in bank(cfg)}


# --- gain limits and root loci ------------------------------------------------------------------

def largest_stable_eps(cfg: Config, name: str, freqs_rad_s, schedules: dict[str, Schedule] | None = None) -> np.ndarray:
    """Largest stable gain of resonator ``name`` alone beside PI, at each resonant frequency, in the discrete loop.

    Parameters
    ----------
    cfg : Config
    name : str
        The resonator.
    freqs_rad_s : array_like
        Resonant frequencies [rad/s], positive.
    schedules : dict of str -> Schedule, optional
        Phases (default the paper's (34)-(36)).

    Returns
    -------
    ndarray
        The limit as the value of the resonator's configuration field (`gain_field`: eps_i,
        eps_v, a row's gain, or eps_Omega relative to the configured eps_v) at full fade; 0 where the
        emergence condition fails, inf where no gain up to 1e4 times the configured one
        destabilizes.
    """
    d = _def(cfg, name)
    schedule = (schedules or {}).get(name) or paper_schedule(d, cfg["motor.pole_pairs"])
    w = np.atleast_1d(np.asarray(freqs_rad_s, dtype=float))
    ref = resonator_gain(cfg, name) or (1e4 if d.loop == "current" else 1e3)
    limits = np.array([_resonator_loop(cfg, name, float(x)).largest_stable_gain(float(schedule.theta(x)), ref)
                       for x in w])
    return np.asarray(_gain_to_field(cfg, name, limits)).reshape(np.shape(freqs_rad_s))


def root_locus_discrete(cfg: Config, name: str, w0_rad_s: float, theta_rad: float, eps) -> np.ndarray:
    """Eigenvalues of the lifted loop with resonator ``name`` at ``w0``, for each gain (the discrete eq. 20/30).

    ``eps`` is in the resonator's configuration field (`gain_field`: eps_Omega relative to eps_v).
    Returns the z-plane eigenvalues, shape ``(len(eps), n)``; ``log(z) / T_speed`` are the
    s-plane roots. The root starting at ``exp(j w0 T)`` leaves along
    ``-(eps/2) e^{j theta} G'`` (eqs. 22, 32).
    """
    scale = cfg["mprc.eps_v"] if gain_field(cfg, name) == "mprc.eps_Omega" else 1.0
    gains = np.atleast_1d(np.asarray(eps, dtype=float)) * scale
    return _resonator_loop(cfg, name, float(w0_rad_s)).eigenvalues(gains, theta_rad)
