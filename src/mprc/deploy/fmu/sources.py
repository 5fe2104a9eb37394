"""The C sources of an FMU: the core's, the FMI wrapper's (package data in ``mprc/deploy/fmu/c/``) and the generated ones.

Generated per FMU: ``mprc_design.h`` (the controller as `mprc export-c` writes it,
`mprc.deploy.export_c.design_header`), ``mprc_design_testbench.h`` (the plant and the kernel's settings,
`mprc.deploy.export_c.testbench_header`) and ``mprc_fmu_model.h``: the value references, start values
and causalities of the variables, and ``mprc_fmu_apply``, the tunable parameters' assignments
into the unit's struct (`mprc.deploy.fmu.parameters`).
"""

from __future__ import annotations

import hashlib
import uuid
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from mprc.sim.binding import PlantState
from mprc.deploy.export_c import _num
from mprc.deploy.fmu.parameters import Assignment, Tunable
from mprc.deploy.fmu.variables import Variable

__all__ = ["Sources", "core_sources", "model_header", "wrapper_sources", "C_FILES", "STRUCT"]

#: the core's C files each unit compiles (core/control/src, core/sim/src), and the wrapper's (mprc/deploy/fmu/c)
C_FILES = {
    "controller": (["pi.c", "eso.c", "rc.c", "resonator.c", "servo.c"], ["model_controller.c"]),
    "plant": (["plant.c"], ["model_plant.c"]),
    "closed-loop": (["pi.c", "eso.c", "rc.c", "resonator.c", "servo.c", "plant.c", "sim.c"], ["model_closed_loop.c"]),
}
#: the C struct the tunable parameters are written into, per unit
STRUCT = {"controller": "mprc_servo_params", "plant": "mprc_plant_params", "closed-loop": "mprc_sim_config"}
_CAUSALITY = {("input", "continuous"): "MPRC_FMU_INPUT", ("output", "continuous"): "MPRC_FMU_OUTPUT",
              ("output", "discrete"): "MPRC_FMU_OUTPUT", ("parameter", "tunable"): "MPRC_FMU_TUNABLE",
              ("parameter", "fixed"): "MPRC_FMU_FIXED"}
_CTYPE = {"c_double": "double", "c_float": "float"}


@dataclass
class Sources:
    """An FMU's C sources: ``files`` maps a path under sources/ to its text; ``compile`` lists the .c files."""

    files: dict[str, str]
    compile: list[str]


def core_roots() -> tuple[Path, ...]:
    """The folders of the core's C sources, each with ``include/mprc/*.h`` and ``src/*.c``: the copy
    installed with the package (mprc/_csrc), else the repository's core/control and core/sim."""
    installed = Path(str(resources.files("mprc"))) / "_csrc"
    if (installed / "src" / "servo.c").is_file():
        return (installed,)
    core = Path(__file__).resolve().parents[4] / "core"
    return core / "control", core / "sim"


def core_sources(kind: str) -> dict[str, str]:
    """The core files ``kind`` needs: every header (mprc/*.h) and its .c files."""
    roots = core_roots()
    files = {f"mprc/{h.name}": h.read_text() for root in roots for h in sorted((root / "include" / "mprc").glob("*.h"))}
    files.update({name: next(root / "src" / name for root in roots if (root / "src" / name).is_file()).read_text()
                  for name in C_FILES[kind][0]})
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


def model_header(kind: str, variables: list[Variable], tunables: list[Tunable], assignments: list[Assignment],
                 ctypes_of: dict[str, str], settings: dict[str, float | int], has_clocks: bool,
                 design: str = "mprc_design") -> tuple[str, str]:
    """``mprc_fmu_model.h`` and the instantiation token it holds.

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
    lines = [
        f"/* mprc_fmu_model.h: the variables and the design of this {kind} FMU. Generated by mprc export-fmu:",
        " * do not edit. Value reference = index in v[]. */",
        "#ifndef MPRC_FMU_MODEL_H",
        "#define MPRC_FMU_MODEL_H",
        "",
    ]
    if kind != "plant":  # the controller's design, as export-c writes it
        lines.append(f'#include "{design}.h"')
    if kind != "controller":  # the plant and the kernel's settings
        lines.append(f'#include "{design}_testbench.h"')
    lines.append("")
    body = [f"#define MPRC_FMU_N_VARS {len(variables)}", f"#define MPRC_FMU_HAS_CLOCKS {int(has_clocks)}"]
    body += [f"#define MPRC_FMU_{k} {_num(v) if isinstance(v, float) else v}" for k, v in settings.items()]
    body += [f"#define MPRC_FMU_SERVO_PARAMS {design}_params", f"#define MPRC_FMU_PLANT_PARAMS {design}_plant",
             f"#define MPRC_FMU_SIM_SETTINGS(c) {design}_sim_settings(c)", ""]
    body += [f"#define {v.macro} {i} /* {v.name} */" for i, v in enumerate(variables)]
    states = [name for name, _ in PlantState._fields_]
    if f"initial.{states[0]}" in vr_of:
        body.append("#define MPRC_FMU_INITIAL_STATE(x, v) do { " + " ".join(
            f"(x).{s} = (v)[{vr_of['initial.' + s]}];" for s in states) + " } while (0)")
    if states[0] in vr_of:
        body.append("#define MPRC_FMU_STATE_OUTPUTS(x, v) do { " + " ".join(
            f"(v)[{vr_of[s]}] = (x).{s};" for s in states) + " } while (0)")
    body += ["", "static const double mprc_fmu_start[MPRC_FMU_N_VARS] = {"]
    body += [f"    {_num(v.start if v.start is not None else 0.0)}, /* {v.name} */" for v in variables]
    body += ["};", "", "static const unsigned char mprc_fmu_causality[MPRC_FMU_N_VARS] = {"]
    body += [f"    {_CAUSALITY[v.causality, v.variability]}, /* {v.name} */" for v in variables]
    body += ["};", "",
             f"/* the tunable parameters into the {STRUCT[kind]}: each field the configuration key moves, as",
             " * mprc.sim.kernel computes it (found by perturbation, mprc.deploy.fmu.parameters) */",
             f"static void mprc_fmu_apply({STRUCT[kind]} *c, const double *v)", "{"]
    if not assignments:
        body.append("    (void)c;\n    (void)v;")
    for a in assignments:
        ctype = _CTYPE[ctypes_of[a.path]]
        keys = ", ".join(tunables[k].key for k in a.keys)
        body.append(f"    c->{a.path} = ({ctype})({_expr(a, tunables, vrs)}); /* {keys} */")
    body += ["}", ""]
    text = "\n".join(body)
    token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "mprc-fmu:" + hashlib.sha256(text.encode()).hexdigest())) + "}"
    lines += [f'#define MPRC_FMU_TOKEN "{token}"', text, "#endif", ""]
    return "\n".join(lines), token
