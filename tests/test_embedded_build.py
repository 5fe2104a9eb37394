"""The controller library mprc_control on its own, for embedded targets.

C99, no allocation, no recursion, only <stdint.h> <stddef.h> <stdbool.h> <math.h>; clean under
-Wall -Wextra -Wconversion -Wshadow -Werror with gcc and clang, in float and double; installed
with its headers, a CMake package and a pkg-config file that consumers can use; and its cost:
at most 250 (double) and 230 (float) instructions per 20 kHz tick for the paper's bank
(benchmarks/controller_cost.py, callgrind).
"""

import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from mprc.deploy.c_sources import CONTROL_SOURCES, SIM_SOURCES, control_sources
from systools import compiler, need

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
HEADERS = (
    "real.h",
    "enums.h",
    "pi.h",
    "eso.h",
    "rc.h",
    "ff.h",
    "resonator.h",
    "servo.h",
    "trig.h",
    "excitation.h",
)
ALLOWED_SYSTEM_HEADERS = {"stdint.h", "stddef.h", "stdbool.h", "math.h"}
#: what the library may leave to the target's libraries: the libm functions IEEE 754 rounds
#: correctly (exact) on every target, so they give the same bits everywhere (the controller computes
#: its own sin, cos, exp and expm1: mprc/trig.h), and the copies a compiler may emit for a struct
#: assignment
ALLOWED_UNDEFINED = {
    "sqrt",
    "sqrtf",
    "fabs",
    "fabsf",
    "floor",
    "floorf",
    "memcpy",
    "memset",
    "memmove",
}
STRICT = ("-Wall", "-Wextra", "-Wconversion", "-Wshadow", "-Werror")


def run(*cmd, **kw):
    result = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert result.returncode == 0, f"{' '.join(map(str, cmd))}\n{result.stdout}\n{result.stderr}"
    return result


def _cmake_sources(variable: str, folder: str) -> list[str]:
    """The file names of core/CMakeLists.txt's ``set(variable ${folder}/src/a.c ...)``."""
    text = (CORE / "CMakeLists.txt").read_text()
    m = re.search(rf"set\({variable}\s(.*?)\sCACHE", text, re.S)
    assert m, variable
    return re.findall(rf"\$\{{{folder}\}}/src/(\w+\.c)", m.group(1))


def test_the_source_lists_are_the_folders_and_cmakes():
    """mprc.deploy.c_sources declares the controller's and the simulator's C files once for Python:
    every .c file of core/control/src, of core/sim/src but the host-only layout.c, and CMake's lists."""
    assert sorted(CONTROL_SOURCES) == sorted(p.name for p in (CORE / "control" / "src").glob("*.c"))
    assert sorted(SIM_SOURCES) == sorted(
        p.name for p in (CORE / "sim" / "src").glob("*.c") if p.name != "layout.c"
    )
    assert _cmake_sources("MPRC_CONTROL_SOURCES", "MPRC_CONTROL_DIR") == list(CONTROL_SOURCES)
    assert _cmake_sources("MPRC_SIM_SOURCES", "MPRC_SIM_DIR") == list(SIM_SOURCES)
    assert control_sources(CORE) == [CORE / "control" / "src" / f for f in CONTROL_SOURCES]
    assert [p.name for p in control_sources()] == list(CONTROL_SOURCES)  # the installed copy, where it is
    assert all(p.is_file() for p in control_sources())


def test_controller_sources_include_only_the_allowed_headers():
    for path in control_sources(CORE) + [CORE / "control" / "include" / "mprc" / h for h in HEADERS]:
        text = path.read_text()
        system = set(re.findall(r"#\s*include\s*<([^>]+)>", text))
        local = set(re.findall(r'#\s*include\s*"([^"]+)"', text))
        assert system <= ALLOWED_SYSTEM_HEADERS, (path.name, system)
        assert local <= {f"mprc/{h}" for h in HEADERS}, (path.name, local)  # nothing of plant/sim


