"""`mprc export-c`, and what is deployed is what is tested.

The exported header is compiled with the standalone library (core/ built and installed by
CMake, not the Python extension) and run in closed loop against the simulated plant for the
paper's case 2 (1 rad/s, rotor at 10000 rpm, MPRC on at 0.25 s, 1.5 s, preset corrected). The
true speed must equal `mprc.simulate` of the same design: to the bit in double; in float, to
the bit against the simulator's float build (whose suppression tests/test_mprc.py checks in both
precisions) and within FLOAT_TOL_RAD_S of the double design.
The test bench's plant and kernel are compiled once per precision (`bench`), the corrected preset
exported once for the session (tests/conftest.py's `exported_design`).
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import mprc
import mprc.analysis.auto_schedule
import mprc.deploy.export_c
import mprc.errors
from mprc.cli import main as cli
from mprc.config import preset
from mprc.deploy.export_c import design_header, export_c, write_testbench
from mprc.controllers.from_config import controller_params
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.config.schedules import Schedule, paper_schedule, save_schedules
from mprc.config.bank import names
from systools import compiler

RESONATORS = names(preset("paper"))

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
ROTOR = 10000 * RPM
CASE_2 = Scenario(
    duration_s=1.5,
    rotor_speed=Profile.constant(ROTOR),
    speed_compensation_on_s=0.25,
    current_compensation_on_s=0.25,
)
#: float build against the double design, max |omega_float - omega_double| over the run [rad/s]
#: (measured 1.06e-7: float32 round-off of the controller, held by the loop; the ripple is ~1e-4)
FLOAT_TOL_RAD_S = 3e-7
CHANNELS = ("t_s", "omega_rad_s", "theta_rad", "i_d_A", "i_q_A", "u_d_V", "u_q_V", "i_q_ref_A")
SERVO_FIELDS = (
    "ts_current_s",
    "ts_speed_s",
    "kp_current_V_per_A",
    "ki_current_V_per_As",
    "kp_speed_As_per_rad",
    "ki_speed_A_per_rad",
    "v_max_V",
    "iq_max_A",
    "pole_pairs",
    "hold_decay_s",
    "current_form",
    "speed_form",
    "n_resonators",
    "resonator",
)


def run(*cmd, **kw):
    result = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert result.returncode == 0, f"{' '.join(map(str, cmd))}\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def libraries(core_build):
    """The standalone controller library, built and installed by CMake (tests/conftest.py), for double and float."""
    return {precision: core_build("gcc", precision).prefix for precision in ("double", "float")}


#: the test bench's compile flags, for its own testbench.c and for its plant and kernel (core/sim/src)
BENCH_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra")


@pytest.fixture(scope="module")
def bench(libraries, tmp_path_factory):
    """``bench(precision)`` -> (include folder, objects): the test bench's plant and kernel (not deployed:
    core/sim's plant.c and sim.c, their headers copied beside) compiled once per precision against the
    installed library's headers."""
    folder = tmp_path_factory.mktemp("bench")
    include = folder / "bench-include"
    (include / "mprc").mkdir(parents=True)
    for h in ("sim.h", "plant.h"):
        shutil.copy(CORE / "sim" / "include" / "mprc" / h, include / "mprc" / h)
    objects = {}

    def get(precision: str):
        if precision not in objects:
            objects[precision] = []
            for src in ("plant.c", "sim.c"):
                obj = folder / f"{Path(src).stem}_{precision}.o"
                run(
                    "cc",
                    *BENCH_FLAGS,
                    *(["-DMPRC_USE_FLOAT"] if precision == "float" else []),
                    "-I",
                    include,
                    "-I",
                    libraries[precision] / "include",
                    "-c",
                    CORE / "sim" / "src" / src,
                    "-o",
                    obj,
                )
                objects[precision].append(obj)
        return include, objects[precision]

    return get


