"""The C core's own description of its boundary (core/sim/include/mprc/layout.h), read from a compiled
library: its struct fields, its functions' prototypes and its named constants.

`mprc.sim.binding` builds its ctypes mirrors and argument types from these tables, and
`mprc.config.capacities` reads the capacities and parameter limits the library was built with. Only
the three row structs and the six functions that read them are declared here by hand: they are
what every other declaration is read through (tests/test_layout.py holds them to layout.h).
"""

from __future__ import annotations

import ctypes as C
import sysconfig
from dataclasses import dataclass
from functools import cache
from pathlib import Path

__all__ = ["Field", "Prototype", "Tables", "TableError", "tables", "library_path"]


class TableError(ImportError):
    """The compiled core is missing or has no tables (built from an older source)."""


@dataclass(frozen=True)
class Field:
    """One row of the struct table: a field, or (``field`` None) the struct or enum itself.

    Attributes
    ----------
    struct, field, type : str - as layout.c names them (``type``: an array's element type; the
        struct's own row "struct", an enum's "enum")
    offset, size : int - offsetof and sizeof [bytes]
    count : int - an array's elements; 0: not an array
    type_ok : bool - the compiler found the field to be of ``type``
    """

    struct: str
    field: str | None
    type: str
    offset: int
    size: int
    count: int
    type_ok: bool


@dataclass(frozen=True)
class Prototype:
    """One row of the prototype table: ``result name(arguments)`` and its link name ``symbol``."""

    name: str
    symbol: str
    result: str
    arguments: tuple[str, ...]
    type_ok: bool


@dataclass(frozen=True)
class Tables:
    """A library's tables: ``fields`` in table order, ``constants`` group -> {name: value},
    ``prototypes`` by source name; ``path`` the library's file; ``real_size`` sizeof(mprc_real) [bytes]
    (``mprc_real_size``)."""

    path: Path
    fields: tuple[Field, ...]
    constants: dict[str, dict[str, int]]
    prototypes: dict[str, Prototype]
    real_size: int

    def size(self, struct: str) -> int:
        """sizeof(``struct``) [bytes], from its own row; KeyError when the table has none."""
        for f in self.fields:
            if f.struct == struct and f.field is None:
                return f.size
        raise KeyError(f"{struct} is not in the layout table of {self.path}")


class _FieldLayout(C.Structure):
    """mprc_field_layout (core/sim/include/mprc/layout.h)."""

    _fields_ = [
        ("struct_name", C.c_char_p),
        ("field", C.c_char_p),
        ("type", C.c_char_p),
        ("offset", C.c_size_t),
        ("size", C.c_size_t),
        ("count", C.c_size_t),
        ("type_ok", C.c_bool),
    ]


class _Constant(C.Structure):
    """mprc_constant (core/sim/include/mprc/layout.h)."""

    _fields_ = [("group", C.c_char_p), ("name", C.c_char_p), ("value", C.c_long)]


class _Prototype(C.Structure):
    """mprc_prototype (core/sim/include/mprc/layout.h)."""

    _fields_ = [
        ("name", C.c_char_p),
        ("symbol", C.c_char_p),
        ("result", C.c_char_p),
        ("arguments", C.c_char_p),
        ("type_ok", C.c_bool),
    ]


def _rows(lib: C.CDLL, count: str, at: str, row: type) -> list:
    getattr(lib, count).restype, getattr(lib, count).argtypes = C.c_size_t, []
    getattr(lib, at).restype, getattr(lib, at).argtypes = C.POINTER(row), [C.c_size_t]
    return [getattr(lib, at)(i).contents for i in range(getattr(lib, count)())]


def _text(value: bytes | None) -> str | None:
    return None if value is None else value.decode()


def read_tables(lib: C.CDLL, path: Path) -> Tables:
    """The tables of the loaded library ``lib`` (its file ``path``, for messages)."""
    try:
        layout = _rows(lib, "mprc_layout_count", "mprc_layout", _FieldLayout)
        constant_rows = _rows(lib, "mprc_constant_count", "mprc_constant_at", _Constant)
        prototype_rows = _rows(lib, "mprc_prototype_count", "mprc_prototype_at", _Prototype)
        lib.mprc_real_size.restype, lib.mprc_real_size.argtypes = C.c_size_t, []
    except AttributeError:
        raise TableError(
            f"{path} has no binding tables (mprc/layout.h): it was built from an older source; "
            f"reinstall mprc with `pip install .`"
        ) from None
    fields = tuple(
        Field(
            r.struct_name.decode(),
            _text(r.field),
            r.type.decode(),
            r.offset,
            r.size,
            r.count,
            bool(r.type_ok),
        )
        for r in layout
    )
    constants: dict[str, dict[str, int]] = {}
    for r in constant_rows:
        constants.setdefault(r.group.decode(), {})[r.name.decode()] = r.value
    prototypes = {}
    for r in prototype_rows:
        arguments = tuple(a.strip() for a in r.arguments.decode().split(","))
        prototypes[r.name.decode()] = Prototype(
            r.name.decode(),
            r.symbol.decode(),
            r.result.decode(),
            () if arguments == ("void",) else arguments,
            bool(r.type_ok),
        )
    return Tables(path, fields, constants, prototypes, lib.mprc_real_size())


def library_path(stem: str) -> Path:
    """The compiled core ``stem`` (``mprc_core_f64``, ``mprc_core_f32``) beside the package."""
    # beside this file in an installed wheel; in site-packages for an editable install
    here = Path(__file__).parent.parent  # the package folder, where the build installs the libraries
    paths = sysconfig.get_paths()
    folders = [here] + [Path(paths[key]) / "mprc" for key in ("platlib", "purelib")]
    for folder in folders:
        for pattern in (f"lib{stem}.so", f"lib{stem}.dylib", f"{stem}.dll"):
            if (folder / pattern).is_file():
                return folder / pattern
    raise TableError(
        f"the compiled mprc core {stem} is missing from {here}: install mprc with "
        f"`pip install .` so that its build compiles the C core"
    )


@cache
def tables(precision: str = "double") -> Tables:
    """The tables of the installed core for ``precision`` ("double" or "float"), loaded once."""
    if precision not in ("double", "float"):
        raise ValueError(f"precision = {precision!r} is invalid: expected 'double' or 'float'")
    path = library_path("mprc_core_f64" if precision == "double" else "mprc_core_f32")
    return read_tables(C.CDLL(str(path)), path)