@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_mprc_control_builds_under_strict_warnings_and_installs(core_build, cc, use_float):
    built = core_build(cc, "float" if use_float else "double")  # tests/conftest.py, once per session
    prefix, log = built.prefix, built.log
    compile_lines = [line for line in log.splitlines() if " -c " in line and "servo.c" in line]
    assert compile_lines and all(flag in compile_lines[0] for flag in STRICT + ("-std=c99",)), log
    assert ("-DMPRC_USE_FLOAT" in compile_lines[0]) == use_float
    for h in HEADERS:
        assert (prefix / "include" / "mprc" / h).is_file()
    assert not (prefix / "include" / "mprc" / "sim.h").exists()  # the simulator is not deployed
    lib = prefix / "lib" / "libmprc_control.a"
    assert (prefix / "lib" / "cmake" / "mprc" / "mprc-config.cmake").is_file()
    assert (prefix / "lib" / "cmake" / "mprc" / "mprc-config-version.cmake").is_file()
    pc = (prefix / "lib" / "pkgconfig" / "mprc.pc").read_text()
    assert ("-DMPRC_USE_FLOAT" in pc) == use_float
    # no allocation, no I/O, no clock: the only external symbols are libm's (and memcpy's kin)
    nm = run("nm", "-u", lib).stdout
    undefined = {line.split()[-1] for line in nm.splitlines() if line.strip() and not line.endswith(":")}
    defined = {
        line.split()[-1]
        for line in run("nm", "--defined-only", lib).stdout.splitlines()
        if re.match(r"^[0-9a-f]+ [TDRB] ", line)
    }
    assert undefined - defined <= ALLOWED_UNDEFINED, undefined - defined


@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
def test_the_host_sources_compile_with_clang(use_float):
    """The simulator, the binding tables and the C unit tests (core/sim, core/tests) compile with clang
    at CMake's flags for them: the session's clang builds (tests/conftest.py) build mprc_control alone;
    the gcc builds build and run these."""
    sources = [CORE / "sim" / "src" / f for f in (*SIM_SOURCES, "layout.c")] + [
        CORE / "tests" / "test_core.c"
    ]
    run(
        compiler("clang"),
        "-std=c99",
        "-fsyntax-only",
        "-Wall",
        "-Wextra",
        "-ffp-contract=off",
        *(["-DMPRC_USE_FLOAT"] if use_float else []),
        "-I",
        CORE / "control" / "include",
        "-I",
        CORE / "sim" / "include",
        *sources,
    )


@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
def test_installed_package_serves_cmake_and_pkg_config_consumers(
    core_build, exported_design, tmp_path, use_float
):
    prefix = core_build("gcc", "float" if use_float else "double").prefix
    design = exported_design  # export_c(preset("corrected"), ...), once for the session (tests/conftest.py)
    consumer = tmp_path / "consumer"
    consumer.mkdir()
    (consumer / "check.c").write_text(
        '#include <stdio.h>\n#include "mprc_design.h"\nstatic mprc_servo servo;\n'
        'int main(void) { printf("%u %d\\n", (unsigned)sizeof(mprc_real), '
        "(int)mprc_servo_init(&servo, &mprc_design_params)); return 0; }\n"
    )
    (consumer / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.17)\nproject(consumer C)\n"
        "find_package(mprc 0.1 CONFIG REQUIRED)\n"
        f"add_executable(check check.c)\ntarget_include_directories(check PRIVATE {design})\n"
        "target_link_libraries(check PRIVATE mprc::control)\n"
        f"add_executable(example {design / 'main.c'})\n"
        f"target_include_directories(example PRIVATE {design})\n"
        "target_compile_definitions(example PRIVATE MPRC_EXAMPLE_HOST)\n"
        "target_compile_options(example PRIVATE -Wall -Wextra -Wconversion -Wshadow -Werror)\n"
        "target_link_libraries(example PRIVATE mprc::control)\n"
    )
    build = tmp_path / "consumer-build"
    run("cmake", "-S", consumer, "-B", build, f"-DCMAKE_PREFIX_PATH={prefix}")
    run("cmake", "--build", build)
    size = "4" if use_float else "8"
    assert run(build / "check").stdout.split() == [size, "0"]  # MPRC_USE_FLOAT came with the target
    assert "resonators on, faults 0" in run(build / "example").stdout
    # pkg-config, relocatable: the prefix is found from the .pc file's folder
    pkg = need("pkg-config", "pkgconf")
    flags = run(
        pkg,
        "--cflags",
        "--libs",
        "mprc",
        env={**os.environ, "PKG_CONFIG_PATH": str(prefix / "lib" / "pkgconfig")},
    ).stdout.split()
    run("gcc", "-std=c99", *STRICT, "-I", design, consumer / "check.c", *flags, "-o", tmp_path / "check_pc")
    assert run(tmp_path / "check_pc").stdout.split() == [size, "0"]


