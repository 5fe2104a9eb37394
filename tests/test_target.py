"""``mprc export-c --target cortex-m4f`` and ``mprc target-check``: the firmware folder builds with
arm-none-eabi-gcc, runs to its end under qemu-system-arm, and its counts, sizes and comparison with the
host build are reported (needs the arm toolchain, QEMU and a host C compiler)."""

import contextlib
import io
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mprc.cli import main
from mprc.deploy.target import DOUBLE_COST_FACTORS, OUTPUT, REPLAY
from mprc.deploy.target_check import FMA_TOLERANCE, OUTPUTS
from systools import compiler, need


def _need_tools():
    need("arm-none-eabi-gcc", "gcc-arm-none-eabi", "libnewlib-arm-none-eabi")
    need("qemu-system-arm", "qemu-system-arm")
    compiler("cc")


def _export(bank: str, work: Path, *args: str) -> Path:
    """export-c --target cortex-m4f (and args) of the corrected preset's bank or of
    benchmarks/controller_cost.py's 12-resonator bank (unstable in the envelope with these schedules:
    exported as --allow-unstable) into work/m4f."""
    design = ["--preset", "corrected"]
    if bank == "12 resonators":
        from mprc.config import preset, save_config

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
        from controller_cost import BANK_12

        save_config(preset("corrected").replace({"resonator": BANK_12}), work / "bank12.toml")
        design = ["--config", str(work / "bank12.toml"), "--allow-unstable"]
    out = work / "m4f"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["export-c", *design, "--target", "cortex-m4f", "--out", str(out), *args]) == 0
    return out


@pytest.fixture(scope="module", params=["paper bank", "12 resonators"])
def firmware(request, tmp_path_factory):
    """The M4F firmware of the corrected preset's bank, and of the 12-resonator bank."""
    _need_tools()
    return _export(request.param, tmp_path_factory.mktemp("fw"))


