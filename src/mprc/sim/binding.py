"""ctypes binding of the C core, built from the library's own tables (mprc/layout.h, read by
`mprc.core_tables`): its struct mirrors and its functions' argument types, checked at load against
the compiler's view of the headers, the C offsets and sizes, and the constants Python relies on."""

from __future__ import annotations

import ctypes as C
import re
from functools import cache

import numpy as np

from mprc.config.bank import ANGLES, AXES, LOOPS, LOW_SPEED
from mprc.config.capacities import (
    CAPACITIES,
    FF_BINS_MAX,
    LIMITS,
    PI_FORMS,
    RC_BINS_MAX,
    RC_MAX,
    SCHEDULE_MAX,
    SPEED_CHAINS,
)
from mprc.core_tables import Tables, tables

__all__ = [
    "Core",
    "core",
    "N_CH",
    "CHANNELS",
    "WINDOW_STATS",
    "SPEED_CHAIN_CODES",
    "PI_FORM_CODES",
    "SCHEDULE_MAX",
    "RC_MAX",
    "RC_BINS_MAX",
    "FF_BINS_MAX",
    "CONTROL_FUNCTIONS",
    "STATUS",
    "FAULTS",
    "PI_FORM_ENUM",
    "BANK_ENUMS",
    "PlantParams",
    "PlantState",
    "PlantTorques",
    "LayoutError",
    "layout_problems",
    "type_problems",
]

#: recorded channels in the order of the C enum MPRC_CH_*: (name, unit, meaning)
CHANNELS = (
    ("t_s", "s", "time t_k"),
    ("omega_rad_s", "rad/s", "true gimbal speed"),
    ("theta_rad", "rad", "true gimbal angle"),
    ("i_d_A", "A", "true d-axis current"),
    ("i_q_A", "A", "true q-axis current"),
    ("u_d_V", "V", "applied d-axis voltage over [t_k, t_k+1)"),
    ("u_q_V", "V", "applied q-axis voltage over [t_k, t_k+1)"),
    ("i_q_ref_A", "A", "q-axis current reference in use"),
    ("omega_meas_rad_s", "rad/s", "last measured gimbal speed (speed-loop rate)"),
    ("omega_ref_rad_s", "rad/s", "speed reference"),
    ("rotor_speed_rad_s", "rad/s", "high-speed rotor speed Omega"),
    ("T_e_Nm", "N m", "electromagnetic torque"),
    ("T_d_Nm", "N m", "periodic disturbance torque (cogging, load harmonics, rotor torques)"),
    ("rotor_angle_rad", "rad", "high-speed rotor angle phi_r"),
    ("excitation", "SI", "excitation injected (rad/s, A or N m: the run's metadata excitation.at)"),
)
N_CH = len(CHANNELS)
#: the statistics of each window of mprc_sim_batch, in its order (sim.h's MPRC_WIN_*): `mprc.sim.verdict.Windows`' fields
WINDOW_STATS = (
    "t_start",
    "t_end",
    "error_min",
    "error_max",
    "voltage_limited",
    "current_limited",
    "inputs_span",
)
#: mprc_status (core/control/include/mprc/real.h) other than MPRC_OK: code -> (C name, what was rejected)
STATUS = {
    1: ("MPRC_ERR_NULL", "a NULL pointer"),
    2: ("MPRC_ERR_PERIOD", "a sampling period"),
    3: ("MPRC_ERR_GAIN", "a gain"),
    4: ("MPRC_ERR_LIMIT", "a limit"),
    5: ("MPRC_ERR_SCHEDULE", "a phase schedule"),
    6: ("MPRC_ERR_PARAM", "a parameter"),
}
#: the fault bits MPRC_FAULT_* (core/control/include/mprc/servo.h): bit -> (C name, meaning)
FAULTS = {
    1: ("MPRC_FAULT_CURRENT_INPUT", "non-finite current input"),
    2: ("MPRC_FAULT_SPEED_INPUT", "non-finite speed input"),
    4: ("MPRC_FAULT_ROTOR_INPUT", "non-finite rotor speed input"),
    8: ("MPRC_FAULT_SPEED_STATE", "non-finite speed command (a controller state overflowed)"),
}
SPEED_CHAIN_CODES = {chain: code for code, chain in enumerate(SPEED_CHAINS)}
#: the PI forms of the configuration's current.form / speed.form as the C enum mprc_pi_form (pi.h)
PI_FORM_CODES = {form: code for code, form in enumerate(PI_FORMS)}
#: the C enum names of the PI forms (mprc_pi_form, pi.h) and of the bank's enums (enums.h): group ->
#: {Python name: C name}, as the exported header writes them; checked with their values against the C
#: table at load (the values: the position in mprc.config.bank's tuples, the axes their bits)
PI_FORM_ENUM = {form: f"MPRC_PI_{form.upper()}" for form in PI_FORMS}
BANK_ENUMS = {
    "loop": {v: f"MPRC_LOOP_{v.upper()}" for v in LOOPS},
    "angle": {v: f"MPRC_ANGLE_{v.upper()}" for v in ANGLES},
    "low_speed": {v: f"MPRC_LOW_SPEED_{v.upper()}" for v in LOW_SPEED},
    "axis": {"d": "MPRC_AXIS_D", "q": "MPRC_AXIS_Q"},
}
#: their values
BANK_CODES = {
    "loop": {v: i for i, v in enumerate(LOOPS)},
    "angle": {v: i for i, v in enumerate(ANGLES)},
    "low_speed": {v: i for i, v in enumerate(LOW_SPEED)},
    "axis": {"d": AXES["d"], "q": AXES["q"]},
}