def build_testbench(folder: Path, prefix: Path, precision: str, bench) -> Path:
    """The test bench in ``folder`` (the exported design and `write_testbench`'s testbench.c) compiled
    against ``prefix``'s library, with the plant and the kernel of ``bench(precision)``."""
    include, objects = bench(precision)
    exe = folder / "testbench"
    run(
        "cc",
        *BENCH_FLAGS,
        *(["-DMPRC_USE_FLOAT"] if precision == "float" else []),
        "-I",
        folder,
        "-I",
        include,
        "-I",
        prefix / "include",
        folder / "testbench.c",
        *objects,
        "-L",
        prefix / "lib",
        "-lmprc_control",
        "-lm",
        "-o",
        exe,
    )
    return exe


def run_testbench(exe: Path, cfg, scenario) -> dict:
    ti = cfg.T_current_s
    n = int(round(scenario.duration_s / ti))
    t = np.arange(n + 1) * ti
    inp, out = exe.parent / "input.bin", exe.parent / "output.bin"
    with open(inp, "wb") as f:
        np.array([n], dtype=np.int64).tofile(f)
        np.asarray(scenario.speed_ref(t[:n]), dtype=np.float64).tofile(f)
        np.asarray(scenario.rotor_speed(t), dtype=np.float64).tofile(f)
    run(exe, inp, out)
    raw = out.read_bytes()
    ran, rec = np.frombuffer(raw[:16], np.int64)
    fault, status = np.frombuffer(raw[16:24], np.uint32)
    assert (ran, rec, fault, status) == (n, n, 0, 0)
    data = np.frombuffer(raw[24:], np.float64).reshape(-1, rec)
    return {name: data[i] for i, name in enumerate(CHANNELS)}


@pytest.fixture(scope="module")
def case_2(libraries, bench, exported_design, tmp_path_factory):
    """Case 2 run by the exported design (C, standalone; `export_c` of the corrected preset, once for the
    session: tests/conftest.py) and by mprc.simulate, in both precisions."""
    cfg = preset("corrected")
    runs = {}
    for precision in ("double", "float"):
        folder = tmp_path_factory.mktemp(f"export-{precision}")
        shutil.copytree(exported_design, folder, dirs_exist_ok=True)
        write_testbench(cfg, CASE_2, folder)
        exe = build_testbench(folder, libraries[precision], precision, bench)
        runs[("c", precision)] = run_testbench(exe, cfg, CASE_2)
        runs[("python", precision)] = mprc.simulate(cfg, CASE_2, precision=precision)
    runs["pi"] = mprc.simulate(cfg, Scenario(duration_s=1.5, rotor_speed=Profile.constant(ROTOR)))
    return runs


def test_exported_double_build_reproduces_the_python_case_2_run_to_the_bit(case_2):
    c, py = case_2[("c", "double")], case_2[("python", "double")]
    for name in CHANNELS:
        diff = np.max(np.abs(c[name] - py[name]))
        assert diff < 1e-9 and np.array_equal(c[name], py[name]), (name, diff)
    pi = case_2["pi"]
    # it is the suppressed run: the speed ripple of the second half is a fraction of PI's
    assert np.ptp(c["omega_rad_s"][c["t_s"] > 0.75]) < 0.25 * np.ptp(pi["omega_rad_s"][pi.t_s > 0.75])


def test_exported_float_build_matches_the_simulator_and_the_double_design(case_2):
    c, py32, py64 = case_2[("c", "float")], case_2[("python", "float")], case_2[("python", "double")]
    for name in CHANNELS:  # the same float code as the simulator's float build
        assert np.array_equal(c[name], py32[name]), name
    diff = np.max(np.abs(c["omega_rad_s"] - py64["omega_rad_s"]))
    print(f"\nfloat build vs double design: max |d omega| = {diff:.3g} rad/s (tolerance {FLOAT_TOL_RAD_S:g})")
    assert 0 < diff < FLOAT_TOL_RAD_S