def _call_graph(tmp: Path, use_float: bool):
    """Functions of the library -> (stack bytes, callees), from gcc -fcallgraph-info=su."""
    nodes, edges = {}, {}
    for src in control_sources(CORE):
        obj = tmp / src.with_suffix(".o").name
        run(
            "gcc",
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            *(["-DMPRC_USE_FLOAT"] if use_float else []),
            "-fcallgraph-info=su",
            "-I",
            CORE / "control" / "include",
            "-c",
            src,
            "-o",
            obj,
            cwd=tmp,
        )
        text = obj.with_suffix(".ci").read_text()
        for title, label in re.findall(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
            m = re.search(r"(\d+) bytes \(([^)]*)\)", label)
            if m:
                nodes[title] = (int(m.group(1)), m.group(2))
        for a, b in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
            edges.setdefault(a, set()).add(b)
    return nodes, edges


@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
def test_no_recursion_static_stack_and_worst_case_depth(tmp_path, use_float):
    nodes, edges = _call_graph(tmp_path, use_float)
    assert all(kind == "static" for _, kind in nodes.values()), nodes  # no VLA, no alloca
    depth = {}

    def worst(f, path=()):
        assert f not in path, f"recursion: {' -> '.join(path + (f,))}"
        if f not in depth:
            own = nodes.get(f, (0, ""))[0]  # libm functions: not ours, not counted
            depth[f] = own + max((worst(g, path + (f,)) for g in edges.get(f, ())), default=0)
        return depth[f]

    public = [f for f in nodes if f.startswith("mprc_")]
    worst_case = {f: worst(f) for f in public}
    deepest = max(worst_case.values())
    print(
        f"\nworst-case stack ({'float' if use_float else 'double'}, gcc -O2 x86-64, without libm): "
        + ", ".join(f"{f} {b} B" for f, b in sorted(worst_case.items(), key=lambda kv: -kv[1])[:4])
    )
    assert deepest < 1024, worst_case


def test_controller_cost_meets_the_goals_per_tick(capsys, monkeypatch):
    need("valgrind", "valgrind")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import controller_cost
    finally:
        sys.path.pop(0)
    # the benchmark's mean tick is mprc compare's count (mprc.deploy.cost.instructions_per_tick: one
    # driver, one count): every call it makes is recorded with its arguments and result
    count = controller_cost.instructions_per_tick
    calls = []

    def recorded(*args, **kwargs):
        bound = inspect.signature(count).bind(*args, **kwargs)
        bound.apply_defaults()
        calls.append((bound.arguments, count(*args, **kwargs)))
        return calls[-1][1]

    monkeypatch.setattr(controller_cost, "instructions_per_tick", recorded)
    status = controller_cost.main(["--n1", "4000", "--n2", "12000", "--preset-only"])  # as 20000/60000 to 0.1
    out = capsys.readouterr().out
    rows = dict(re.findall(r"^\s+corrected \(4 resonators\)\s+(double|float)\s+([\d.]+)", out, re.M))
    assert set(rows) == {"double", "float"}, out
    print(out)
    assert status == 0 and all(float(v) <= controller_cost.TARGET[real] for real, v in rows.items()), out
    from mprc.studies.comparison.compare import cost_controller
    from mprc.config import preset

    mprc_row = cost_controller(preset("corrected"), "mprc")  # what mprc compare counts for its MPRC row
    assert sorted(a["precision"] for a, _ in calls) == ["double", "float"], calls
    for args, value in calls:
        assert {k: args[k] for k in mprc_row} == mprc_row and args["schedules"] is None, args
        assert (args["n1"], args["n2"]) == (4000, 12000)
        assert f"{value:.1f}" == rows[args["precision"]], (value, out)  # the printed mean tick
