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

__all__ = [
    "ResonatorLoop",
    "largest_stable_gains",
    "speed_resonator_closure",
    "closure_matrices",
    "resonator_loop",
]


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

    def __init__(
        self,
        cfg: Config,
        name: str,
        w0_rad_s: float,
        omega_rad_s: float | None = None,
        others=(),
        schedules: dict[str, Schedule] | None = None,
    ):
        d = resonator_def(cfg, name)
        if others and d.loop == "current":
            raise ValueError(
                f"others = {list(others)} is invalid for {name}: only a speed resonator's "
                "loop takes other resonators"
            )
        self.cfg, self.name, self.w0_rad_s = cfg, name, float(w0_rad_s)
        self.omega_rad_s = float(operating_speed(cfg, name, w0_rad_s) if omega_rad_s is None else omega_rad_s)
        self.T_speed_s = cfg.T_speed_s
        if d.loop == "current":
            res = [FrozenResonator(s, self.w0_rad_s, 0.0, 1.0) for s in d.sites]
            loop_cos = PeriodicLoop(cfg, self.omega_rad_s, res)  # eps e^{j theta} = 1
            loop_sin = PeriodicLoop(
                cfg, self.omega_rad_s, [FrozenResonator(r.site, r.w0_rad_s, math.pi / 2, 1.0) for r in res]
            )  # = j
            with_cos, with_sin = np.array(loop_cos.A), np.array(loop_sin.A)
            # eps sin(theta) only drives the imaginary parts z_y, eps cos(theta) the real parts and
            # everything they feed: A0 is loop_sin's matrix with loop_cos's z_y rows
            imag = [loop_cos.index(f"z{k}y") for k in range(len(res))]
            A0 = with_sin.copy()
            A0[:, imag, :] = with_cos[:, imag, :]
            ticks = (A0, with_cos - A0, with_sin - A0)
            # the ticks of one kind (`PeriodicLoop`: the speed task, a delayed iq_ref's arrival, the
            # rest) have one matrix (bit for bit): each kind kept once, ``_order`` the kind of every tick
            kinds, order = [], []
            for j in range(A0.shape[0]):
                same = next(
                    (k for k, i in enumerate(kinds) if all(m[i].tobytes() == m[j].tobytes() for m in ticks)),
                    None,
                )
                if same is None:
                    kinds.append(j)
                    same = len(kinds) - 1
                order.append(same)
            self._ticks, self._order = tuple(m[kinds] for m in ticks), tuple(order)
            self._lifted = None
        else:
            loop = (
                DiscreteLoop(cfg, self.omega_rad_s, self.w0_rad_s, tuple(others), schedules)
                if others
                else baseline(cfg, self.omega_rad_s)
            )
            self._lifted = speed_resonator_closure(loop.speed_prime_ss(), self.w0_rad_s)
            self._ticks = self._order = None

    def matrices(self, gain, theta_rad) -> np.ndarray:
        """Lifted state matrices, shape ``broadcast(gain, theta).shape + (n, n)``."""
        g, th = np.broadcast_arrays(np.asarray(gain, dtype=float), np.asarray(theta_rad, dtype=float))
        gc, gs = (g * np.cos(th)).ravel(), (g * np.sin(th)).ravel()
        out = _family_matrices(_stacked([self]), gc[None], gs[None])[0]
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
        condition fails), ``inf`` if stable at the largest. `largest_stable_gains` for many loops at once.
        """
        return float(largest_stable_gains([self], [theta_rad], [gain_ref], decades)[0])

    def _kind(self) -> tuple:
        """Loops of one kind and size stack into one family (`_stacked`)."""
        return (
            ("lifted", self._lifted[0].shape)
            if self._lifted is not None
            else ("ticks", self._ticks[0].shape, self._order)
        )


def largest_stable_gains(loops, thetas_rad, gain_refs, decades: float = 4.0) -> np.ndarray:
    """`ResonatorLoop.largest_stable_gain` of each of ``loops`` at its phase [rad] and reference gain.

    The loops of one kind and size go through the search in lockstep, their eigenvalue problems
    stacked into one batch per step: the same values as one by one (each matrix and its
    eigenvalues do not depend on the batch).
    """
    thetas, refs = np.asarray(thetas_rad, dtype=float), np.asarray(gain_refs, dtype=float)
    out = np.empty(len(loops))
    groups: dict[tuple, list[int]] = {}
    for i, loop in enumerate(loops):
        groups.setdefault(loop._kind(), []).append(i)
    for at in groups.values():
        out[at] = _lockstep([loops[i] for i in at], thetas[at], refs[at], decades)
    return out


def _lockstep(loops, thetas, refs, decades: float) -> np.ndarray:
    """`largest_stable_gains` of loops of one kind: the scan, then 3 refinements of the first bracket."""
    family, cos, sin = _stacked(loops), np.cos(thetas), np.sin(thetas)

    def first_unstable(gains: np.ndarray, rows: np.ndarray, chunk: int) -> np.ndarray:
        """Per row of ``gains`` (the loops ``rows``), the first column (in order) with spectral radius
        >= 1, -1 if none: ``chunk`` columns at a time, each loop stopping at its first chunk holding one."""
        first = np.full(rows.size, -1)
        for start in range(0, gains.shape[1], chunk):
            todo = np.flatnonzero(first < 0)
            if todo.size == 0:
                break
            r, g = rows[todo], gains[todo, start : start + chunk]
            mats = _family_matrices(_taken(family, r), g * cos[r, None], g * sin[r, None])
            bad = np.abs(np.linalg.eigvals(mats)).max(axis=-1) >= 1.0
            hit = bad.any(axis=1)
            first[todo[hit]] = start + np.argmax(bad[hit], axis=1)
        return first

    scans = refs[:, None] * np.logspace(-decades, decades, int(8 * decades) + 1)[None]
    first = first_unstable(scans, np.arange(len(loops)), 8)
    out = np.where(first < 0, math.inf, 0.0)
    rows = np.flatnonzero(first > 0)
    lo, hi = scans[rows, first[rows] - 1], scans[rows, first[rows]]
    for _ in range(3):
        # the ends are known (lo stable, hi unstable; geomspace returns them exactly): the first
        # unstable point is among the 12 inside or is hi
        grids = np.array([np.geomspace(a, b, 14) for a, b in zip(lo, hi)]).reshape(rows.size, 14)
        k = 1 + first_unstable(grids[:, 1:-1], rows, 4)
        k[k == 0] = grids.shape[1] - 1
        lo, hi = grids[np.arange(rows.size), k - 1], grids[np.arange(rows.size), k]
    out[rows] = lo
    return out


def _stacked(loops) -> tuple:
    """The affine families of ``loops`` (one `ResonatorLoop._kind`) stacked over the loops: ``("lifted",
    base, d_cos, d_sin, None)`` each (L, n, n), or ``("ticks", A0, A_cos, A_sin, order)`` each (K, L, n, n)
    over the K kinds of tick, ``order`` the kind of each of the M ticks."""
    if loops[0]._lifted is not None:
        parts = (
            [np.stack(m) for m in zip(*(loop._lifted for loop in loops))]
            if len(loops) > 1
            else [m[None] for m in loops[0]._lifted]
        )
        return ("lifted", *parts, None)
    parts = (
        [np.stack(m, axis=1) for m in zip(*(loop._ticks for loop in loops))]
        if len(loops) > 1
        else [m[:, None] for m in loops[0]._ticks]
    )
    return ("ticks", *parts, loops[0]._order)


def _taken(family: tuple, rows: np.ndarray) -> tuple:
    """The loops ``rows`` of a `_stacked` family."""
    kind, *parts, order = family
    return (kind, *(m[rows] if kind == "lifted" else m[:, rows] for m in parts), order)


def _family_matrices(family: tuple, gc: np.ndarray, gs: np.ndarray) -> np.ndarray:
    """Lifted state matrices of a `_stacked` family of L loops at ``gc = eps cos theta`` and
    ``gs = eps sin theta``, arrays (L, k): shape (L, k, n, n).

    ``lifted``: ``base + gc d_cos + gs d_sin``. ``ticks``: each kind of tick's ``A = A0 + gc A_cos
    + gs A_sin`` at once, then ``Phi = A_{M-1} ... A_0`` in that order (the same products as tick
    by tick).
    """
    kind, A0, Ac, As, order = family
    gc, gs = gc[..., None, None], gs[..., None, None]
    if kind == "lifted":
        return A0[:, None] + gc * Ac[:, None] + gs * As[:, None]
    steps = A0[:, :, None] + gc[None] * Ac[:, :, None] + gs[None] * As[:, :, None]  # (K, L, k, n, n)
    out = steps[order[0]]
    for j in order[1:]:
        out = steps[j] @ out
    return out


def speed_resonator_closure(sys: ct.StateSpace, w0_rad_s: float):
    """A speed resonator at ``w0`` closed around the lifted loop ``sys`` (iq_ref injection -> omega_m, dt = Tv).

    State ``(x[k], z[k-1])``: ``z[k] = R z[k-1] - T eps e^{j theta} C x[k]`` (the error is
    ``-omega_m``), ``x[k+1] = A x[k] + B Re z[k]``, with ``R`` the rotation by ``w0 T``. The state
    matrix is ``base + eps cos(theta) d_cos + eps sin(theta) d_sin``.

    Returns
    -------
    (base, d_cos, d_sin) : ndarrays, shape (n + 2, n + 2)
    """
    return closure_matrices(
        np.asarray(sys.A), np.asarray(sys.B)[:, 0], np.asarray(sys.C)[0], float(sys.dt), w0_rad_s
    )


def closure_matrices(A: np.ndarray, B: np.ndarray, C: np.ndarray, T_s: float, w0_rad_s):
    """`speed_resonator_closure` on the lifted loop's arrays: ``A`` (n, n), the injection column ``B``
    (n,), the output row ``C`` (n,), the period ``T_s`` [s] (no `control.StateSpace` to build).

    For many loops at once, ``A`` (m, n, n) and ``w0_rad_s`` (m,): ``base`` is then (m, n + 2, n + 2)
    (``d_cos`` and ``d_sin`` do not depend on ``A`` or ``w0``).
    """
    w0 = np.atleast_1d(np.asarray(w0_rad_s, dtype=float))
    n, T = A.shape[-1], T_s
    c = np.array([math.cos(w * T) for w in w0])[:, None]
    s = np.array([math.sin(w * T) for w in w0])[:, None]
    base = np.zeros((w0.size, n + 2, n + 2))
    base[:, :n, :n] = A
    base[:, :n, n], base[:, :n, n + 1] = B * c, B * -s  # B [cos, -sin]: the resonator's Re z[k] into x[k+1]
    base[:, n, n], base[:, n, n + 1], base[:, n + 1, n], base[:, n + 1, n + 1] = (
        c[:, 0],
        -s[:, 0],
        s[:, 0],
        c[:, 0],
    )
    d_cos = np.zeros((n + 2, n + 2))
    d_cos[:n, :n] = -T * np.outer(B, C)
    d_cos[n, :n] = -T * C
    d_sin = np.zeros_like(d_cos)
    d_sin[n + 1, :n] = -T * C
    return (base if A.ndim == 3 else base[0]), d_cos, d_sin


def resonator_loop(cfg: Config, name: str, w0_rad_s: float) -> ResonatorLoop:
    """The `ResonatorLoop` of resonator ``name`` at ``w0_rad_s`` [rad/s] at its operating speed (memoized)."""
    return _resonator_loop(config_key(cfg), name, float(w0_rad_s))


@lru_cache(
    maxsize=512
)  # a current-loop family holds about 10 kB (two kinds of tick); a design builds about 310
def _resonator_loop(key: ConfigKey, name: str, w0_rad_s: float) -> ResonatorLoop:
    return ResonatorLoop(key.cfg, name, w0_rad_s)