class LayoutError(RuntimeError):
    """The C library's tables (mprc/layout.h) disagree with its headers, with its mirrors or with the
    constants Python relies on."""


#: ctypes types of the C scalar types the tables name (mprc_real: the build's, per Core; an enum: int)
_SCALARS = {
    "double": C.c_double,
    "float": C.c_float,
    "int": C.c_int,
    "unsigned": C.c_uint,
    "long": C.c_long,
    "size_t": C.c_size_t,
    "uint32_t": C.c_uint32,
    "bool": C.c_bool,
}


def _class_name(struct: str) -> str:
    """mprc_servo_params -> ServoParams."""
    return "".join(part.title() for part in struct.removeprefix("mprc_").split("_"))


class _Mirrors:
    """The ctypes mirrors of one library's structs, built from its field rows; ``real`` None builds only
    those without an mprc_real (the plant's: the same in both precisions), ``shared`` those already built."""

    def __init__(self, fields, real, shared: dict[str, type] | None = None):
        self.real = real
        self.rows: dict[str, list] = {}
        self.kinds: dict[str, str] = {}  # struct or enum name -> "struct" / "enum"
        for row in fields:
            if row.field is None:
                self.kinds[row.struct] = row.type
            else:
                self.rows.setdefault(row.struct, []).append(row)
        self.built: dict[str, type] = dict(shared or {})

    def scalar(self, name: str):
        """The ctypes type of the C type ``name`` (a scalar, an enum or a mirrored struct); None: none."""
        if name == "mprc_real":
            return self.real
        if name in _SCALARS:
            return _SCALARS[name]
        if self.kinds.get(name) == "enum":
            return C.c_int
        if name in self.rows:
            return self.struct(name)
        return None

    def struct(self, name: str):
        if name not in self.built:
            fields = []
            for row in self.rows[name]:
                t = self.scalar(row.type)
                if t is None:
                    return None
                fields.append((row.field, t * row.count if row.count else t))
            self.built[name] = type(
                _class_name(name),
                (C.Structure,),
                {
                    "_fields_": fields,
                    "__doc__": f"Mirror of {name}, built from the C library's layout table.",
                },
            )
        return self.built[name]

    def all(self) -> dict[str, type]:
        """Every struct with fields in the table that this precision can build, by C name."""
        out = {name: self.struct(name) for name in self.rows}
        return {name: t for name, t in out.items() if t is not None}


def _pointer(target):
    """An argument type for a C pointer to ``target`` (a ctypes scalar or mirror): takes an address (int),
    None, a NumPy array (C-contiguous, of ``target``'s dtype), a struct (by reference; a ``target`` when
    that is a struct), a ctypes array or buffer, or a reference (byref, pointer)."""
    dtype = None if issubclass(target, C.Structure) else np.dtype(target)

    class Pointer:
        @classmethod
        def from_param(cls, obj):
            if obj is None or isinstance(obj, int):
                return C.c_void_p(obj)
            if isinstance(obj, np.ndarray):
                if not obj.flags.c_contiguous or (dtype is not None and obj.dtype != dtype):
                    raise TypeError(f"expected a C-contiguous array of {dtype}, got {obj.dtype}")
                return C.c_void_p(obj.ctypes.data)
            referent = getattr(obj, "_obj", obj)  # byref's object
            if isinstance(referent, C.Structure) and dtype is None and not isinstance(referent, target):
                raise TypeError(f"expected a {target.__name__}, got a {type(referent).__name__}")
            if isinstance(obj, C.Structure):
                return C.byref(obj)
            return C.c_void_p.from_param(obj)

    Pointer.__name__ = f"pointer_to_{target.__name__}"
    return Pointer