def test_exported_48_point_interpolated_schedules_reproduce_the_simulation(libraries, bench, tmp_path):
    """Full-size interpolated tables (the form automatic schedules take) survive the export."""
    cfg = preset("corrected")
    w = np.concatenate([[0.0], np.geomspace(5.0, 1500.0, 47)])
    schedules = {
        name: Schedule(
            tuple(w * (2 if name == "current_elec_12" else 1)),
            tuple(-1.5 + 1.4 * np.tanh(w / 400.0) + 0.01 * i),
            interpolate=True,
        )
        for i, name in enumerate(RESONATORS)
    }
    scenario = Scenario(
        duration_s=0.4,
        speed_ref=Profile.ramps([(0, 0.5), (0.4, 3.0)]),
        rotor_speed=Profile.ramps([(0, 300.0), (0.4, 1000.0)]),
        speed_compensation_on_s=0.05,
        current_compensation_on_s=0.05,
    )
    export_c(cfg, tmp_path, schedules, origin="tests/test_export_c.py")
    write_testbench(cfg, scenario, tmp_path)
    header = (tmp_path / "mprc_design.h").read_text()
    assert header.count(".n = 48,") == 4 and header.count(".interpolate = 1,") == 4
    exe = build_testbench(tmp_path, libraries["double"], "double", bench)
    c, py = run_testbench(exe, cfg, scenario), mprc.simulate(cfg, scenario, schedules)
    for name in CHANNELS:
        assert np.array_equal(c[name], py[name]), name


@pytest.mark.parametrize("current_form,speed_form", [("tustin", "forward"), ("forward", "tustin")])
def test_exported_pi_forms_reproduce_the_simulation_to_the_bit(
    libraries, bench, tmp_path, monkeypatch, current_form, speed_form
):
    """The PI forms survive the export: the header names them and the run equals mprc.simulate."""
    cfg = preset("corrected").replace({"current.form": current_form, "speed.form": speed_form})
    scenario = Scenario(
        duration_s=0.3,
        speed_ref=Profile.ramps([(0, 0.5), (0.3, 1.5)]),
        rotor_speed=Profile.constant(ROTOR),
        speed_compensation_on_s=0.05,
        current_compensation_on_s=0.05,
    )
    # the envelope guard follows the forms: forward Euler in either loop leaves eps_Omega = 0.2
    # unstable somewhere in the envelope (tests/test_pi_forms.py), so the export must be forced. The two
    # exports of this one design make one envelope scan (0.46 CPU-s), which both see
    scan = mprc.deploy.export_c.envelope_scan
    scans = []

    def scan_once(*args, **kwargs):
        if not scans:
            scans.append(scan(*args, **kwargs))
        return scans[0]

    monkeypatch.setattr(mprc.deploy.export_c, "envelope_scan", scan_once)
    with pytest.raises(mprc.errors.InputError, match="unstable in its envelope"):
        export_c(cfg, tmp_path / "refused", origin="tests/test_export_c.py")
    export_c(cfg, tmp_path, origin="tests/test_export_c.py", allow_unstable=True)
    assert (
        len(scans) == 1
        and not scans[0].stable
        and "_ENVELOPE_STABLE 0 " in (tmp_path / "mprc_design.h").read_text()
    )
    write_testbench(cfg, scenario, tmp_path)
    exe = build_testbench(tmp_path, libraries["double"], "double", bench)
    header = (tmp_path / "mprc_design.h").read_text()
    assert f".current_form = MPRC_PI_{current_form.upper()}," in header
    assert f".speed_form = MPRC_PI_{speed_form.upper()}," in header
    c, py = run_testbench(exe, cfg, scenario), mprc.simulate(cfg, scenario)
    for name in CHANNELS:
        assert np.array_equal(c[name], py[name]), name
    default = mprc.simulate(preset("corrected"), scenario)
    assert not np.array_equal(default["i_q_ref_A"], py["i_q_ref_A"])  # the forms did act


# ---- the generated files ------------------------------------------------------------------------


