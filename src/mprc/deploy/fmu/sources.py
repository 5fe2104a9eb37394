"""The C sources of an FMU: the core's, the FMI wrapper's (package data in ``mprc/deploy/fmu/c/``) and the generated ones.

Generated per FMU: ``mprc_design.h`` (the controller as `mprc export-c` writes it,
`mprc.deploy.export_c.design_header`), ``mprc_design_testbench.h`` (the plant and the kernel's settings,
`mprc.deploy.export_c.testbench_header`) and ``mprc_fmu_model.h``: the value references, start values
and causalities of the variables, and ``mprc_fmu_apply``, the tunable parameters' assignments
into the unit's struct (`mprc.deploy.fmu.parameters`). Its C is the templates ``fmu_model.h.in``
and ``fmu_model_body.h.in`` of ``mprc/deploy/templates/``, filled by `mprc.deploy.c_template.fill`.
"""

from __future__ import annotations

import hashlib
import uuid
from importlib import resources

from mprc.sim.binding import PlantState
from mprc.deploy.c_sources import CONTROL_SOURCES, SIM_SOURCES, core_roots, source_file
from mprc.deploy.c_template import fill, template
from mprc.deploy.export_c import _num
from mprc.deploy.fmu.parameters import Assignment, Tunable
from mprc.deploy.fmu.variables import Variable

__all__ = ["core_sources", "model_header", "wrapper_sources", "C_FILES", "STRUCT"]

#: the core's C files each unit compiles (core/control/src, core/sim/src), and the wrapper's (mprc/deploy/fmu/c)
C_FILES = {
    "controller": ([*CONTROL_SOURCES], ["model_controller.c"]),
    "plant": (["plant.c"], ["model_plant.c"]),
    "closed-loop": ([*CONTROL_SOURCES, *SIM_SOURCES], ["model_closed_loop.c"]),
}
#: the C struct the tunable parameters are written into, per unit
STRUCT = {"controller": "mprc_servo_params", "plant": "mprc_plant_params", "closed-loop": "mprc_sim_config"}
_CAUSALITY = {
    ("input", "continuous"): "MPRC_FMU_INPUT",
    ("output", "continuous"): "MPRC_FMU_OUTPUT",
    ("output", "discrete"): "MPRC_FMU_OUTPUT",
    ("parameter", "tunable"): "MPRC_FMU_TUNABLE",
    ("parameter", "fixed"): "MPRC_FMU_FIXED",
}
_CTYPE = {"c_double": "double", "c_float": "float"}


def core_sources(kind: str) -> dict[str, str]:
    """The core files ``kind`` needs: every header (mprc/*.h) and its .c files."""
    roots = core_roots()
    files = {
        f"mprc/{h.name}": h.read_text()
        for root in roots
        for h in sorted((root / "include" / "mprc").glob("*.h"))
    }
    files.update({name: source_file(name, roots).read_text() for name in C_FILES[kind][0]})
    return files


def wrapper_sources(kind: str, fmi: int) -> dict[str, str]:
    """The FMI wrapper's files (package data) the ``kind`` unit needs in FMI ``fmi``."""
    folder = resources.files("mprc.deploy.fmu") / "c"
    names = ["mprc_fmu.h", "mprc_fmu.c", f"fmi{fmi}.c", *C_FILES[kind][1]]
    if kind != "plant":
        names.append("mprc_fmu_servo.h")
    return {name: (folder / name).read_text() for name in names}


def _expr(a: Assignment, tunables: list[Tunable], vrs: list[int]) -> str:
    """C expression of an assignment over v[] (exact at the exported values)."""
    refs = [f"v[{vrs[k]}]" for k in a.keys]
    if not a.scaled:
        return f"{_num(a.coef)} * {refs[0]}"
    if len(a.keys) == 1 and a.coef == tunables[a.keys[0]].value:
        return refs[0]
    return _num(a.coef) + "".join(f" * ({r} / {_num(tunables[k].value)})" for r, k in zip(refs, a.keys))


def model_header(
    kind: str,
    variables: list[Variable],
    tunables: list[Tunable],
    assignments: list[Assignment],
    ctypes_of: dict[str, str],
    settings: dict[str, float | int],
    has_clocks: bool,
    design: str = "mprc_design",
) -> tuple[str, str]:
    """``mprc_fmu_model.h`` and the instantiation token it holds: ``fmu_model_body.h.in`` filled (the
    variables, the settings and ``mprc_fmu_apply``), whose SHA-256 makes the token, inside
    ``fmu_model.h.in`` (the include guard, the design headers and the token).

    Parameters
    ----------
    kind, variables, tunables, assignments
        The unit, its variables (value reference = index) and its tunable parameters' assignments.
    ctypes_of : dict
        C member designator -> ctypes type name (``c_double``, ``c_float``) in the exported precision.
    settings : dict
        ``TS_S`` (current period [s]), ``SPEED_DIVIDER``, ``SPEED_DELAY_TICKS``, ``RK4_SUBSTEPS``.
    has_clocks : bool
        The FMI 3 controller's two clocks (value references after the variables).
    design : str
        The name of the generated design headers (``<design>.h``, ``<design>_testbench.h``).
    """
    vr_of = {v.name: i for i, v in enumerate(variables)}
    vrs = [vr_of[t.key] for t in tunables]
    states = [name for name, _ in PlantState._fields_]
    state_macros = []
    if f"initial.{states[0]}" in vr_of:
        state_macros.append(
            "#define MPRC_FMU_INITIAL_STATE(x, v) do { "
            + " ".join(f"(x).{s} = (v)[{vr_of['initial.' + s]}];" for s in states)
            + " } while (0)"
        )
    if states[0] in vr_of:
        state_macros.append(
            "#define MPRC_FMU_STATE_OUTPUTS(x, v) do { "
            + " ".join(f"(v)[{vr_of[s]}] = (x).{s};" for s in states)
            + " } while (0)"
        )
    assignments_c = [
        f"    c->{a.path} = ({_CTYPE[ctypes_of[a.path]]})({_expr(a, tunables, vrs)}); "
        f"/* {', '.join(tunables[k].key for k in a.keys)} */"
        for a in assignments
    ]
    model = fill(
        template("fmu_model_body.h.in"),
        N_VARS=str(len(variables)),
        HAS_CLOCKS=str(int(has_clocks)),
        **{key: _num(v) if isinstance(v, float) else str(v) for key, v in settings.items()},
        DESIGN=design,
        STRUCT=STRUCT[kind],
        VALUE_REFERENCES=[f"#define {v.macro} {i} /* {v.name} */" for i, v in enumerate(variables)],
        STATE_MACROS=state_macros,
        START_VALUES=[
            f"    {_num(v.start if v.start is not None else 0.0)}, /* {v.name} */" for v in variables
        ],
        CAUSALITIES=[f"    {_CAUSALITY[v.causality, v.variability]}, /* {v.name} */" for v in variables],
        ASSIGNMENTS=assignments_c or ["    (void)c;", "    (void)v;"],
    )
    token = (
        "{"
        + str(uuid.uuid5(uuid.NAMESPACE_URL, "mprc-fmu:" + hashlib.sha256(model.encode()).hexdigest()))
        + "}"
    )
    includes = []
    if kind != "plant":  # the controller's design, as export-c writes it
        includes.append(f'#include "{design}.h"')
    if kind != "controller":  # the plant and the kernel's settings
        includes.append(f'#include "{design}_testbench.h"')
    return fill(
        template("fmu_model.h.in"), KIND=kind, INCLUDES=includes, TOKEN=token, MODEL=model.splitlines()
    ), token
