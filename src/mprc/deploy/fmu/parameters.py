"""The configuration fields an FMU exposes as tunable parameters, and how each reaches its C struct.

Nothing here lists a struct field by hand. The mapping from a configuration key (``mprc.eps_i``,
``cogging[1].T_Nm``) to the fields of the unit's C struct (``mprc_servo_params``,
``mprc_plant_params`` or ``mprc_sim_config``, as `mprc.sim.kernel` fills them) is found by
perturbation: each number of the schema (`mprc.config.SCHEMA`, table cells too) is set to two
other valid values, the struct is rebuilt by the same code the simulator uses, and every field
that moved must be a monomial of the keys that move it, ``field = c * key_1 * key_2 ...``
(``eps_i`` -> ``eps_i``; ``V_dc`` -> ``v_max = V_dc / sqrt(3)``; ``K_T`` -> ``psi_f = K_T / (1.5 p)``;
a resonator gain ``eps_v eps_Omega``). Such keys become tunable FMI parameters, and the FMU
recomputes their fields from them; keys that move a field any other way (a sampling rate, an
integer, a switch) stay as exported. So a change to the structs or to `mprc.sim.kernel` flows through.
"""

from __future__ import annotations

import ctypes as C
import functools
import math
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from mprc.config import SCHEMA, Config, Field
from mprc.errors import InputError

__all__ = ["Assignment", "Tunable", "flatten", "schema_numbers", "tunables"]

#: relative agreement that makes a moved field linear in its key (the structs hold doubles)
_REL = 1e-12


@dataclass(frozen=True)
class Tunable:
    """A configuration number exposed as a tunable parameter.

    Attributes
    ----------
    key : str - the configuration key, e.g. ``speed.K_p_As_per_rad`` or ``cogging[1].T_Nm``
    field : Field - its declaration (doc, range), a table's column for a cell
    value : float - its value in the exported configuration
    """

    key: str
    field: Field
    value: float


@dataclass(frozen=True)
class Assignment:
    """One C struct field recomputed from tunable parameters: ``path = coef * prod(p[keys] / base)``.

    Attributes
    ----------
    path : str - the field as a C member designator, e.g. ``servo.eps_i``, ``plant.cogging_T_Nm[0]``
    ctype : type - its ctypes type (c_double, c_float)
    keys : tuple of int - indices of the tunables it depends on
    coef : float - the field's exported value when every key has a non-zero exported value
        (then ``field = coef * prod(p_k / p_k0)``, exact at the exported values); else the
        factor of ``field = coef * p_k`` (one key exported as zero)
    scaled : bool - True: ``coef * prod(p_k / p_k0)``; False: ``coef * p_k``
    """

    path: str
    ctype: type
    keys: tuple[int, ...]
    coef: float
    scaled: bool


def flatten(obj, prefix: str = "") -> Iterator[tuple[str, type, object]]:
    """Every scalar of a ctypes struct as (C member designator, ctypes type, value), recursively.

    The designators and types come from the struct's type (`_layout`, once per type) and the values from
    one `struct.unpack_from` of its bytes: the tunables' search flattens 2000-field structs some 80 times
    an export (field by field in Python that was 0.2 s of it). A struct with a member that has no
    plain `struct` code (a pointer, a union, an array of arrays) is walked field by field instead."""
    fields, unpack = _layout(type(obj))
    if unpack is None:
        return _walk(obj, prefix)
    return ((prefix + path, ctype, value) for (path, ctype), value in zip(fields, unpack(obj)))


def _walk(obj, prefix: str = "") -> Iterator[tuple[str, type, object]]:
    """`flatten` by getattr, member by member."""
    for name, ctype in obj._fields_:
        value = getattr(obj, name)
        path = prefix + name
        if isinstance(value, C.Structure):
            yield from _walk(value, path + ".")
        elif hasattr(ctype, "_length_"):
            for i, item in enumerate(value):
                if isinstance(item, C.Structure):
                    yield from _walk(item, f"{path}[{i}].")
                else:
                    yield f"{path}[{i}]", ctype._type_, item
        else:
            yield path, ctype, value


def _code(ctype) -> str | None:
    """The `struct` code (standard sizes) that reads ``ctype`` as getattr does, or None."""
    t = getattr(ctype, "_type_", None)
    if t in ("d", "f", "?", "c"):
        return t
    if isinstance(t, str) and t in "bhilqBHILQ":
        code = {1: "b", 2: "h", 4: "i", 8: "q"}[C.sizeof(ctype)]
        return code if t.islower() else code.upper()
    return None


@functools.cache
def _layout(struct_type) -> tuple[list[tuple[str, type]], Callable | None]:
    """A struct type's scalars in `_walk`'s order, as (designator, ctypes type), and the unpacker of
    their values from the struct's bytes (None: a member `_code` cannot read)."""
    fields: list[tuple[str, type, int]] = []  # designator, type, byte offset

    def add(t, prefix: str, base: int):
        for name, ctype in t._fields_:
            offset, path = base + getattr(t, name).offset, prefix + name
            if issubclass(ctype, C.Structure):
                add(ctype, path + ".", offset)
            elif issubclass(ctype, C.Array) and issubclass(ctype._type_, C.Structure):
                for i in range(ctype._length_):
                    add(ctype._type_, f"{path}[{i}].", offset + i * C.sizeof(ctype._type_))
            elif issubclass(ctype, C.Array):
                fields.extend(
                    (f"{path}[{i}]", ctype._type_, offset + i * C.sizeof(ctype._type_))
                    for i in range(ctype._length_)
                )
            else:
                fields.append((path, ctype, offset))

    add(struct_type, "", 0)
    fmt, end = ["="], 0
    for _, ctype, offset in fields:
        code = _code(ctype)
        if code is None or offset < end:
            return [(p, t) for p, t, _ in fields], None
        fmt.append(f"{offset - end}x{code}")
        end = offset + C.sizeof(ctype)
    return [(p, t) for p, t, _ in fields], struct.Struct("".join(fmt)).unpack_from


