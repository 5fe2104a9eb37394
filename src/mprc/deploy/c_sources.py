"""The core's C sources: where the package finds them, and which files make the controller (the
deployed library, core/control) and the simulator (core/sim).

`CONTROL_SOURCES` and `SIM_SOURCES` are the one declaration of those lists in Python (the FMU export,
the tests and the benchmarks that compile the C take them from here); core/CMakeLists.txt's
MPRC_CONTROL_SOURCES and MPRC_SIM_SOURCES are checked against them (tests/test_embedded_build.py).
"""

from __future__ import annotations

import os
import shlex
from importlib import resources
from pathlib import Path

__all__ = ["CONTROL_SOURCES", "SIM_SOURCES", "core_roots", "source_file", "control_sources", "c_compiler"]

#: the controller's C files (core/control/src), in link order
CONTROL_SOURCES = ("pi.c", "eso.c", "rc.c", "resonator.c", "servo.c", "trig.c", "excitation.c")
#: the plant's and the simulation kernel's C files (core/sim/src; layout.c, the binding's tables, is
#: host-library only)
SIM_SOURCES = ("plant.c", "sim.c")


def core_roots() -> tuple[Path, ...]:
    """The folders of the core's C sources, each with ``include/mprc/*.h`` and ``src/*.c``: the copy
    installed with the package (mprc/_csrc), else the repository's core/control and core/sim."""
    installed = Path(str(resources.files("mprc"))) / "_csrc"
    if (installed / "src" / "servo.c").is_file():
        return (installed,)
    core = Path(__file__).resolve().parents[3] / "core"
    return core / "control", core / "sim"


def source_file(name: str, roots: tuple[Path, ...] | None = None) -> Path:
    """The path of the core's C file ``name`` (``servo.c``) under the first of ``roots`` (default
    `core_roots`) that has it in its ``src``."""
    roots = core_roots() if roots is None else roots
    return next(root / "src" / name for root in roots if (root / "src" / name).is_file())


def control_sources(core: Path | None = None) -> list[Path]:
    """The paths of the controller's C files (`CONTROL_SOURCES`): in ``core``'s control/src when given
    (a checkout's core/ folder: the tests and benchmarks compile the repository's), else where the
    package finds them (`core_roots`)."""
    roots = (core / "control",) if core is not None else None
    return [source_file(name, roots) for name in CONTROL_SOURCES]


def c_compiler(cc: str | None = None) -> list[str]:
    """The C compiler's command as a list: ``cc`` if given, else ``$CC``, else ``cc`` (the FMU build and
    the instruction counts compile with it)."""
    return shlex.split(cc if cc is not None else os.environ.get("CC", "cc"))