def _c_type(text: str, mirrors: _Mirrors):
    """The ctypes argument or result type of the C type ``text`` ("const double *const *"); None for
    void; raises LayoutError for a type the tables do not describe."""
    tokens = [t for t in re.findall(r"\w+|\*", text) if t != "const"]
    stars = tokens.count("*")
    base = " ".join(t for t in tokens if t != "*")
    if stars:
        target = mirrors.scalar(base) if stars == 1 else None
        return C.c_void_p if target is None else _pointer(target)  # opaque (mprc_servo *, ...): any address
    if base == "void":
        return None
    t = mirrors.scalar(base)
    if t is None:
        raise LayoutError(f"the C type {text!r} is not in the layout table")
    return t


_T64 = tables("double")
#: the mirrors without an mprc_real (the plant's, mprc/plant.h; mprc_eso_harmonic): the same in both
#: precisions, shared by both Cores (a SimConfig takes the PlantParams that mprc.sim.kernel builds)
_SHARED = _Mirrors(_T64.fields, None).all()
PlantParams = _SHARED["mprc_plant_params"]
PlantState = _SHARED["mprc_plant_state"]
PlantTorques = _SHARED["mprc_plant_torques"]
#: the controller functions (pi.h, resonator.h, eso.h, rc.h, servo.h) whose link names carry the precision,
#: ``<name>_f64`` or ``<name>_f32`` (MPRC_SYMBOL in core/control/include/mprc/real.h)
CONTROL_FUNCTIONS = tuple(name for name, p in _T64.prototypes.items() if p.symbol != name)


class Core:
    """One build of the C core (``precision`` ``"double"`` or ``"float"`` for the controllers): its
    library with every function of the prototype table declared, and the mirrors of its structs
    (``core.ServoParams``, ``core.SimConfig``, ...), all built from its tables (mprc/layout.h).

    Parameters
    ----------
    precision : str - "double" or "float", the controllers' mprc_real
    library : mprc.core_tables.Tables, optional - the tables of a loaded build (`mprc.core_tables.read_tables`);
        default: the installed library of ``precision``
    """

    def __init__(self, precision: str, library: Tables | None = None):
        t = tables(precision) if library is None else library
        self.precision = precision
        self.real = C.c_double if precision == "double" else C.c_float
        self.real_dtype = np.float64 if precision == "double" else np.float32
        self._name = str(t.path)
        self.lib = C.CDLL(str(t.path))  # its own function objects: their types are this Core's mirrors
        self._tables = t
        self._structs = _Mirrors(t.fields, self.real, shared=_SHARED)
        for name, mirror in self._structs.all().items():
            setattr(self, _class_name(name), mirror)
        self._declare()
        self._check_layout()

    def _declare(self) -> None:
        """Each function of the prototype table, its argument and result types built from the row,
        reachable by its source name (lib.mprc_servo_init for mprc_servo_init_f64)."""
        for proto in self._tables.prototypes.values():
            try:
                fn = getattr(self.lib, proto.symbol)
            except AttributeError:
                raise LayoutError(
                    f"{self._name} has no function {proto.symbol} (its prototype table names it)"
                ) from None
            fn.restype = _c_type(proto.result, self._structs)
            fn.argtypes = [_c_type(a, self._structs) for a in proto.arguments]
            setattr(self.lib, proto.name, fn)

    def _check_layout(self) -> None:
        """Check the tables' declared types against the headers (the compiler's type_ok), every mirror
        field by field against the C offsets and sizes, and every shared constant; LayoutError naming
        each struct field, function and constant that differs."""
        t, lib = self._tables, self.lib
        c_real = lib.mprc_real_size()
        if c_real != C.sizeof(self.real):
            raise LayoutError(
                f"mprc build mismatch in {self._name}: mprc_real is {c_real} bytes in C, "
                f"{C.sizeof(self.real)} in the Python mirror"
            )
        self.layout = {}  # struct name -> {field (None: the struct itself): (offset, size) [bytes]}
        for row in t.fields:
            self.layout.setdefault(row.struct, {})[row.field] = (row.offset, row.size)
        self.constants = t.constants  # group -> {name: value}
        problems = (
            type_problems(t)
            + layout_problems(self.layout, self.mirrors())
            + _constant_problems(self.constants)
        )
        if problems:
            raise LayoutError(
                f"mprc build mismatch in {self._name} ({self.precision}): the C library's "
                f"tables differ from its headers or from Python: " + "; ".join(problems)
            )

    def mirrors(self) -> dict[str, type]:
        """The ctypes mirrors of this build by C struct name."""
        return self._structs.all()

    def new_sim(self):
        return C.create_string_buffer(self.lib.mprc_sim_size())

    def new_servo(self):
        return C.create_string_buffer(self.lib.mprc_servo_size())

    def new_buffer(self, struct: str):
        """A zeroed buffer of sizeof(``struct``), from the library's own table row (an opaque state)."""
        return C.create_string_buffer(self._tables.size(struct))


