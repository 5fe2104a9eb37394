"""One declaration of the C and Python boundary.

The C core describes the structs the binding mirrors (every field's offset and size) and the
constants it shares (channels, status codes, fault bits, enums, capacities) in tables
(core/sim/include/mprc/layout.h); mprc.sim.binding checks its mirrors against them at every load, in both
precisions. These tests show the check rejects a wrong mirror, and hold the other hand-kept copies
of the servo parameter fields (the twin, the C export, the fuzz harness) to the C table.
"""

import ctypes as C
import re
from pathlib import Path

import pytest

from mprc import core_tables as ctables
from mprc.sim import binding
from mprc.sim.binding import CHANNELS, FAULTS, STATUS, Core, LayoutError, core, layout_problems
from mprc.config import preset
from mprc.deploy.export_c import design_header
from mprc.sim.kernel import STATUS as KERNEL_STATUS
from mprc.sim.result import _FAULTS
from mprc.controllers.params import ServoParams as TwinServoParams

ROOT = Path(__file__).resolve().parents[1]
PRECISIONS = ("double", "float")
#: fields the twin holds in its own form: C name -> twin name
TWIN_NAMES = {
    "resonator": "resonators",
    "n_resonators": "schedules",
}  # the bank's rows, and their schedules by name


def c_fields(k: Core, struct: str) -> list[str]:
    """The C table's fields of ``struct`` in offset order."""
    rows = k.layout[struct]
    return sorted((f for f in rows if f is not None), key=lambda f: rows[f][0])


@pytest.mark.parametrize("precision", PRECISIONS)
def test_every_mirror_matches_the_c_table_field_by_field(precision):
    k = core(precision)
    assert layout_problems(k.layout, k.mirrors()) == []
    for struct, mirror in k.mirrors().items():  # both ways: no field only in C or only in Python
        assert [f[0] for f in mirror._fields_] == c_fields(k, struct), struct
    # every C struct with fields in the table is mirrored; mprc_servo and mprc_sim are opaque buffers
    assert {s for s, rows in k.layout.items() if set(rows) - {None}} == set(k.mirrors())
    assert k.layout["mprc_servo"][None][1] == k.lib.mprc_servo_size()
    assert k.layout["mprc_sim"][None][1] == k.lib.mprc_sim_size()
    assert not k.lib.mprc_layout(k.lib.mprc_layout_count()) and not k.lib.mprc_constant_at(
        k.lib.mprc_constant_count()
    )


def test_the_simulation_switches_are_named_for_the_compensation_they_switch():
    """The C config's switch times hold for every method's compensation (resonators, repetitive
    controllers, feedforward, ESO), as the scenario's fields they come from."""
    fields = c_fields(core("double"), "mprc_sim_config")
    switches = fields.index("current_compensation_on_s")
    assert fields[switches : switches + 2] == ["current_compensation_on_s", "speed_compensation_on_s"]
    header = (ROOT / "core/sim/include/mprc/sim.h").read_text()
    assert "resonators switch on" not in header


def test_the_two_precisions_differ_where_mprc_real_is():
    d, f = core("double").layout, core("float").layout
    assert d["mprc_plant_params"] == f["mprc_plant_params"]  # the plant is double in both
    assert d["mprc_servo_params"]["ts_speed_s"] == (8, 8) and f["mprc_servo_params"]["ts_speed_s"] == (4, 4)


def _servo_params(real, swap=None, drop=None, extra=None, retype=None):
    """ServoParams of ``core`` with two fields swapped, one dropped, one added or one retyped."""
    fields = list(core("double" if real is C.c_double else "float").ServoParams._fields_)
    names = [f[0] for f in fields]
    if swap:
        i, j = names.index(swap[0]), names.index(swap[1])
        fields[i], fields[j] = fields[j], fields[i]
    if drop:
        del fields[names.index(drop)]
    if extra:
        fields.insert(names.index("current_form"), (extra, real))
    if retype:
        fields[names.index(retype[0])] = retype
    return type("BadServoParams", (C.Structure,), {"_fields_": fields})


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize(
    "change, expected",
    [
        (
            dict(swap=("kp_speed_As_per_rad", "ki_speed_A_per_rad")),
            "mprc_servo_params.kp_speed_As_per_rad is at offset",
        ),
        (dict(swap=("current_form", "speed_form")), "mprc_servo_params.current_form is at offset"),
        (dict(drop="hold_decay_s"), "mprc_servo_params.hold_decay_s is in C, not in the Python mirror"),
        (dict(extra="eps_extra"), "mprc_servo_params.eps_extra is in the Python mirror, not in C"),
        (dict(retype=("n_resonators", C.c_uint8)), "mprc_servo_params.n_resonators is at offset"),
    ],
)
def test_a_wrong_mirror_is_rejected_naming_struct_and_field(precision, change, expected):
    k = core(precision)
    bad = _servo_params(k.real, **change)
    problems = layout_problems(k.layout, {**k.mirrors(), "mprc_servo_params": bad})
    assert problems and any(p.startswith(expected) for p in problems), problems