def test_cli_writes_the_header_and_main_with_every_value_and_its_source(tmp_path):
    assert cli(["export-c", "--preset", "corrected", "--out", str(tmp_path)]) == 0
    header = (tmp_path / "mprc_design.h").read_text()
    assert (tmp_path / "main.c").is_file()
    for field in SERVO_FIELDS:
        assert re.search(rf"^\s*\.{field} = ", header, re.M), field
    # every field initializer is preceded by its comment
    lines = header.splitlines()
    for i, line in enumerate(lines):
        if re.match(r"^    \.\w+ = ", line) and not line.startswith("    .resonator"):
            assert lines[i - 1].rstrip().endswith("*/"), line
    assert "current.K_p_V_per_A = 38: K_qp = K_dp, current PI proportional gain [V/A] (Table 2)" in header
    assert "mprc.eps_Omega = 0.2 [set by this design; the paper preset has 0.6]" in " ".join(
        line.strip(" /*") for line in header.splitlines()
    )  # the comments' text, unwrapped
    assert "derived: inverter.V_dc_V / sqrt(3)" in header
    assert "paper eq. (36)" in header and "paper eq. (34)" in header
    assert "preset corrected" in header
    # the values are the design's, exactly (shortest round-trip decimals)
    p = controller_params(preset("corrected"))
    assert f".v_max_V = MPRC_DESIGN_R({p.v_max_V!r})," in header
    assert f".ts_current_s = MPRC_DESIGN_R({p.ts_current_s!r})," in header


@pytest.fixture(scope="module")
def example_designs(exported_design, tmp_path_factory):
    """The two designs the example is compiled from: {name: folder}. mprc_design is the corrected preset's
    (tests/conftest.py's session export), gimbal_b the paper's gains (unstable at 910-955 rad/s, exported
    with allow_unstable) with a 3-tick speed delay, for the example's delayed branch too."""
    gimbal_b = tmp_path_factory.mktemp("gimbal_b")
    export_c(
        preset("paper").replace({"sampling.speed_delay_ticks": 3}),
        gimbal_b,
        name="gimbal_b",
        allow_unstable=True,
    )
    return {"mprc_design": exported_design, "gimbal_b": gimbal_b}


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
def test_exported_files_compile_cleanly_and_the_example_runs(
    libraries, example_designs, tmp_path, cc, use_float
):
    cc = compiler(cc)
    prefix = libraries["float" if use_float else "double"]
    for name, out in example_designs.items():
        exe = tmp_path / f"example_{name}"
        run(
            cc,
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Wconversion",
            "-Wshadow",
            "-Wpedantic",
            "-Wdouble-promotion",
            "-Werror",
            "-O2",
            *(["-DMPRC_USE_FLOAT"] if use_float else []),
            "-DMPRC_EXAMPLE_HOST",
            "-I",
            out,
            "-I",
            prefix / "include",
            out / "main.c",
            "-L",
            prefix / "lib",
            "-lmprc_control",
            "-lm",
            "-o",
            exe,
        )
        assert "resonators on, faults 0" in run(exe).stdout


