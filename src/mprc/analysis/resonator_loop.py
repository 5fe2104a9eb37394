"""The frozen discrete loop with one resonator, as a family in eps e^{j theta}: its lifted state
matrices and eigenvalues for many gains and phases at once, and the largest stable gain."""

from __future__ import annotations

import math
from functools import lru_cache

import control as ct
import numpy as np

from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.lifted import FrozenResonator, PeriodicLoop
from mprc.analysis.loop_cache import ConfigKey, baseline, config_key
from mprc.analysis.resonators import operating_speed, resonator_def
from mprc.config import Config
from mprc.config.schedules import Schedule

__all__ = ["ResonatorLoop", "speed_resonator_closure", "resonator_loop"]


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
        d = resonator_def(cfg, name)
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
                baseline(cfg, self.omega_rad_s)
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


def resonator_loop(cfg: Config, name: str, w0_rad_s: float) -> ResonatorLoop:
    """The `ResonatorLoop` of resonator ``name`` at ``w0_rad_s`` [rad/s] at its operating speed (memoized)."""
    return _resonator_loop(config_key(cfg), name, float(w0_rad_s))


@lru_cache(maxsize=512)  # a current-loop family holds about 80 kB; one ``mprc design`` builds about 310
def _resonator_loop(key: ConfigKey, name: str, w0_rad_s: float) -> ResonatorLoop:
    return ResonatorLoop(key.cfg, name, w0_rad_s)