def test_the_load_check_raises_on_a_wrong_mirror(monkeypatch):
    k = Core("double")
    bad = _servo_params(C.c_double, swap=("pole_pairs", "hold_decay_s"))
    good = k.mirrors()
    monkeypatch.setattr(Core, "mirrors", lambda self: {**good, "mprc_servo_params": bad})
    with pytest.raises(
        LayoutError,
        match=r"libmprc_core_f64.*mprc_servo_params\.pole_pairs is at offset 64 with size "
        r"8 in C, at offset 72 with size 8 in the Python mirror",
    ):
        k._check_layout()
    # a mirror the table does not describe, and a C struct left without a mirror
    assert "mprc_plant_params has no Python mirror" in layout_problems(k.layout, {"mprc_other": bad})
    assert "mprc_other is not in the C layout table" in layout_problems(k.layout, {"mprc_other": bad})


@pytest.mark.parametrize("precision", PRECISIONS)
def test_channels_status_faults_and_enums_are_those_of_c(precision, monkeypatch):
    k = core(precision)
    assert k.constants["channel"] == {name: i for i, (name, _, _) in enumerate(CHANNELS)}
    assert {v: n for n, v in k.constants["status"].items() if v} == {
        code: n for code, (n, _) in STATUS.items()
    }
    assert {v: n for n, v in k.constants["fault"].items()} == {bit: n for bit, (n, _) in FAULTS.items()}
    assert KERNEL_STATUS == {code: text for code, (_, text) in STATUS.items()}
    assert _FAULTS == {bit: text for bit, (_, text) in FAULTS.items()}
    assert binding._constant_problems(k.constants) == []
    # a channel renamed, or two channels swapped, in Python is caught
    swapped = list(CHANNELS)
    swapped[1], swapped[2] = swapped[2], swapped[1]
    monkeypatch.setattr(binding, "CHANNELS", tuple(swapped))
    assert binding._constant_problems(k.constants) == [
        "channel omega_rad_s is 1 in C, 2 in Python",
        "channel theta_rad is 2 in C, 1 in Python",
    ]
    monkeypatch.setattr(binding, "FAULTS", {**FAULTS, 8: ("MPRC_FAULT_NEW", "new")})
    assert "fault MPRC_FAULT_NEW is missing in C, 8 in Python" in binding._constant_problems(k.constants)


def test_twin_servo_params_has_every_c_field():
    # (n_rc: the twin's rc tuple holds the rows and their count)
    names = [TWIN_NAMES.get(f, f) for f in c_fields(core(), "mprc_servo_params") if f != "n_rc"]
    assert sorted(names) == sorted(TwinServoParams.__dataclass_fields__)


def designators(c_init: str) -> list[tuple[str, ...]]:
    """The designators of the C initializer that ``c_init`` opens (its first ``{`` to the matching
    ``}``, comments left out), in order, each as its path of enclosing designators:
    ``{.a = 1, .b = {{.c = 2}, {.c = 3}}}`` -> a, b, (b, c), (b, c): an array element's braces add none."""
    text = re.sub(r"/\*.*?\*/", "", c_init, flags=re.S)
    stack, pending, out = [], None, []
    for token in re.finditer(r"\.(\w+)\s*=(?!=)|[{}]", text):
        if token[1]:
            out.append((*filter(None, stack), token[1]))
            pending = token[1]
        elif token[0] == "{":
            stack.append(pending)
            pending = None
        else:
            stack.pop()
            pending = None
            if not stack:
                break
    return out


def test_the_exported_header_sets_every_c_field():
    header = design_header(preset("corrected"))
    paths = designators(header[header.index("_params = {") :])
    assert sorted(p[0] for p in paths if len(p) == 1) == sorted(c_fields(core(), "mprc_servo_params"))
    rows = [p[1] for p in paths if len(p) == 2 and p[0] == "resonator"]
    assert rows == c_fields(core(), "mprc_resonator_def") * 4
    schedules = [p[2] for p in paths if len(p) == 3 and p[:2] == ("resonator", "schedule")]
    assert schedules == c_fields(core(), "mprc_schedule") * 4


def test_the_fuzz_harness_draws_every_c_field():
    src = (ROOT / "core" / "fuzz" / "fuzz_servo.c").read_text()
    body = src[src.index("static void draw_params") : src.index("int LLVMFuzzerTestOneInput")]
    drawn = set(re.findall(r"\bp->(\w+)\s*=", body))
    assert drawn | {"resonator", "rc"} == set(c_fields(core(), "mprc_servo_params"))
    assert "p->rc[i] = rd;" in body
    assert set(re.findall(r"\beo\.(\w+)(?:\[\w+\]\.\w+)?\s*=", body)) == set(
        c_fields(core(), "mprc_eso_params")
    )
    assert set(re.findall(r"\beo\.harmonic\[\w+\]\.(\w+)\s*=", body)) == set(
        c_fields(core(), "mprc_eso_harmonic")
    )
    assert set(re.findall(r"\brd\.(\w+)\s*=", body)) == set(c_fields(core(), "mprc_rc_def"))
    assert set(re.findall(r"\bfd\.(\w+)(?:\[\w+\])?\s*=", body)) == set(c_fields(core(), "mprc_ff_def"))
    assert set(re.findall(r"\bd->(\w+)\s*=", body)) | {"schedule"} == set(
        c_fields(core(), "mprc_resonator_def")
    )
    sched = src[src.index("static void draw_schedule") : src.index("static void draw_params")]
    assert set(re.findall(r"\bsc->(\w+)(?:\[\w+\])?\s*=", sched)) == set(c_fields(core(), "mprc_schedule"))


