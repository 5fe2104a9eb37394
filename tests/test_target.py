"""``mprc export-c --target cortex-m4f`` and ``mprc target-check``: the firmware folder builds with
arm-none-eabi-gcc, runs to its end under qemu-system-arm, and its counts, sizes and comparison with the
host build are reported (needs the arm toolchain, QEMU and a host C compiler)."""

import json
import sys
from pathlib import Path

import pytest

from mprc.cli import main
from mprc.deploy.target import OUTPUT, REPLAY
from systools import compiler, need


@pytest.fixture(scope="module", params=["paper bank", "12 resonators"])
def firmware(request, tmp_path_factory):
    """The M4F firmware of the corrected preset's bank, and of benchmarks/controller_cost.py's
    12-resonator bank (unstable in the envelope with these schedules: exported as --allow-unstable)."""
    need("arm-none-eabi-gcc", "gcc-arm-none-eabi", "libnewlib-arm-none-eabi")
    need("qemu-system-arm", "qemu-system-arm")
    compiler("cc")
    work = tmp_path_factory.mktemp("fw")
    design = ["--preset", "corrected"]
    if request.param == "12 resonators":
        from mprc.config import preset, save_config

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
        from controller_cost import BANK_12

        save_config(preset("corrected").replace({"resonator": BANK_12}), work / "bank12.toml")
        design = ["--config", str(work / "bank12.toml"), "--allow-unstable"]
    out = work / "m4f"
    assert main(["export-c", *design, "--target", "cortex-m4f", "--out", str(out)]) == 0
    return out


def _check(folder, capsys) -> tuple[int, dict]:
    code = main(["target-check", str(folder), "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_m4f_float_builds_runs_and_counts_repeat(firmware, capsys):
    assert json.loads((firmware / "mprc_target.json").read_text())["precision"] == "float"
    code, first = _check(firmware, capsys)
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


def test_m4f_float_equals_the_host_bit_for_bit(firmware, capsys):
    """newlib's and glibc's sinf and cosf differ in the last bit; the controller computes its own
    (mprc/trig.h), so the M4F firmware's every output equals the host's float build."""
    code, report = _check(firmware, capsys)
    assert code == 0 and report["bit_identical"], report["first_difference"]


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


def test_target_check_of_a_folder_without_firmware_exits_2(tmp_path, capsys):
    assert main(["target-check", str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
