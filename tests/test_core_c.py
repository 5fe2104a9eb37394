"""The C core builds on its own with CMake (static library + C unit tests), in double and in float."""

import shutil
import subprocess
from pathlib import Path

import pytest

CORE = Path(__file__).resolve().parents[1] / "core"


@pytest.mark.parametrize("use_float", ["OFF", "ON"])
def test_core_builds_standalone_and_its_ctest_passes(tmp_path, use_float):
    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed to build the C core on its own (pip install cmake)")
    build = tmp_path / "build"
    run = lambda *cmd: subprocess.run(cmd, check=True, capture_output=True, text=True)
    run("cmake", "-S", str(CORE), "-B", str(build), f"-DMPRC_USE_FLOAT={use_float}")
    run("cmake", "--build", str(build))
    result = subprocess.run(["ctest", "--test-dir", str(build), "--output-on-failure"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert (build / "libmprc_core.a").exists()
