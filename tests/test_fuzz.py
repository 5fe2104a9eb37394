"""The libFuzzer harness over the controller's API (core/fuzz/fuzz_servo.c),
built with ASan and UBSan, runs clean for 20000 executions in float and double, and does catch a
broken controller (a mutant without the voltage limit). The longer run and its result:
core/fuzz/README.md."""

import functools
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from mprc.deploy.c_sources import control_sources
from systools import need

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
FLAGS = ("-g", "-O1", "-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all")
#: executions per precision (the documented run is 10 minutes each). libFuzzer's own length
#: control is off (-len_control=0): the harness reads 1.8-3.6 kB of random input as init parameters
#: before the first call, and from an empty corpus the default control grows the inputs from a few
#: bytes, so most of a short run never reaches the calls. Measured on 2 busy cores (clang 14, seed 1,
#: 13 runs each): 20000 executions this way reach 671-775 edges (double) and 680-767 (float) in about
#: 2 CPU-s; the 8 s runs of the default control that this replaces reached 334-710 edges (230,000
#: executions on a quiet machine, 108,000 on a busy one) in 6-9 CPU-s, and 20000 executions of it
#: 323-325.
RUNS = 20000
#: the edges a clean run must reach: the fewest measured (671) less 18 %
MIN_EDGES = 550
#: the mutant's budget of executions; the run stops at the first crash: caught within 6007
#: executions in each of 28 runs (16 seeds, and seed 1 twelve times: libFuzzer is not deterministic
#: here), 0.4-1.5 s; 175,000-407,000 with the default length control
MUTANT_RUNS = 100000
#: a guard against a hung fuzzer only [s] (the runs end by their count of executions, not a clock)
HANG_GUARD_S = 1800


def _libfuzzer_links() -> bool:
    if shutil.which("clang") is None:
        return False
    probe = subprocess.run(
        ["clang", "-fsanitize=fuzzer", "-x", "c", "-", "-o", os.devnull],
        input="#include <stdint.h>\n#include <stddef.h>\n"
        "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) "
        "{ (void)d; (void)n; return 0; }\n",
        capture_output=True,
        text=True,
    )
    return probe.returncode == 0


@functools.cache  # its probe links a program with libFuzzer (0.3 s)
def clang() -> str:
    """clang with libFuzzer (Debian's clang and libclang-rt-dev)."""
    return need("clang", "clang", "libclang-rt-dev", works=_libfuzzer_links)


