"""The C boundary declared once: the binding builds its mirrors and its functions' types from the
library's tables (core/sim/src/layout.c), the compiler holds each row's type to the headers, the
limits the controllers enforce reach the schema and the fuzz harness by name, the capacities are a
build's choice, and every public header is also C++.
"""

import ctypes as C
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from mprc.config import BY_NAME
from mprc.config import capacities
from mprc.deploy.c_sources import CONTROL_SOURCES, SIM_SOURCES
from mprc import core_tables as ctables
from mprc.sim import binding
from mprc.sim.binding import Core, LayoutError, core, layout_problems
from systools import compiler, need

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
INCLUDES = (CORE / "control" / "include", CORE / "sim" / "include")
HEADERS = sorted(p for folder in INCLUDES for p in (folder / "mprc").glob("*.h"))
PRECISIONS = ("double", "float")


def build_core(folder: Path, *, layout_includes=INCLUDES, defines=(), use_float=False) -> ctables.Tables:
    """The host library (controllers, plant, kernel, tables) built into ``folder`` with ``defines``,
    its layout.c compiled against the headers in ``layout_includes``; loaded, with its tables."""
    gcc = compiler("gcc")
    flags = ["-O1", "-fPIC", "-ffp-contract=off", *defines, *(["-DMPRC_USE_FLOAT"] if use_float else [])]
    sources = [CORE / "control" / "src" / n for n in CONTROL_SOURCES] + [
        CORE / "sim" / "src" / n for n in SIM_SOURCES
    ]
    objects = []
    for src, std, includes in [(s, "-std=c99", INCLUDES) for s in sources] + [
        (CORE / "sim" / "src" / "layout.c", "-std=c11", layout_includes)
    ]:
        obj = folder / f"{src.stem}.o"
        subprocess.run(
            [gcc, std, *flags, *(f"-I{i}" for i in includes), "-c", str(src), "-o", str(obj)],
            check=True,
            capture_output=True,
            text=True,
        )
        objects.append(str(obj))
    lib = folder / "libmprc_test.so"
    subprocess.run(
        [gcc, "-shared", "-o", str(lib), *objects, "-lm"], check=True, capture_output=True, text=True
    )
    return ctables.read_tables(C.CDLL(str(lib)), lib)


def perturbed_headers(folder: Path, edits: dict[str, tuple[str, str]]) -> tuple[Path, Path]:
    """A copy of the public headers with ``edits`` (header name -> (text, replacement)) made."""
    dirs = []
    for include in INCLUDES:
        copy = folder / include.parent.name / "include"
        shutil.copytree(include, copy)
        dirs.append(copy)
        for name, (old, new) in edits.items():
            header = copy / "mprc" / name
            if header.is_file():
                text = header.read_text()
                assert text.count(old) == 1, (name, old)
                header.write_text(text.replace(old, new))
    return tuple(dirs)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_every_mirror_and_function_is_built_from_the_tables(precision):
    k = core(precision)
    t = ctables.tables(precision)
    assert binding.type_problems(t) == [] and layout_problems(k.layout, k.mirrors()) == []
    structs = {r.struct for r in t.fields if r.field is not None}
    assert set(k.mirrors()) == structs
    assert k.ServoParams is k.mirrors()["mprc_servo_params"] and k.SimConfig.plant is not None
    # the plant's mirrors are shared by both precisions (a SimConfig takes kernel.plant_params' struct)
    assert dict(k.SimConfig._fields_)["plant"] is binding.PlantParams
    # every function of the table is declared with the row's types, by its source name
    assert len(t.prototypes) >= 45 and set(binding.CONTROL_FUNCTIONS) < set(t.prototypes)
    init = t.prototypes["mprc_servo_init"]
    assert (init.result, init.arguments) == ("mprc_status", ("mprc_servo *", "const mprc_servo_params *"))
    assert init.symbol == ("mprc_servo_init_f64" if precision == "double" else "mprc_servo_init_f32")
    assert k.lib.mprc_servo_init.restype is C.c_int and len(k.lib.mprc_servo_init.argtypes) == 2
    assert k.lib.mprc_servo_fault.restype is C.c_uint32
    assert k.lib.mprc_rotation_of.restype is k.Rotation and k.lib.mprc_rotation_of.argtypes == [k.real]
    assert k.lib.mprc_servo_enable.argtypes[1:] == [C.c_bool, C.c_bool]
    assert k.lib.mprc_plant_torques_at.restype is binding.PlantTorques