def header_structs() -> dict[str, list[tuple[str, str, tuple[str, ...]]]]:
    """Every ``typedef struct {...} name;`` of core/*/include/mprc/*.h: name -> its fields in order,
    each (field, C type, array dimensions as written)."""
    structs = {}
    for header in sorted((ROOT / "core").glob("*/include/mprc/*.h")):
        text = re.sub(r"/\*.*?\*/", "", header.read_text(), flags=re.S)
        for body, name in re.findall(r"typedef struct\s*\{(.*?)\}\s*(\w+)\s*;", text, re.S):
            fields = []
            for decl in body.split(";"):
                if decl.strip():
                    first, *rest = decl.split(",")
                    ctype, first = first.strip().rsplit(None, 1)
                    for d in [first, *rest]:  # pointers (layout.h's own tables) keep the * in the type
                        stars, field = re.match(r"\s*(\**)\s*(\w+)", d).groups()
                        fields.append(
                            (field, " ".join(ctype.split()) + stars, tuple(re.findall(r"\[(\w+)\]", d)))
                        )
            structs[name] = fields
    return structs


@pytest.mark.parametrize("precision", PRECISIONS)
def test_the_c_table_lists_every_field_the_headers_declare(precision):
    # a field added to a header and not to core/sim/src/layout.c (nor to the mirror) would otherwise
    # pass the load check when it fits in padding: the struct's size would not change
    structs, k = header_structs(), core(precision)
    assert structs["mprc_servo_params"][:2] == [
        ("ts_current_s", "mprc_real", ()),
        ("ts_speed_s", "mprc_real", ()),
    ]
    assert structs["mprc_plant_params"][2:4] == [("L_d_H", "double", ()), ("L_q_H", "double", ())]
    for name in k.layout:
        if set(k.layout[name]) - {None}:
            assert c_fields(k, name) == [f for f, _, _ in structs[name]], name
    assert {"mprc_plant_params", "mprc_servo_params", "mprc_sim_config"} <= set(structs)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_every_mirror_field_has_the_type_the_header_declares(precision):
    # offsets and sizes depend on the compiler, its flags and the precision, so they are checked at
    # load; the types are in the source, so this test reads them from the headers: an int where C
    # has a float of the same size (the float build) would pass the offsets
    k = core(precision)
    mirrors = k.mirrors()
    scalar = {
        "double": C.c_double,
        "mprc_real": k.real,
        "int": C.c_int,
        "uint32_t": C.c_uint32,
        "bool": C.c_bool,
        "mprc_pi_form": C.c_int,
        "mprc_loop": C.c_int,
        "mprc_angle": C.c_int,
        "mprc_low_speed": C.c_int,
        "mprc_speed_chain": C.c_int,
        "mprc_excitation_kind": C.c_int,
        "mprc_injection": C.c_int,
        "unsigned": C.c_uint,
    }  # an enum: int
    capacity = k.constants["capacity"]
    for struct, fields in header_structs().items():
        if struct not in mirrors:
            continue
        for field, ctype, dims in fields:
            want = mirrors.get(ctype) or scalar[ctype]
            for dim in reversed(dims):
                want = want * (int(dim) if dim.isdigit() else capacity[dim])
            got = dict(mirrors[struct]._fields_)[field]
            assert _same_type(got, want), (
                f"{struct}.{field}: {ctype}{''.join(f'[{d}]' for d in dims)} in C, {got}"
            )


def test_the_binding_reads_the_tables_with_their_own_layout():
    # mprc_field_layout, mprc_constant and mprc_prototype (layout.h) are read before anything can be
    # checked: their mirrors are held to the header here
    types = {"const char*": C.c_char_p, "size_t": C.c_size_t, "long": C.c_long, "bool": C.c_bool}
    structs = header_structs()
    for struct, mirror in (
        ("mprc_field_layout", ctables._FieldLayout),
        ("mprc_constant", ctables._Constant),
        ("mprc_prototype", ctables._Prototype),
    ):
        assert [(f, types[t]) for f, t, _ in structs[struct]] == mirror._fields_, struct


def _same_type(a, b) -> bool:
    if issubclass(a, C.Array) and issubclass(b, C.Array):
        return a._length_ == b._length_ and _same_type(a._type_, b._type_)
    return a is b