def compile_object(folder: Path, src: Path, use_float: bool) -> Path:
    """``src`` compiled with the sanitizers and libFuzzer's instrumentation, warnings as errors."""
    obj = folder / f"{src.stem}_{'float' if use_float else 'double'}.o"
    r = subprocess.run(
        [
            clang(),
            *FLAGS,
            "-Wall",
            "-Wextra",
            "-Werror",
            *(["-DMPRC_USE_FLOAT"] if use_float else []),
            "-I",
            str(CORE / "control" / "include"),
            "-c",
            str(src),
            "-o",
            str(obj),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return obj


@pytest.fixture(scope="module")
def harness_objects(tmp_path_factory):
    """``harness_objects(use_float, harness="fuzz_servo")`` -> {source file name: object} of
    core/fuzz/<harness>.c and the controller's sources, compiled once per precision for this module's
    fuzz builds."""
    folder = tmp_path_factory.mktemp("fuzz-objects")
    objects = {}

    def get(use_float: bool, harness: str = "fuzz_servo") -> dict:
        if use_float not in objects:
            objects[use_float] = {
                src.name: compile_object(folder, src, use_float) for src in control_sources(CORE)
            }
        key = (use_float, harness)
        if key not in objects:
            objects[key] = compile_object(folder, CORE / "fuzz" / f"{harness}.c", use_float)
        return {f"{harness}.c": objects[key], **objects[use_float]}

    return get


def link(objects: dict, exe: Path) -> Path:
    r = subprocess.run(
        [clang(), *FLAGS, *map(str, objects.values()), "-lm", "-o", str(exe)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    return exe


def fuzz(exe: Path, tmp: Path, runs: int) -> subprocess.CompletedProcess:
    """``runs`` executions of the harness from an empty corpus (seed 1; stops at the first crash)."""
    corpus = tmp / f"corpus-{exe.name}"
    corpus.mkdir(exist_ok=True)
    return subprocess.run(
        [
            str(exe),
            f"-runs={runs}",
            "-seed=1",
            "-max_len=4096",
            "-len_control=0",
            f"-artifact_prefix={tmp}/",
            str(corpus),
        ],
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )


@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
@pytest.mark.slow
def test_fuzz_harness_runs_clean_with_asan_and_ubsan(harness_objects, tmp_path, use_float):
    exe = link(harness_objects(use_float), tmp_path / f"fuzz_servo_{'float' if use_float else 'double'}")
    r = fuzz(exe, tmp_path, RUNS)
    assert r.returncode == 0, r.stderr[-4000:]
    assert "ERROR" not in r.stderr and "runtime error" not in r.stderr
    assert f"Done {RUNS} runs" in r.stderr, r.stderr[-2000:]  # it ran them all
    edges = int(re.search(r"DONE\s+cov: (\d+)", r.stderr).group(1))
    print(f"\n{exe.name}: {RUNS} runs, {edges} edges covered (at least {MIN_EDGES})")
    assert edges >= MIN_EDGES, r.stderr[-2000:]  # past the parameters, into the calls


@pytest.mark.slow  # a fuzz run
def test_fuzz_harness_catches_a_controller_without_its_voltage_limit(harness_objects, tmp_path):
    text = (CORE / "control" / "src" / "servo.c").read_text()
    limit = "s->current_saturated = mag2 > s->v_max2_V2;"
    assert limit in text
    mutant = tmp_path / "servo.c"
    mutant.write_text(text.replace(limit, "s->current_saturated = false; (void)mag2;"))
    objects = {**harness_objects(False), "servo.c": compile_object(tmp_path, mutant, False)}
    r = fuzz(link(objects, tmp_path / "fuzz_servo_mutant"), tmp_path, MUTANT_RUNS)
    assert r.returncode != 0 and "check failed: mag <= (double)par.v_max_V" in r.stderr, r.stderr[-3000:]
    reports = re.findall(r"^#(\d+)", r.stderr, re.M)  # libFuzzer's progress lines: executions so far
    print(f"\nthe mutant: caught after {reports[-1] if reports else 0}+ executions (budget {MUTANT_RUNS})")


#: the excitation harness's executions and edges: 20000 executions (seeds 1-3, clang 14) reach 220-222
#: edges in 2.6-5.8 CPU-s, clean in float and double
EXCITATION_MIN_EDGES = 180


@pytest.mark.parametrize("use_float", [False, True], ids=["double", "float"])
@pytest.mark.slow
def test_the_excitation_fuzz_harness_runs_clean(harness_objects, tmp_path, use_float):
    exe = link(harness_objects(use_float, "fuzz_excitation"), tmp_path / f"fuzz_excitation_{use_float}")
    r = fuzz(exe, tmp_path, RUNS)
    assert r.returncode == 0, r.stderr[-4000:]
    assert "ERROR" not in r.stderr and "runtime error" not in r.stderr
    assert f"Done {RUNS} runs" in r.stderr, r.stderr[-2000:]
    edges = int(re.search(r"DONE\s+cov: (\d+)", r.stderr).group(1))
    assert edges >= EXCITATION_MIN_EDGES, r.stderr[-2000:]


@pytest.mark.slow  # a fuzz run
def test_the_excitation_fuzz_harness_catches_a_signal_one_sample_too_long(harness_objects, tmp_path):
    text = (CORE / "control" / "src" / "excitation.c").read_text()
    end = "if (p->kind == MPRC_EXCITE_OFF || n >= e->n_samples) return MPRC_R(0.0);"
    assert end in text
    mutant = tmp_path / "excitation.c"
    mutant.write_text(text.replace(end, end.replace(">=", ">")))
    objects = {
        **harness_objects(False, "fuzz_excitation"),
        "excitation.c": compile_object(tmp_path, mutant, False),
    }
    r = fuzz(link(objects, tmp_path / "fuzz_excitation_mutant"), tmp_path, MUTANT_RUNS)
    assert r.returncode != 0 and "check failed: y == MPRC_R(0.0)" in r.stderr, r.stderr[-3000:]


REPRO = r"""
#include <math.h>
#include <stdio.h>
#include "mprc_design.h"
static mprc_servo s;
int main(void)
{
    mprc_real u[2], iq;
    if (mprc_servo_init(&s, &mprc_design_params) != MPRC_OK) return 2;
    mprc_servo_enable(&s, true, true);
    mprc_servo_set_rotor_speed(&s, (mprc_real)1047.2);
    iq = mprc_servo_speed_step(&s, MPRC_R(1.0), (mprc_real)HUGE_SPEED); /* 6 p omega overflows */
    mprc_servo_current_step(&s, iq, MPRC_R(0.0), MPRC_R(0.0), u);
    printf("%g %g %g\n", (double)iq, (double)u[0], (double)u[1]);
    return !(isfinite(iq) && isfinite(u[0]) && isfinite(u[1]));
}
"""


@pytest.mark.parametrize("use_float, speed", [(False, "1e307"), (True, "1e37")], ids=["double", "float"])
def test_an_absurd_finite_speed_reading_leaves_the_outputs_finite(
    core_build, exported_design, tmp_path, use_float, speed
):
    """core/fuzz/README.md, finding 1: the faded-out resonators once returned 0 * NaN. The exported design
    (tests/conftest.py) against the controller library as CMake builds and installs it."""
    prefix = core_build("gcc", "float" if use_float else "double").prefix
    (tmp_path / "repro.c").write_text(REPRO)
    exe = tmp_path / "repro"
    r = subprocess.run(
        [
            "cc",
            "-std=c99",
            "-O2",
            f"-DHUGE_SPEED={speed}",
            *(["-DMPRC_USE_FLOAT"] if use_float else []),
            "-I",
            str(exported_design),
            "-I",
            str(prefix / "include"),
            str(tmp_path / "repro.c"),
            "-L",
            str(prefix / "lib"),
            "-lmprc_control",
            "-lm",
            "-o",
            str(exe),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