def _check(folder, capsys) -> tuple[int, dict]:
    code = main(["target-check", str(folder), "--json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def checked(firmware):
    """The exit code and the JSON report of mprc target-check of the firmware (built in its folder)."""
    return _check_quietly(firmware)


def _check_quietly(folder, *args) -> tuple[int, dict]:
    """mprc target-check --json of folder outside a test function (no capsys): the exit code and the report."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["target-check", str(folder), "--json", *args])
    return code, json.loads(out.getvalue())


def test_m4f_float_builds_runs_and_counts_repeat(firmware, checked, capsys):
    assert json.loads((firmware / "mprc_target.json").read_text())["precision"] == "float"
    code, first = checked
    assert (firmware / "firmware.elf").is_file()
    # QEMU ran the replay to its end: every tick's three float outputs were written
    assert (firmware / OUTPUT).stat().st_size == REPLAY["ticks"] * 3 * 4
    for key in (
        "instructions_worst_tick",
        "instructions_current_step",
        "instructions_speed_task",
        "flash_bytes",
        "ram_bytes",
        "stack_bytes",
    ):
        assert isinstance(first[key], int) and first[key] > 0, key
    assert first["instructions_current_step"] < first["instructions_worst_tick"]
    assert first["instructions_speed_task"] < first["instructions_worst_tick"]
    assert 0 < first["instructions_per_tick_mean"] < first["instructions_worst_tick"]
    assert first["qemu_machine"] == "mps2-an386" and "-mfpu=fpv4-sp-d16" in first["cflags"]
    # the comparison says identical, or names the first differing tick and output; exit 1 then
    assert first["fma"] is False and first["tolerance_relative_to_rms"] is None
    assert first["passed"] == first["bit_identical"]
    if first["bit_identical"]:
        assert code == 0 and first["first_difference"] is None
    else:
        diff = first["first_difference"]
        assert (
            code == 1
            and 0 <= diff["tick"] < REPLAY["ticks"]
            and diff["output"] in ("u_d_V", "u_q_V", "i_q_ref_A")
        )
        assert diff["target"] != diff["host"]
    # the counts are exact: a second run gives the same report
    assert _check(firmware, capsys) == (code, first)


def test_float_inputs_are_float_literals_and_the_target_converts_none(firmware, checked):
    """The replay tables hold mprc_real (the float-rounded values as exact hex literals), so no
    __aeabi_d2f runs between the marks (before: 5 calls in the driver, 30 instructions per tick)."""
    src = (firmware / "replay_inputs.c").read_text()
    assert "const mprc_real replay_i_d_A[20000] = {" in src and "double" not in src
    assert "REPLAY_PRELOAD_IQ_A 0x" in (firmware / "replay_inputs.h").read_text()
    disassembly = subprocess.run(
        ["arm-none-eabi-objdump", "-d", str(firmware / "firmware.elf")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "<replay_mark>" in disassembly and "__aeabi_d2f" not in disassembly


def test_memory_is_sized_by_the_design_and_the_parameters_stay_in_flash(firmware, checked):
    """The controller's capacities are the design's (-D flags in the Makefile and the manifest), its state
    is the size arm-none-eabi-gcc gives mprc_servo at them, and its parameters are const data read in place
    (flash), not a copy in RAM. Measured, M4F float: the paper bank's state 952 B (the library's
    capacities: 12564 B; with a copy of the parameters 20444 B), its parameters 364 B; the 12-resonator
    bank's state 2040 B."""
    from mprc.deploy.firmware_memory import controller_sizes

    manifest = json.loads((firmware / "mprc_target.json").read_text())
    rows = 12 if "bank12.toml" in {p.name for p in firmware.parent.iterdir()} else 4
    assert f"-DMPRC_RES_MAX={rows}" in manifest["cflags"]
    assert f"-DMPRC_RES_MAX={rows}" in (firmware / "Makefile").read_text()
    _, r = checked
    sizes = controller_sizes([f for f in manifest["cflags"] if f != "-I."])
    assert r["state_bytes"] == sizes["state_bytes"] and r["params_bytes"] == sizes["params_bytes"]
    assert r["ram_bytes"] == r["state_bytes"]  # the controller's objects have no data or bss of their own
    library = controller_sizes([f for f in manifest["cflags"] if not f.startswith("-DMPRC_") or "FLOAT" in f])
    assert library["state_bytes"] > 5 * r["state_bytes"]  # measured 13.2x (4 rows) and 6.2x (12 rows)
    if rows == 4:  # the goals
        assert r["ram_bytes"] <= 2048 and r["flash_bytes"] <= 16384 and r["stack_bytes"] <= 512


@pytest.mark.parametrize("ram", ["512", "0", "99999999999"])
def test_a_design_over_the_ram_given_exits_2_saying_by_how_much(tmp_path, capsys, ram):
    from mprc.deploy.firmware_memory import controller_sizes

    _need_tools()
    out = tmp_path / "none"
    args = [
        "export-c",
        "--preset",
        "corrected",
        "--target",
        "cortex-m4f",
        "--out",
        str(out),
        "--ram-bytes",
        ram,
    ]
    assert main(args) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    if ram == "512":
        need = json.loads((_export("paper bank", tmp_path) / "mprc_target.json").read_text())
        state = controller_sizes([f for f in need["cflags"] if f != "-I."])["state_bytes"]
        assert f"{state} B of RAM, {state - 512} B more than the 512 B of --ram-bytes" in err[0]
    else:
        assert f"--ram-bytes {ram} is invalid" in err[0]


def test_m4f_float_equals_the_host_bit_for_bit_at_either_capacities(firmware, checked, tmp_path):
    """newlib's and glibc's sinf and cosf differ in the last bit; the controller computes its own
    (mprc/trig.h), so the M4F firmware's every output equals the host's float build (with main's
    sources: "differ from tick 5100 (u_q_V ...; 29595 values differ)"). The host build with the
    library's capacities gives the same bits as the firmware sized to the design."""
    from mprc.deploy.c_sources import CONTROL_SOURCES, c_compiler
    from mprc.deploy.cost import FLAGS

    code, report = checked
    assert code == 0 and report["bit_identical"], report["first_difference"]
    sources = [str(firmware / f) for f in ("replay.c", "replay_inputs.c", "host_io.c", *CONTROL_SOURCES)]
    exe = tmp_path / "host_replay"
    build = [*c_compiler(), *FLAGS, "-DMPRC_USE_FLOAT", f"-I{firmware}", *sources, "-lm", "-o", str(exe)]
    subprocess.run(build, check=True, cwd=tmp_path)
    subprocess.run([str(exe)], check=True, cwd=tmp_path)
    assert (tmp_path / OUTPUT).read_bytes() == (firmware / OUTPUT).read_bytes()


def test_bad_target_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "none"
    with pytest.raises(SystemExit) as exit_:  # argparse's choice
        main(["export-c", "--preset", "corrected", "--target", "cortex-m9", "--out", str(out)])
    assert exit_.value.code == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cortex-m9" in err[0]


def test_missing_arm_toolchain_exits_2_naming_packages(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no arm-none-eabi-gcc
    out = tmp_path / "none"
    assert main(["export-c", "--preset", "corrected", "--target", "cortex-m4f", "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gcc-arm-none-eabi" in err[0] and "libnewlib-arm-none-eabi" in err[0]


@pytest.mark.parametrize(
    "case, named",
    [
        ("no firmware", "mprc_target.json"),
        ("no QEMU", "qemu-system-arm not found on PATH"),
        ("bad time limit", "--time-limit-s 0 is invalid"),
        ("bad fma", "fma 'yes' is invalid"),
        ("huge time limit", "--time-limit-s 1e+09 is invalid"),
        ("not an object", "expected the JSON object"),
        ("cflags not a list", "cflags '-O2' is invalid: expected a list of strings"),
        ("no make", "make not found on PATH: expected the Debian package make"),
    ],
)
def test_target_check_bad_input_exits_2_with_one_line(tmp_path, capsys, monkeypatch, case, named):
    folder = tmp_path / "fw"
    folder.mkdir()
    if case != "no firmware":
        manifest = {
            "target": "cortex-m4f",
            "precision": "float",
            "fma": "yes" if case == "bad fma" else False,
            "method": "mprc",
            "name": "mprc_design",
            "cflags": "-O2" if case == "cflags not a list" else ["-O2"],
        }
        (folder / "mprc_target.json").write_text(json.dumps([1, 2] if case == "not an object" else manifest))
    if case in ("no QEMU", "no make"):  # the arm toolchain alone on PATH, or with QEMU but no make
        tools = ["arm-none-eabi-gcc"] + (["qemu-system-arm"] if case == "no make" else [])
        (tmp_path / "bin").mkdir()
        for tool in tools:
            (tmp_path / "bin" / tool).symlink_to(need(tool, "gcc-arm-none-eabi", "qemu-system-arm"))
        monkeypatch.setenv("PATH", str(tmp_path / "bin"))
    limit = {"bad time limit": ["--time-limit-s", "0"], "huge time limit": ["--time-limit-s", "1e9"]}.get(
        case, []
    )
    assert main(["target-check", str(folder), *limit]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0], err
    assert sorted(p.name for p in folder.iterdir()) == (["mprc_target.json"] if case != "no firmware" else [])


@pytest.fixture(scope="module", params=["paper bank", "12 resonators"])
def fma_firmware(request, tmp_path_factory):
    """The --fma firmware of each bank and its check's exit code and report."""
    _need_tools()
    out = _export(request.param, tmp_path_factory.mktemp("fma"), "--fma")
    return out, _check_quietly(out)


def test_fma_firmware_passes_within_the_tolerance_of_the_host(fma_firmware):
    folder, (code, r) = fma_firmware
    assert json.loads((folder / "mprc_target.json").read_text())["fma"] is True
    assert "-ffp-contract=fast" in r["cflags"] and "-ffp-contract=off" not in r["cflags"]
    assert "-ffp-contract=off" in r["host_cflags"]  # the host build fuses nothing
    assert r["fma"] is True and r["tolerance_relative_to_rms"] == FMA_TOLERANCE["float"]
    assert set(r["max_difference"]) == set(OUTPUTS)
    for d in r["max_difference"].values():
        assert set(d) == {"absolute", "relative_to_rms", "tick"} and 0 <= d["tick"] < REPLAY["ticks"]
        assert 0 <= d["relative_to_rms"] <= FMA_TOLERANCE["float"]
    # the fused multiply-adds round differently: the outputs are not the host's bit for bit
    assert r["bit_identical"] is False and r["first_difference"] is not None
    assert max(d["absolute"] for d in r["max_difference"].values()) > 0
    assert r["passed"] is True and code == 0


def test_fma_firmware_under_the_bit_identical_rule_fails_naming_the_tick(fma_firmware, tmp_path, capsys):
    """The --fma build checked as a build without FMA (its manifest says fma false): the target really
    computes otherwise than the host, and exact comparison fails with the first differing tick."""
    folder, (_, r) = fma_firmware
    copy = Path(shutil.copytree(folder, tmp_path / "fw"))
    manifest = json.loads((copy / "mprc_target.json").read_text())
    (copy / "mprc_target.json").write_text(json.dumps({**manifest, "fma": False}))
    assert main(["target-check", str(copy), "--json"]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out)["passed"] is False
    err = captured.err.strip().splitlines()
    diff = r["first_difference"]
    assert len(err) == 1 and f"tick {diff['tick']} ({diff['output']}" in err[0]


@pytest.mark.parametrize("fma_firmware", ["paper bank"], indirect=True)
def test_fma_firmware_beyond_a_tighter_tolerance_fails_naming_the_output(fma_firmware, monkeypatch, capsys):
    """With the float tolerance at 1e-6 of the RMS (below the 0.00134 measured), the check fails."""
    from mprc.deploy import target_check

    folder, (_, r) = fma_firmware
    monkeypatch.setitem(target_check.FMA_TOLERANCE, "float", 1e-6)
    assert main(["target-check", str(folder)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exceeds the --fma tolerance 1e-06" in err[0]
    assert "of u_d_V's RMS" in err[0]  # the first output beyond it


@pytest.mark.parametrize("firmware", ["paper bank"], indirect=True)
@pytest.mark.parametrize(
    "failure, body, message",
    [
        ("hang", 'for (;;) __asm volatile("");', "did not finish within 1 s (a hang)"),
        ("crash", '__asm volatile("udf #0");', "qemu-system-arm (a fault"),
    ],
)
def test_firmware_that_hangs_or_faults_fails_with_one_line(
    firmware, checked, tmp_path, capsys, failure, body, message
):
    """main's first statement loops forever (with a 1 s limit) or executes an undefined instruction."""
    copy = Path(shutil.copytree(firmware, tmp_path / "fw"))
    replay = copy / "replay.c"
    replay.write_text(
        replay.read_text().replace("int main(void)\n{\n", "int main(void)\n{\n    " + body + "\n", 1)
    )
    assert body in replay.read_text()
    assert main(["target-check", str(copy), "--time-limit-s", "1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


@pytest.mark.parametrize("host", [[], ["--target", "host"]])
def test_fma_without_a_cortex_m_target_exits_2(tmp_path, capsys, host):
    out = tmp_path / "none"
    assert main(["export-c", "--preset", "corrected", *host, "--fma", "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--fma" in err[0] and "cortex-m4f" in err[0]


def test_double_on_a_single_precision_fpu_warns_with_the_cost_factor(tmp_path, capsys):
    need("arm-none-eabi-gcc", "gcc-arm-none-eabi", "libnewlib-arm-none-eabi")
    out = tmp_path / "m33"
    args = ["export-c", "--preset", "corrected", "--target", "cortex-m33", "--precision", "double"]
    assert main([*args, "--out", str(out)]) == 0
    assert json.loads((out / "mprc_target.json").read_text())["precision"] == "double"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mprc export-c: warning: --precision double on cortex-m33")
    assert (
        f"the mean tick costs {DOUBLE_COST_FACTORS['cortex-m33']:.1f} times the instructions of float"
        in err[0]
    )


def _line(path: Path, prefix: str) -> str:
    """The rest of path's line that starts with prefix."""
    return next(line[len(prefix) :] for line in path.read_text().splitlines() if line.startswith(prefix))


@pytest.mark.parametrize("firmware", ["paper bank"], indirect=True)
def test_cmake_builds_the_firmware_that_make_builds(firmware, checked, tmp_path):
    """CMakeLists.txt with toolchain-cortex-m4f.cmake: the same sections' sizes and symbols as make's."""
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake is needed: pip install cmake")
    build = tmp_path / "build"
    toolchain = firmware / "toolchain-cortex-m4f.cmake"
    for line in (
        "CMAKE_SYSTEM_NAME Generic",
        "CMAKE_SYSTEM_PROCESSOR arm",
        "CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY",
    ):
        assert line in toolchain.read_text()
    make_cflags = _line(firmware / "Makefile", "CFLAGS = ")
    cmake_cflags = _line(firmware / "CMakeLists.txt", "set(FIRMWARE_CFLAGS ")
    # one compile line, written out in both (CMake compiles in its build folder: -I names the folder)
    assert cmake_cflags == make_cflags.replace("-I.", "-I${CMAKE_CURRENT_SOURCE_DIR}") + ")"
    for cmd in (
        [cmake, "-S", str(firmware), "-B", str(build), f"-DCMAKE_TOOLCHAIN_FILE={toolchain}"],
        [cmake, "--build", str(build)],
    ):
        subprocess.run(cmd, check=True, capture_output=True, text=True)

    def layout(elf: Path) -> tuple[dict, str]:
        sizes = subprocess.run(
            ["arm-none-eabi-size", "-A", str(elf)], check=True, capture_output=True, text=True
        )
        sections = {p[0]: p[1] for p in (line.split() for line in sizes.stdout.splitlines()) if len(p) == 3}
        symbols = subprocess.run(
            ["arm-none-eabi-nm", str(elf)], check=True, capture_output=True, text=True
        ).stdout
        return sections, symbols

    made, built = layout(firmware / "firmware.elf"), layout(build / "firmware.elf")
    assert made[0][".text"] == built[0][".text"] and made[0][".data"] == built[0][".data"]
    assert made == built  # every section and every symbol's address: the driver apart as link.ld places it
