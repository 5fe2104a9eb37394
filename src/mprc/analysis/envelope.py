"""Stability of the complete discrete loop over the operating envelope (gimbal speed x rotor speed).

At each grid point every resonator of the bank is frozen at its frequency with the configured
gains and the schedules' phases, and the closed-loop eigenvalues of the lifted speed-period model
(`DiscreteLoop`) are computed. The loop with the gimbal-angle resonators is built once per gimbal
speed; the speed loop's external-angle resonators, which act only at the speed instants, are
closed one after the other around its lifted G'cv0 for every rotor speed (`speed_resonator_closure`),
which is exact. (External-angle resonators in the current loop, if any, are frozen into the
loop at each rotor speed instead.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mprc.analysis.discrete import DiscreteLoop, frozen_resonators
from mprc.analysis.resonator_loop import closure_matrices
from mprc.config.bank import bank
from mprc.config import Config
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S, Schedule

__all__ = ["CompleteLoop", "StabilityScan", "default_grid", "speed_coincidences", "stability_scan"]

#: eigenvalues this close to 1 at Omega = 0 belong to the rotor resonator's zero-frequency states
_AT_ONE = 1e-9


@dataclass(frozen=True)
class StabilityScan:
    """Spectral radius of the complete loop over a grid of (omega, Omega).

    Attributes
    ----------
    omegas_rad_s : ndarray, shape (n,)
        Gimbal speeds [rad/s].
    rotor_speeds_rad_s : ndarray, shape (m,)
        Rotor speeds Omega [rad/s].
    spectral_radius : ndarray, shape (n, m)
        Largest closed-loop eigenvalue magnitude per speed period [-]; below 1 is stable.
    stable : bool
        Every grid point stable.
    worst : dict
        The point of the largest spectral radius: ``omega_rad_s``, ``Omega_rad_s``,
        ``spectral_radius``, ``margin`` (1 - spectral radius), ``time_constant_s`` of the
        slowest mode (-T/ln rho; negative when unstable), its ``frequency_rad_s``, and
        ``mode``, the largest of its ``participation`` shares (participation factors summed
        over each resonator's states; ``PI`` for the PI loop and plant states).
    worst_apart : dict
        The same among the points where every external-angle speed resonator is away from every
        gimbal-angle one (``apart``).
    """

    omegas_rad_s: np.ndarray
    rotor_speeds_rad_s: np.ndarray
    spectral_radius: np.ndarray
    stable: bool
    worst: dict = field(default_factory=dict)
    worst_apart: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "omega_rad_s": self.omegas_rad_s.tolist(),
            "Omega_rad_s": self.rotor_speeds_rad_s.tolist(),
            "spectral_radius": self.spectral_radius.tolist(),
            "stable": self.stable,
            "worst": self.worst,
            "worst_apart": self.worst_apart,
        }


def default_grid(
    omega_points: int = 10,
    rotor_points: int = 45,
    omega_range_rad_s=GIMBAL_RANGE_RAD_S,
    rotor_range_rad_s=ROTOR_RANGE_RAD_S,
) -> tuple[np.ndarray, np.ndarray]:
    """Geometric gimbal speeds and linear rotor speeds covering the envelope, ends included [rad/s]."""
    return (np.geomspace(*omega_range_rad_s, omega_points), np.linspace(*rotor_range_rad_s, rotor_points))


def stability_scan(
    cfg: Config,
    schedules: dict[str, Schedule] | None = None,
    omegas_rad_s=None,
    rotor_speeds_rad_s=None,
    apart: float = 0.5,
) -> StabilityScan:
    """Closed-loop spectral radius of PI with every resonator, frozen, over the (omega, Omega) grid.

    Parameters
    ----------
    cfg : Config
        Gains (configured eps), switches, speed chain.
    schedules : dict of str -> Schedule, optional
        Phases (default the paper's (34)-(36)).
    omegas_rad_s, rotor_speeds_rad_s : array_like, optional
        The grid (default `default_grid`: 10 gimbal speeds over [0.1, 2], 45 rotor speeds over
        [0, 1100] rad/s). Gimbal speeds are taken by magnitude.
    apart : float
        Relative distance |m Omega - k omega| / (k omega) beyond which a point counts as away
        from the coincidence of an external-angle speed resonator (m Omega) with a gimbal-angle
        one (k omega), for ``worst_apart``.

    Returns
    -------
    StabilityScan

    Notes
    -----
    Two resonators on one loop at one frequency leave one mode undriven and unseen on the unit
    circle (their difference), and near the coincidence that mode's damping falls with the
    square of the distance: the largest spectral radius of a fine grid is always next to a
    coincidence (`speed_coincidences`; the paper's Omega = 6 p omega). ``worst`` reports it; ``worst_apart`` the worst point at least ``apart``
    away. Eigenvalues within 1e-9 of ``exp(+-j w0 T)`` are left out where the rotor resonator
    sits exactly on the 60 omega one, and within 1e-9 of 1 at Omega = 0, where the rotor
    resonator runs at w0 = 0 (as in the servo): its imaginary state integrates the error and is
    never read, and with theta = -pi/2 its real state is never driven.
    """
    omegas = np.atleast_1d(
        np.asarray(omegas_rad_s if omegas_rad_s is not None else default_grid()[0], dtype=float)
    )
    rotors = np.atleast_1d(
        np.asarray(rotor_speeds_rad_s if rotor_speeds_rad_s is not None else default_grid()[1], dtype=float)
    )
    rho = np.zeros((omegas.size, rotors.size))
    for i, omega in enumerate(omegas):
        rho[i] = CompleteLoop(cfg, schedules, abs(float(omega))).spectral_radii(rotors)
    p = cfg["motor.pole_pairs"]
    away = np.ones((omegas.size, rotors.size), dtype=bool)
    for g, e in speed_coincidences(cfg):
        wg = g.multiple(p) * np.abs(omegas)[:, None]
        away &= np.abs(e.multiple(p) * rotors[None, :] - wg) >= apart * wg
    return StabilityScan(
        omegas,
        rotors,
        rho,
        bool(np.all(rho < 1.0)),
        _worst(cfg, schedules, omegas, rotors, rho, np.ones_like(rho, dtype=bool)),
        _worst(cfg, schedules, omegas, rotors, rho, away),
    )


def speed_coincidences(cfg: Config) -> list[tuple]:
    """The pairs (gimbal-angle row, external-angle row) of the speed loop's bank, which meet where
    m Omega = k omega (m, k: their `multiple`), in the bank's order."""
    speed = [d for d in bank(cfg) if d.loop == "speed"]
    return [(g, e) for g in speed if not g.external for e in speed if e.external]


class CompleteLoop:
    """The complete lifted loop (PI and every resonator, frozen) at one gimbal speed, for any rotor speed.

    The loop with the gimbal-angle resonators is built once (`DiscreteLoop`); the speed loop's
    external-angle resonators are closed around its lifted G'cv0 one after the other
    (`speed_resonator_closure`: the closed loop keeps the injection and the output), exactly.
    """

    def __init__(self, cfg: Config, schedules, omega: float):
        self.cfg, self.schedules, self.omega = cfg, schedules, omega
        defs = bank(cfg)
        # the external-angle resonators of the current loop change the loop itself: frozen per rotor speed
        self.rotor_in_loop = [d.name for d in defs if d.external and d.loop == "current"]
        self.gimbal = [d.name for d in defs if not d.external]
        self.external = [d.name for d in defs if d.external and d.loop == "speed"]
        self._fixed = None if self.rotor_in_loop else self._loop(0.0)

    def _loop(self, rotor: float):
        """The loop with the resonators frozen into it, its lifted G'cv0, its state labels and the
        speed loop's gimbal-angle frequencies."""
        loop = DiscreteLoop(self.cfg, self.omega, rotor, self.gimbal + self.rotor_in_loop, self.schedules)
        names = []
        for name in self.gimbal + self.rotor_in_loop:
            names += [name] * len(frozen_resonators(self.cfg, self.omega, rotor, [name], self.schedules))
        labels = ["PI"] * len(loop.loop.states)
        for k, name in enumerate(names):
            for c in "xy":
                labels[loop.loop.index(f"z{k}{c}")] = name
        w_speed = [r.w0_rad_s for r in loop.resonators if r.site == "speed"]
        return loop.speed_prime_ss(), labels, w_speed

    def matrix(self, rotor: float):
        """Lifted state matrix with the external-angle resonators, its state labels and the eigenvalues to leave out."""
        return self.matrices([rotor])[0]

    def matrices(self, rotors) -> list[tuple[np.ndarray, list[str], tuple]]:
        """`matrix` at each rotor speed of ``rotors`` [rad/s]. With the loop fixed (no external-angle
        resonator in the current loop), the rotor speeds that freeze the same resonators are closed
        together, in arrays over the rotor speeds (the same values as one by one)."""
        if self._fixed is None:
            return [self._closed(self._loop(float(rotor)), [float(rotor)])[0] for rotor in rotors]
        return self._closed(self._fixed, [float(rotor) for rotor in rotors])

    def _closed(self, loop, rotors: list[float]) -> list[tuple[np.ndarray, list[str], tuple]]:
        """`matrices` at ``rotors`` of one loop (`_loop`): each external-angle speed resonator that
        `frozen_resonators` keeps closed around it in turn (`closure_matrices`)."""
        sys, labels, w_speed = loop
        A, B, C = np.asarray(sys.A), np.asarray(sys.B)[:, 0], np.asarray(sys.C)[0]
        frozen = [
            [
                (name, res[0])
                for name in self.external
                if (res := frozen_resonators(self.cfg, self.omega, rotor, [name], self.schedules))
            ]
            for rotor in rotors
        ]
        groups: dict[tuple, list[int]] = {}
        for i, present in enumerate(frozen):
            groups.setdefault(tuple(name for name, _ in present), []).append(i)
        out: list = [None] * len(rotors)
        T = self.cfg.T_speed_s
        for names, at in groups.items():
            As, Bk, Ck = np.broadcast_to(A, (len(at), *A.shape)), B, C
            for k in range(len(names)):
                rs = [frozen[i][k][1] for i in at]
                base, d_cos, d_sin = closure_matrices(As, Bk, Ck, T, np.array([r.w0_rad_s for r in rs]))
                # per rotor speed: base + eps (cos theta d_cos + sin theta d_sin)
                gain, cos, sin = (
                    np.array(v)[:, None, None]
                    for v in zip(*((r.gain, math.cos(r.theta_rad), math.sin(r.theta_rad)) for r in rs))
                )
                As = base + gain * (cos * d_cos + sin * d_sin)
                Bk, Ck = np.concatenate([Bk, np.zeros(2)]), np.concatenate([Ck, np.zeros(2)])
            for j, i in enumerate(at):
                out[i] = (As[j], *self._labels_drop(labels, w_speed, frozen[i]))
        return out

    def _labels_drop(self, labels: list[str], w_speed: list[float], present) -> tuple[list[str], tuple]:
        """The state labels with the closed resonators ``present`` ((name, FrozenResonator) pairs) and
        the eigenvalues to leave out: 1 for one at w0 = 0, exp(+-j w0 T) for one on a speed resonator's frequency."""
        labels, drop = list(labels), []
        for name, r in present:
            labels += [name] * 2
            if r.w0_rad_s == 0.0:
                drop.append(1.0)
            elif any(abs(r.w0_rad_s - w) <= 1e-9 * r.w0_rad_s for w in w_speed):
                z = np.exp(1j * r.w0_rad_s * self.cfg.T_speed_s)
                drop += [z, np.conj(z)]
            w_speed = w_speed + [r.w0_rad_s]
        return labels, tuple(drop)

    def eigenvalues(self, rotor: float) -> np.ndarray:
        M, _, drop = self.matrix(rotor)
        return _kept(np.linalg.eigvals(M), drop)

    def spectral_radii(self, rotors) -> np.ndarray:
        """Largest magnitude of `eigenvalues` at each rotor speed of ``rotors`` [rad/s]: the matrices
        of one size in one batched eigenvalue problem (the same values as one by one)."""
        mats = self.matrices(rotors)
        rho = np.empty(len(mats))
        for shape in dict.fromkeys(M.shape for M, _, _ in mats):
            at = [i for i, (M, _, _) in enumerate(mats) if M.shape == shape]
            for i, eig in zip(at, np.linalg.eigvals(np.stack([mats[i][0] for i in at]))):
                rho[i] = np.abs(_kept(eig, mats[i][2])).max()
        return rho

    def modes(self, rotor: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Eigenvalues (those left out dropped) and each label's share of every mode (participation factors).

        The participation of state i in mode k is ``|V[i, k] W[k, i]|`` with ``W = V^-1``,
        normalized over the states and summed over the states of each resonator (``PI``: the
        PI loop's and the plant's).
        """
        M, labels, drop = self.matrix(rotor)
        lam, V = np.linalg.eig(M)
        keep = np.ones(lam.size, dtype=bool)
        for z in drop:
            keep &= np.abs(lam - z) > _AT_ONE
        p = np.abs(V * np.linalg.inv(V).T)[:, keep]
        p = p / p.sum(axis=0)
        shares = {label: np.zeros(p.shape[1]) for label in dict.fromkeys(labels)}
        for label, row in zip(labels, p):
            shares[label] += row
        return lam[keep], shares

    def participation(self, rotor: float) -> tuple[complex, dict[str, float]]:
        """The slowest eigenvalue and the share of each resonator (or PI) in its mode."""
        lam, shares = self.modes(rotor)
        k = int(np.argmax(np.abs(lam)))
        share = {label: float(v[k]) for label, v in shares.items()}
        return complex(lam[k]), dict(sorted(share.items(), key=lambda kv: -kv[1]))


def _kept(eig: np.ndarray, drop) -> np.ndarray:
    """The eigenvalues ``eig`` without those within `_AT_ONE` of each of ``drop`` (`CompleteLoop.matrix`)."""
    for z in drop:
        eig = eig[np.abs(eig - z) > _AT_ONE]
    return eig


def _worst(cfg: Config, schedules, omegas, rotors, rho, mask) -> dict:
    """The point of the largest spectral radius among ``mask``: where, how much, and which mode."""
    if not mask.any():
        return {}
    masked = np.where(mask, rho, -np.inf)
    i, j = np.unravel_index(int(np.argmax(masked)), rho.shape)
    r, T = float(rho[i, j]), cfg.T_speed_s
    lam, share = CompleteLoop(cfg, schedules, abs(float(omegas[i]))).participation(float(rotors[j]))
    return {
        "omega_rad_s": float(omegas[i]),
        "Omega_rad_s": float(rotors[j]),
        "spectral_radius": r,
        "margin": 1.0 - r,
        "time_constant_s": (-T / math.log(r)) if r != 1.0 else math.inf,
        "frequency_rad_s": abs(float(np.angle(lam))) / T,
        "mode": next(iter(share)),
        "participation": {k: round(v, 3) for k, v in share.items() if v >= 0.05},
    }
