"""The likely cause of a spectral line, from the configuration's disturbance rows and the angle orders.

A servo's periodic ripple comes at orders of two angles: the gimbal's mechanical angle theta (the
cogging at multiples n Nco, the flux harmonics at electrical orders k, i.e. k p mechanical, the load
rows at their orders m, and the position sensor's errors at 1x and 2x electrical, p and 2p) and the
high-speed rotor's angle (its unbalance at Omega, and the rotor_torque rows). `candidate_causes` lists
them, each with the configuration row that models it; `attribute_frequency` and `attribute_order`
name the cause of a line.

A candidate is *configured* when a row of the configuration models it: a ``cogging`` row of its n, a
``flux`` row of its k, a ``load`` row, ``rotor.JrAr_kgm2`` above 0 (Omega) or a ``rotor_torque`` row.
Besides the rows, the usual causes are always candidates, unconfigured, so that a line they explain
says which row would model it: cogging at the multiples of Nco that the tolerance tells apart
(`cogging_multiples`), the flux harmonics at 6 and 12 electrical (a surface PMSM's), the rotor at Omega and
2 Omega, and the sensor at 1x and 2x electrical (which no row models).

A row counts as configured whatever its amplitude and its ``disturbance.*`` switch: it says the motor
has that harmonic.

Where candidates coincide (a motor with Nco = 6p has its cogging's first harmonic and its 6th
electrical flux harmonic both at 6p omega) the label names them all, the configured ones first, and
the cause's kind, row and order are those of the first. A sideband of the rotor's line (``Omega - 60
omega``) and an image about the speed loop's rate are named with the causes they come from, and take
the kind, row and order of the first configured of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mprc.errors import InputError

__all__ = ["Cause", "candidate_causes", "cogging_multiples", "attribute_frequency", "attribute_order"]

#: the flux harmonics' electrical orders that are candidates without a row (those the resonators and
#: `mprc.harmonics.default_harmonics` target), the rotor orders, the sensor's electrical orders
FLUX_ORDERS = (6, 12)
ROTOR_ORDERS = (1, 2)
SENSOR_ORDERS = (1, 2)
#: the widest relative tolerance: at 1/4, the windows of two cogging multiples n Nco (n <= 4) touch
MAX_REL_TOL = 0.25


@dataclass(frozen=True)
class Cause:
    """The likely cause of a line.

    Attributes
    ----------
    kind : str
        ``sensor``, ``flux``, ``cogging``, ``rotor``, ``load`` or ``unknown``.
    label : str
        In words with the order: ``"cogging, 2 Nco (120 omega)"``, ``"flux, 6p (60 omega)"``,
        ``"rotor, Omega"``, ``"load[1], order 2 (2 omega)"``; an unconfigured one adds which row would
        model it (``"..., not modelled: add a [[cogging]] row with n = 2"``); coincident causes are named
        together (``"cogging, 1 Nco, and flux, 6p (60 omega)"``); a sideband ``"sideband Omega - 60
        omega: rotor, Omega, with cogging, 1 Nco, and flux, 6p"``; an image ``"image at the speed loop's
        1000 Hz - rotor, Omega"``; ``"unknown: no configured row at 37.2 omega"``.
    row : str or None
        The configuration row that models it, rows counted from 1 as ``--set`` counts them
        (``"cogging[1]"``, ``"flux[2]"``, ``"load[1]"``, ``"rotor_torque[1]"``, ``"rotor.JrAr_kgm2"``);
        None when no row does (the sensor, an unconfigured candidate, unknown).
    order : float or None
        The order of its angle: of the mechanical angle theta (cycles per gimbal revolution), or for
        ``rotor`` of the rotor angle; for ``unknown`` the line's measured order of theta (None at
        zero gimbal speed).
    configured : bool
        A configuration row models it.
    """

    kind: str
    label: str
    row: str | None
    order: float | None
    configured: bool


def candidate_causes(cfg, rel_tol: float = 0.02) -> list[tuple[str, float, Cause]]:
    """Every candidate cause of ``cfg``'s servo as ``(angle, order, cause)``, the angle
    ``"mechanical"`` (theta) or ``"external"`` (the rotor angle): the configured rows first (cogging,
    flux, load, rotor), then the unconfigured candidates (see the module's notes), with the cogging's
    multiples n Nco up to 1/(4 rel_tol) (`cogging_multiples`)."""
    return [(c.angle, float(c.order), c.cause()) for c in _candidates(cfg, rel_tol)]


def cogging_multiples(rel_tol: float) -> int:
    """The most multiples n of Nco that are cogging candidates: those whose window of +-rel_tol
    covers at most half the spacing Nco between two multiples, n <= 1/(4 rel_tol) (12 at 2 %), and at
    least the four that `mprc.harmonics.default_harmonics` fits."""
    if not 0 < rel_tol <= MAX_REL_TOL:
        raise InputError(f"rel_tol = {rel_tol} is invalid: expected a number in (0, {MAX_REL_TOL}]")
    return max(4, math.floor(1 / (4 * rel_tol)))


def attribute_frequency(
    frequency_rad_s: float, omega_rad_s: float, rotor_speed_rad_s: float, cfg, rel_tol: float = 0.02
) -> Cause:
    """The likely cause of a line at ``frequency_rad_s`` [rad/s] while the gimbal turns at
    ``omega_rad_s`` and the rotor at ``rotor_speed_rad_s`` [rad/s] (their magnitudes count).

    The candidates whose order times their angle's speed is within ``rel_tol`` of it, relative; or,
    when none is, a sideband ``a Omega +- b omega`` of a rotor candidate ``a`` modulated by a
    mechanical one ``b`` (the flux harmonics' torque constant modulates the current that answers the
    rotor's torque), its offset ``b omega`` within ``rel_tol`` of the line's distance from ``a Omega``;
    or else an image ``k w_s +- f0`` of such a line at ``f0`` about a multiple of the speed loop's rate
    ``w_s = 2 pi sampling.f_speed_Hz`` (its hold's images, in a record sampled faster than the speed
    loop); or else ``unknown``. At zero gimbal speed only the rotor's orders are candidates, and at zero
    rotor speed only the gimbal's."""
    return _attribute(frequency_rad_s, omega_rad_s, rotor_speed_rad_s, cfg, rel_tol, images=True)


def attribute_order(order: float, cfg, rel_tol: float = 0.02) -> Cause:
    """The likely cause of a line at ``order`` of the mechanical angle theta [cycles per revolution]
    (an order spectrum's): the mechanical candidates within ``rel_tol`` of it, relative."""
    return _attribute(order, 1.0, 0.0, cfg, rel_tol, images=False)


def _attribute(
    frequency_rad_s: float, omega_rad_s: float, rotor_speed_rad_s: float, cfg, rel_tol: float, images: bool
) -> Cause:
    """`attribute_frequency`, with the speed loop's ``images`` or without."""
    for name, value in (
        ("frequency_rad_s", frequency_rad_s),
        ("omega_rad_s", omega_rad_s),
        ("rotor_speed_rad_s", rotor_speed_rad_s),
    ):
        if not math.isfinite(value):
            raise InputError(f"{name} = {value} is invalid: expected a finite number")
    f, speeds = abs(frequency_rad_s), {"mechanical": abs(omega_rad_s), "external": abs(rotor_speed_rad_s)}
    candidates = [c for c in _candidates(cfg, rel_tol) if speeds[c.angle] > 0]
    cause = _explained(f, candidates, speeds, rel_tol)
    rate_rad_s = 2 * math.pi * cfg["sampling.f_speed_Hz"]
    k = round(f / rate_rad_s)
    if cause is None and images and k >= 1:
        inner = _explained(abs(f - k * rate_rad_s), candidates, speeds, rel_tol)
        if inner is not None:
            sign = "+" if f > k * rate_rad_s else "-"
            where = f"{k} x " if k > 1 else ""
            label = f"image at {where}the speed loop's {cfg['sampling.f_speed_Hz']:g} Hz {sign} {inner.label}"
            cause = Cause(inner.kind, label, inner.row, inner.order, inner.configured)
    if cause is not None:
        return cause
    if speeds["mechanical"] > 0:
        order = f / speeds["mechanical"]
        return Cause("unknown", f"unknown: no configured row at {order:.1f} omega", None, order, False)
    return Cause("unknown", f"unknown: no configured row at {f:g} rad/s", None, None, False)


def _explained(
    f: float, candidates: list[_Candidate], speeds: dict[str, float], rel_tol: float
) -> Cause | None:
    """The cause of a line at ``f`` [rad/s] that the candidates explain directly or as a sideband."""
    direct = [
        c for c in candidates if abs(f - c.order * speeds[c.angle]) <= rel_tol * c.order * speeds[c.angle]
    ]
    return _joined(direct) if direct else _sideband(f, candidates, speeds, rel_tol)


def _sideband(
    f: float, candidates: list[_Candidate], speeds: dict[str, float], rel_tol: float
) -> Cause | None:
    """The sideband of `attribute_frequency` at ``f`` [rad/s], the configured carriers first; None
    when no pair explains it."""
    carriers = sorted((c for c in candidates if c.angle == "external"), key=lambda c: c.row is None)
    modulators = [c for c in candidates if c.angle == "mechanical"]
    for carrier in carriers:
        offset = f - carrier.order * speeds["external"]  # the line's distance from the carrier [rad/s]
        matches = [
            m
            for m in modulators
            if abs(abs(offset) - m.order * speeds["mechanical"]) <= rel_tol * m.order * speeds["mechanical"]
        ]
        if matches:
            matches = sorted(matches, key=lambda c: c.row is None)
            first = next((c for c in (carrier, matches[0]) if c.row is not None), carrier)
            sign = "+" if offset > 0 else "-"
            label = (
                f"sideband {_rotor(carrier.order)} {sign} {matches[0].order:g} omega: {carrier.name}, with "
                + ", and ".join(m.name for m in matches)
            )
            hint = f", not modelled: {first.missing}" if first.row is None else ""
            return Cause(first.kind, label + hint, first.row, float(first.order), first.row is not None)
    return None


@dataclass(frozen=True)
class _Candidate:
    """A candidate cause: ``name`` says which within its kind (``cogging, 2 Nco``); ``missing`` says
    what would model an unconfigured one."""

    angle: str
    order: float
    kind: str
    name: str
    row: str | None
    missing: str = ""

    @property
    def at(self) -> str:
        return f" ({self.order:g} omega)" if self.angle == "mechanical" else ""

    def cause(self) -> Cause:
        hint = f", not modelled: {self.missing}" if self.row is None else ""
        return Cause(
            self.kind, f"{self.name}{self.at}{hint}", self.row, float(self.order), self.row is not None
        )


def _candidates(cfg, rel_tol: float) -> list[_Candidate]:
    """The candidates of `candidate_causes`, in its order."""
    p, nco = cfg["motor.pole_pairs"], cfg.n_cogging
    mech, ext = "mechanical", "external"
    rows = [
        _Candidate(mech, r["n"] * nco, "cogging", f"cogging, {r['n']} Nco", f"cogging[{i}]")
        for i, r in enumerate(cfg["cogging"], start=1)
    ]
    rows += [
        _Candidate(mech, r["order"] * p, "flux", f"flux, {r['order']}p", f"flux[{i}]")
        for i, r in enumerate(cfg["flux"], start=1)
    ]
    rows += [
        _Candidate(mech, r["order"], "load", f"load[{i}], order {r['order']}", f"load[{i}]")
        for i, r in enumerate(cfg["load"], start=1)
    ]
    if cfg["rotor.JrAr_kgm2"] > 0:
        rows.append(_Candidate(ext, 1, "rotor", "rotor, Omega", "rotor.JrAr_kgm2"))
    rows += [
        _Candidate(ext, r["order"], "rotor", f"rotor, {_rotor(r['order'])}", f"rotor_torque[{i}]")
        for i, r in enumerate(cfg["rotor_torque"], start=1)
    ]
    usual = [
        _Candidate(mech, n * nco, "cogging", f"cogging, {n} Nco", None, f"add a [[cogging]] row with n = {n}")
        for n in range(1, cogging_multiples(rel_tol) + 1)
    ]
    usual += [
        _Candidate(mech, k * p, "flux", f"flux, {k}p", None, f"add a [[flux]] row of order {k}")
        for k in FLUX_ORDERS
    ]
    usual += [
        _Candidate(
            ext,
            m,
            "rotor",
            f"rotor, {_rotor(m)}",
            None,
            "set rotor.JrAr_kgm2" if m == 1 else f"add a [[rotor_torque]] row of order {m}",
        )
        for m in ROTOR_ORDERS
    ]
    modelled = {(c.angle, c.kind, c.order) for c in rows}
    usual = [c for c in usual if (c.angle, c.kind, c.order) not in modelled]
    usual += [
        _Candidate(
            mech,
            k * p,
            "sensor",
            f"sensor, {k}x electrical",
            None,
            "no configuration row models sensor errors",
        )
        for k in SENSOR_ORDERS
    ]
    return rows + usual


def _rotor(order: int) -> str:
    return "Omega" if order == 1 else f"{order} Omega"


def _joined(candidates: list[_Candidate]) -> Cause:
    """The cause of a line that ``candidates`` explain (coincident ones named together, the
    configured ones first: the kind, row and order are the first's)."""
    candidates = sorted(candidates, key=lambda c: c.row is None)
    first = candidates[0]
    if len(candidates) == 1:
        return first.cause()
    hint = f", not modelled: {first.missing}" if first.row is None else ""
    label = ", and ".join(c.name for c in candidates) + first.at + hint
    return Cause(first.kind, label, first.row, float(first.order), first.row is not None)
