"""The C core builds on its own with CMake (static library + C unit tests), in double and in float."""

import subprocess

import pytest


@pytest.mark.parametrize("precision", ["double", "float"])
def test_core_builds_standalone_and_its_ctest_passes(core_build, precision):
    build = core_build("gcc", precision).build  # tests/conftest.py: the session's CMake build of core/
    result = subprocess.run(
        ["ctest", "--test-dir", str(build), "--output-on-failure"], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "100% tests passed" in result.stdout and (build / "test_core").is_file(), result.stdout
    assert (build / "libmprc_core.a").exists()