def type_problems(t) -> list[str]:
    """Every row of the tables ``t`` (`mprc.core_tables.Tables`) whose declared type the compiler
    found to differ from its header's, one text each naming the struct field or function."""
    problems = [
        f"{r.struct}.{r.field} is not of type {r.type}{'[]' if r.count else ''} in its header, as "
        f"core/sim/src/layout.c declares it"
        for r in t.fields
        if r.field is not None and not r.type_ok
    ]
    problems += [
        f"{p.name} is not {p.result} {p.name}({', '.join(p.arguments) or 'void'}) in its header, as "
        f"core/sim/src/layout.c declares it"
        for p in t.prototypes.values()
        if not p.type_ok
    ]
    return problems


def layout_problems(layout: dict[str, dict], mirrors: dict[str, type]) -> list[str]:
    """Every difference between C struct layouts and their ctypes mirrors, one text each.

    Parameters
    ----------
    layout : dict
        C struct name -> {field name: (offset, size) [bytes]}, with the key None for the struct's
        own sizeof (``Core.layout``, read from ``mprc_layout``).
    mirrors : dict
        C struct name -> ctypes Structure mirroring it.

    Returns
    -------
    problems : list of str - each names the struct and field (empty: the mirrors match)
    """
    problems = []
    described = {name for name, rows in layout.items() if set(rows) - {None}}
    for name in sorted(described - set(mirrors)):
        problems.append(f"{name} has no Python mirror")
    for name, mirror in mirrors.items():
        if name not in layout:
            problems.append(f"{name} is not in the C layout table")
            continue
        rows = layout[name]
        py_fields = [f[0] for f in mirror._fields_]
        for field in py_fields:
            if field not in rows:
                problems.append(f"{name}.{field} is in the Python mirror, not in C")
                continue
            desc = getattr(mirror, field)
            c_off, c_size = rows[field]
            if (desc.offset, desc.size) != (c_off, c_size):
                problems.append(
                    f"{name}.{field} is at offset {c_off} with size {c_size} in C, at offset "
                    f"{desc.offset} with size {desc.size} in the Python mirror"
                )
        for field in rows:
            if field is not None and field not in py_fields:
                problems.append(f"{name}.{field} is in C, not in the Python mirror")
        c_size = rows.get(None, (0, None))[1]
        if c_size != C.sizeof(mirror):
            problems.append(f"sizeof({name}) is {c_size} in C, {C.sizeof(mirror)} in the Python mirror")
    return problems


def _expected_constants() -> dict[str, dict[str, int]]:
    """The constants Python relies on, by the C table's group and name."""
    return {
        "channel": {name: i for i, (name, _, _) in enumerate(CHANNELS)},
        "status": {"MPRC_OK": 0, **{c_name: code for code, (c_name, _) in STATUS.items()}},
        "fault": {c_name: bit for bit, (c_name, _) in FAULTS.items()},
        "pi_form": {PI_FORM_ENUM[form]: code for form, code in PI_FORM_CODES.items()},
        "speed_chain": {f"MPRC_SPEED_{chain.upper()}": code for chain, code in SPEED_CHAIN_CODES.items()},
        **{
            group: {BANK_ENUMS[group][v]: code for v, code in codes.items()}
            for group, codes in BANK_CODES.items()
        },
        "capacity": {
            "MPRC_N_CH": N_CH,
            **CAPACITIES,
        },  # those of the double build: the float one's must agree
        "limit": LIMITS,
        "window": {
            **{f"MPRC_WIN_{name.upper()}": i for i, name in enumerate(WINDOW_STATS)},
            "MPRC_WIN_STATS": len(WINDOW_STATS),
        },
    }


def _constant_problems(constants: dict[str, dict[str, int]]) -> list[str]:
    problems = []
    expected = _expected_constants()
    for group in sorted(set(expected) | set(constants)):
        want, have = expected.get(group, {}), constants.get(group, {})
        for name in want.keys() | have.keys():
            if want.get(name) != have.get(name):
                problems.append(
                    f"{group} {name} is {have.get(name, 'missing')} in C, "
                    f"{want.get(name, 'missing')} in Python"
                )
    return sorted(problems)


@cache
def core(precision: str = "double") -> Core:
    """The loaded C core for ``precision`` (cached)."""
    return Core(precision)