def test_no_hand_written_mirror_or_argument_list_is_left_in_the_binding():
    src = (ROOT / "src" / "mprc" / "sim" / "binding.py").read_text()
    assert not re.search(r"_fields_ = \[\(|argtypes = \[C\.|restype = C\.|C\.POINTER\(", src)


def test_a_pointer_argument_takes_arrays_addresses_and_references_of_its_type():
    import numpy as np

    k = core()
    out = np.zeros(4)
    x = binding.PlantState(0.0, 0.0, 1.0, 0.0, 0.0)
    p = binding.PlantParams(pole_pairs=10.0, R_s_ohm=1.0, L_d_H=1e-3, L_q_H=1e-3, psi_f_Wb=0.01, J_kgm2=0.02)
    zeros = np.zeros(4)
    k.lib.mprc_plant_run(C.byref(p), x, zeros, zeros, np.zeros(5), 4, 1e-4, 1, None, None, out, None, None)
    assert out[0] != 0.0
    with pytest.raises(C.ArgumentError, match="float64"):  # an array of the wrong dtype
        k.lib.mprc_plant_run(p, x, zeros.astype(np.float32), zeros, np.zeros(5), 4, 1e-4, 1, *[None] * 5)
    with pytest.raises(C.ArgumentError, match="PlantParams"):  # a struct of the wrong type
        k.lib.mprc_plant_run(x, x, zeros, zeros, np.zeros(5), 4, 1e-4, 1, *[None] * 5)


def test_a_retyped_field_or_prototype_in_a_header_fails_the_load_naming_each(tmp_path):
    # an int swapped for a float of the same size: the offsets and sizes alone agree (the check before
    # the type codes let it pass); and one argument of a prototype changed
    headers = perturbed_headers(
        tmp_path,
        {
            "ff.h": ("    int order;", "    float order;"),
            "servo.h": (
                "void mprc_servo_enable(mprc_servo *s, bool current_on, bool speed_on);",
                "void mprc_servo_enable(mprc_servo *s, bool current_on, int speed_on);",
            ),
        },
    )
    t = build_core(tmp_path, layout_includes=headers)
    layout = {}
    for row in t.fields:
        layout.setdefault(row.struct, {})[row.field] = (row.offset, row.size)
    assert layout_problems(layout, core().mirrors()) == []  # offsets and sizes: no difference
    with pytest.raises(LayoutError) as caught:
        Core("double", t)
    message = str(caught.value)
    assert (
        "mprc_ff_def.order is not of type int in its header, as core/sim/src/layout.c declares it" in message
    )
    assert (
        "mprc_servo_enable is not void mprc_servo_enable(mprc_servo *, bool, bool) in its header, as "
        "core/sim/src/layout.c declares it"
    ) in message
    assert message.count(" is not ") == 2, message


def test_the_capacities_are_those_the_library_was_built_with(tmp_path):
    t = build_core(
        tmp_path, defines=("-DMPRC_RES_MAX=20", "-DMPRC_FF_BINS_MAX=512", "-DMPRC_SCHEDULE_MAX=64")
    )
    assert {
        k: t.constants["capacity"][k] for k in ("MPRC_RES_MAX", "MPRC_FF_BINS_MAX", "MPRC_SCHEDULE_MAX")
    } == {"MPRC_RES_MAX": 20, "MPRC_FF_BINS_MAX": 512, "MPRC_SCHEDULE_MAX": 64}
    mirrors = binding._Mirrors(t.fields, C.c_double, shared=binding._SHARED)
    servo = mirrors.struct("mprc_servo_params")
    fields = dict(servo._fields_)
    assert fields["resonator"]._length_ == 20 and dict(fields["ff"]._fields_)["table_A"]._length_ == 512
    assert dict(dict(fields["resonator"]._type_._fields_)["schedule"]._fields_)["w_rad_s"]._length_ == 64
    layout = {}
    for row in t.fields:
        layout.setdefault(row.struct, {})[row.field] = (row.offset, row.size)
    assert layout_problems(layout, mirrors.all()) == []
    # the Python side reads the installed library's (the schema bounds with them): another build's differ,
    # and loading it next to them names each
    installed = capacities.CAPACITIES["MPRC_RES_MAX"]
    with pytest.raises(LayoutError, match=rf"capacity MPRC_RES_MAX is 20 in C, {installed} in Python"):
        Core("double", t)


def test_every_capacity_can_be_set_by_the_build():
    text = "".join(h.read_text() for h in HEADERS)
    for name in capacities.CAPACITIES:
        assert re.search(rf"#ifndef {name}\n#define {name} \d+[^\n]*\n#endif", text), name