def schema_numbers(cfg: Config) -> Iterator[tuple[str, Field, float]]:
    """Every real number of the configuration: (key, its declaration, value); table cells as ``name[i].column``."""
    for field in SCHEMA:
        if field.kind == "float":
            yield field.name, field, float(cfg[field.name])
        elif field.kind == "table":
            for i, row in enumerate(cfg[field.name], start=1):
                for col in field.columns:
                    if col.kind == "float" and row[col.name] is not None:  # None: an optional cell left out
                        yield f"{field.name}[{i}].{col.name}", col, float(row[col.name])


def _trials(field: Field, x0: float) -> list[float]:
    """Other valid values of ``field`` to perturb ``x0`` to."""
    raw = [x0 * f for f in (1.5, 0.75, 1.25, 0.5)] if x0 else [0.5, 0.25, -0.5, 0.01, 1e-3]
    return [x for x in raw if field.lo <= x <= field.hi and not (field.lo_open and x == field.lo) and x != x0]


def _close(a: float, b: float) -> bool:
    return a == b or abs(a - b) <= _REL * max(abs(a), abs(b))


def tunables(cfg: Config, build: Callable[[Config], C.Structure]) -> tuple[list[Tunable], list[Assignment]]:
    """The tunable parameters of the struct ``build(cfg)`` and the assignments that recompute it.

    Parameters
    ----------
    cfg : Config
        The exported configuration.
    build : callable
        Config -> the unit's ctypes struct, by the simulator's own code (e.g. `mprc.sim.kernel.plant_params`).

    Returns
    -------
    tunables : list of Tunable
        The keys that move some field of the struct, each as a monomial; in schema order.
    assignments : list of Assignment
        For every field they move, how the FMU computes it from them; in the struct's order (the
        same for every run, whatever Python's string hashing).
    """
    base = {path: (ctype, value) for path, ctype, value in flatten(build(cfg))}
    linear: dict[str, tuple[float, dict[str, float], float]] = {}  # key -> (x0, {path: slope}, trial x1)
    for key, field, x0 in schema_numbers(cfg):
        seen = []
        for x in _trials(field, x0):
            try:
                moved = {p: v for p, _, v in flatten(build(cfg.replace({key: x}))) if v != base[p][1]}
            except InputError:  # outside the valid set with the other fields (fade_low < fade_high, ...)
                continue
            seen.append((x, moved))
            if len(seen) == 2:
                break
        if len(seen) < 2 or not (seen[0][1] or seen[1][1]):
            continue  # no effect on this unit
        paths = [p for p in base if p in seen[0][1] or p in seen[1][1]]  # in the struct's order
        slopes = {}
        for p in paths:
            ctype, f0 = base[p]
            f = [m.get(p, f0) for _, m in seen]
            if ctype not in (C.c_double, C.c_float) or not all(isinstance(v, float) for v in (f0, *f)):
                break
            a = f0 / x0 if x0 else f[0] / seen[0][0]
            if not (_close(f0, a * x0) and all(_close(fi, a * xi) for fi, (xi, _) in zip(f, seen))):
                break
            slopes[p] = a
        else:
            linear[key] = (x0, slopes, seen[0][0])
    # a field moved by several keys must be their product (checked with all of them moved at once)
    movers: dict[str, list[str]] = {}
    for key, (_, slopes, _) in linear.items():
        for p in slopes:
            movers.setdefault(p, []).append(key)
    dropped: set[str] = set()
    for p, keys in movers.items():
        if len(keys) < 2:
            continue
        ok = all(linear[k][0] != 0 for k in keys)
        if ok:
            try:
                joint = dict(
                    (q, v) for q, _, v in flatten(build(cfg.replace({k: linear[k][2] for k in keys})))
                )
            except InputError:
                joint = None
            f0 = base[p][1]
            ok = joint is not None and _close(
                joint[p], f0 * math.prod(linear[k][2] / linear[k][0] for k in keys)
            )
        if not ok:
            dropped |= set(keys)
    fields = {key: field for key, field, _ in schema_numbers(cfg)}
    chosen = [k for k in linear if k not in dropped]
    index = {k: i for i, k in enumerate(chosen)}
    out = [Tunable(k, fields[k], linear[k][0]) for k in chosen]
    assignments = []
    for p in (q for q in base if q in movers):  # in the struct's order
        keys = movers[p]
        if any(k in dropped for k in keys):
            continue
        ctype, f0 = base[p]
        keys_i = tuple(index[k] for k in keys)
        if all(linear[k][0] != 0 for k in keys):
            assignments.append(Assignment(p, ctype, keys_i, f0, True))
        else:  # one key, exported as zero: f = slope * p
            assignments.append(Assignment(p, ctype, keys_i, linear[keys[0]][1][p], False))
    return out, assignments