@pytest.mark.parametrize("design_float", [False, True], ids=["double-design", "float-design"])
def test_a_design_built_for_the_other_precision_fails_to_link(
    libraries, exported_design, tmp_path, design_float
):
    """main.c compiled in one precision against the library of the other: an undefined reference to
    the precision's link names (MPRC_SYMBOL), never a binary that reads doubles as floats."""
    prefix = libraries["double" if design_float else "float"]
    result = subprocess.run(
        [
            "cc",
            "-std=c99",
            *(["-DMPRC_USE_FLOAT"] if design_float else []),
            "-DMPRC_EXAMPLE_HOST",
            "-I",
            str(exported_design),
            "-I",
            str(prefix / "include"),
            str(exported_design / "main.c"),
            "-L",
            str(prefix / "lib"),
            "-lmprc_control",
            "-lm",
            "-o",
            str(tmp_path / "example"),
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode != 0 and not (tmp_path / "example").exists()
    assert f"mprc_servo_init_{'f32' if design_float else 'f64'}" in result.stderr, result.stderr


def test_the_exported_files_reference_only_files_that_exist(exported_design):
    for path in (exported_design / "mprc_design.h", exported_design / "main.c"):
        names = set(re.findall(r"(?<![<\w/.-])[\w/.-]+\.(?:c|h|md)\b", path.read_text()))  # not <stdint.h>
        assert names, path
        for name in names:
            assert any(
                (folder / name).is_file() for folder in (exported_design, CORE / "control" / "include", ROOT)
            ), (path.name, name)


def test_the_docs_compile_line_builds_the_exported_main(libraries, exported_design, tmp_path):
    """docs/guide/export-c.md's line that builds firmware/main.c, run as written against the installed library
    (its /opt/mprc and firmware/ replaced by this test's folders, a copy of the session's export of the
    corrected preset), in both precisions."""
    line = next(
        x
        for x in (ROOT / "docs" / "guide" / "export-c.md").read_text().splitlines()
        if x.startswith("cc ") and "main.c" in x
    )
    for precision, prefix in libraries.items():
        folder = tmp_path / precision / "firmware"
        shutil.copytree(exported_design, folder)
        command = line.replace("/opt/mprc", str(prefix))
        run("sh", "-c", command, cwd=folder.parent)
        assert "resonators on, faults 0" in run(folder / "example").stdout


def test_schedule_file_and_its_sources(tmp_path):
    custom = {"speed_ext_1": Schedule((0.0, 500.0, 900.0), (-1.0, 0.25, 1.5), interpolate=True)}
    path = tmp_path / "sched.toml"
    save_schedules(custom, path)
    out = tmp_path / "out"
    # this made-up rotor schedule is unstable at 925 rad/s: the guard is tested in test_design_guard.py
    assert (
        cli(
            [
                "export-c",
                "--preset",
                "corrected",
                "--schedule",
                str(path),
                "--out",
                str(out),
                "--allow-unstable",
            ]
        )
        == 0
    )
    header = (out / "mprc_design.h").read_text()
    assert "speed_ext_1: schedule file sched.toml; linear between points" in header
    assert "MPRC_DESIGN_R(0.25)" in header and "paper eq. (34)" in header  # the others stay the paper's
    assert "schedule file sched.toml" in header.split("\n\n")[0]  # in the origin line too


def test_schedule_auto_exports_the_automatic_schedules(tmp_path, monkeypatch):
    """--schedule auto calls mprc.analysis.auto_schedule.auto_schedules(cfg) once (a stand-in here: the real one
    takes seconds and has tests of its own) and exports its tables with their source."""
    out = tmp_path / "out"
    calls = []

    def fake(cfg):
        calls.append(cfg)
        s = {name: paper_schedule(name, cfg["motor.pole_pairs"]) for name in RESONATORS}
        s["speed_mech_60"] = Schedule((0.0, 100.0), (-0.5, 0.125))
        return s

    monkeypatch.setattr(mprc.analysis.auto_schedule, "auto_schedules", fake)
    assert (
        cli(
            ["export-c", "--preset", "corrected", "--schedule", "auto", "--out", str(out), "--allow-unstable"]
        )
        == 0
    )  # the stand-in's speed_mech_60 phase is unstable
    header = (out / "mprc_design.h").read_text()
    assert len(calls) == 1 and calls[0] == preset("corrected")
    assert "speed_mech_60: automatic schedules" in header and "MPRC_DESIGN_R(0.125)" in header


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--name", "1bad"], "--name '1bad' is invalid"),
        (["--schedule", "missing.toml"], "does not exist"),
        (["--set", "mprc.eps_i=-1"], "mprc.eps_i"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, capsys, argv, message):
    assert cli(["export-c", "--out", str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_header_of_a_config_without_limit_or_d_axis():
    cfg = preset("paper").replace(
        {
            "inverter.limit": False,
            "resonator[1].axes": "q",
            "resonator[2].axes": "q",
            "resonator": [r for r in preset("paper")["resonator"] if r["order"] != 60],
        }
    )
    header = design_header(cfg)
    assert ".v_max_V = MPRC_DESIGN_R(0.0)," in header and "no voltage limit" in header
    assert ".n_resonators = 3," in header and header.count(".axes = MPRC_AXIS_Q,") == 2
    assert "speed_mech_60" not in header and ".loop = MPRC_LOOP_SPEED," in header