def test_the_schema_and_the_fuzz_harness_take_the_limits_from_c():
    limits = core().constants["limit"]
    assert limits == core("float").constants["limit"] == capacities.LIMITS
    assert (BY_NAME["rc.lead_samples"].lo, BY_NAME["rc.lead_samples"].hi) == (
        -limits["MPRC_RC_LEAD_MAX"],
        limits["MPRC_RC_LEAD_MAX"],
    )
    assert BY_NAME["rc.rotor_lead_samples"].hi == limits["MPRC_RC_LEAD_MAX"]
    assert BY_NAME["rc.gain"].hi == limits["MPRC_RC_GAIN_MAX"]
    assert BY_NAME["rc.order"].hi == limits["MPRC_RC_ORDER_MAX"]
    assert BY_NAME["ff.order"].hi == limits["MPRC_FF_ORDER_MAX"]
    assert (
        BY_NAME["rc.bins"].lo == limits["MPRC_RC_BINS_MIN"]
        and BY_NAME["rc.bins"].hi == capacities.RC_BINS_MAX
    )
    assert BY_NAME["eso.mechanical_orders"].hi == limits["MPRC_ESO_ORDER_MAX"]
    # the harness's check of init's rules names them, with no number of its own
    src = (CORE / "fuzz" / "fuzz_servo.c").read_text()
    body = src[src.index("static int params_valid") : src.index("static void draw_schedule")]
    for name in (
        "MPRC_RC_LEAD_MAX",
        "MPRC_RC_GAIN_MAX",
        "MPRC_RC_ORDER_MAX",
        "MPRC_FF_ORDER_MAX",
        "MPRC_ESO_ORDER_MAX",
        "MPRC_ESO_BANDWIDTH_TS_MAX",
        "MPRC_POLE_PAIRS_MAX",
    ):
        assert name in body, name
    assert not re.findall(r"\b(?:64|10000|100000|1e4|1e6|20\.0|2\.0)\b", body)


def _gxx() -> str:
    return need("g++", "g++")


@pytest.mark.parametrize("precision", PRECISIONS)
def test_every_public_header_compiles_as_cxx(precision, tmp_path):
    for header in HEADERS:
        r = subprocess.run(
            [
                _gxx(),
                "-x",
                "c++",
                "-std=c++11",
                "-fsyntax-only",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                *(["-DMPRC_USE_FLOAT"] if precision == "float" else []),
                *(f"-I{i}" for i in INCLUDES),
                "-",
            ],
            input=f'#include "mprc/{header.name}"\n',
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, (header.name, r.stderr)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_a_cxx_program_links_against_the_c_library(precision, tmp_path):
    # without the extern "C" guards, C++ would look for mangled names and the link would fail
    lib = ctables.tables(precision).path
    main = tmp_path / "main.cpp"
    main.write_text("""#include "mprc/layout.h"
#include "mprc/sim.h"
#include <cstdio>
int main() {
    mprc_pi pi;
    mprc_rc rc;
    mprc_eso eso;
    mprc_plant_state x = {0.0, 0.0, 0.0, 0.0, 0.0};
    static mprc_plant_params p;
    static mprc_servo servo;
    mprc_plant_torques t = mprc_plant_torques_at(&p, &x, 0.0);
    int ok = mprc_pi_init(&pi, 1, 1, MPRC_R(1e-3), MPRC_PI_BACKWARD) == MPRC_OK &&
             mprc_rc_init(&rc, 64, MPRC_R(0.3), 1, 1) == MPRC_OK &&
             mprc_eso_init(&eso, 100, 10, MPRC_R(1e-3)) == MPRC_OK &&
             mprc_rotation_of(0).sn == 0 && mprc_layout_count() > 0 && mprc_sim_size() > 0 && t.T_e_Nm == 0 &&
             mprc_servo_fault(&servo) == 0u;
    std::printf("%d\\n", ok);
    return ok ? 0 : 1;
}
""")
    exe = tmp_path / "main"
    r = subprocess.run(
        [
            _gxx(),
            "-std=c++11",
            "-Wall",
            "-Werror",
            *(["-DMPRC_USE_FLOAT"] if precision == "float" else []),
            *(f"-I{i}" for i in INCLUDES),
            str(main),
            str(lib),
            f"-Wl,-rpath,{lib.parent}",
            "-o",
            str(exe),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert subprocess.run([str(exe)], capture_output=True, text=True).stdout == "1\n"
