"""The tests' system tools: a missing one fails the test under CI and skips it elsewhere, with its install line."""

import pytest

from systools import DEBIAN_PACKAGES, need


@pytest.mark.parametrize("ci, outcome", [("true", pytest.fail.Exception), ("", pytest.skip.Exception)])
def test_a_missing_tool_fails_under_ci_and_skips_elsewhere_naming_its_install_line(monkeypatch, ci, outcome):
    monkeypatch.setenv("CI", ci)
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(outcome, match=r"valgrind is needed: apt-get install -y valgrind$"):
        need("valgrind")


def test_a_tool_that_does_not_work_counts_as_missing(monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="apt-get install -y clang libclang-rt-dev"):
        need("sh", "clang", "libclang-rt-dev", works=lambda: False)


def test_a_present_tool_is_found():
    assert need("sh", "gcc").endswith("/sh")


def test_every_package_a_test_needs_is_one_that_ci_installs():
    with pytest.raises(AssertionError, match=r"\['no-such-package'\] are not in"):
        need("sh", "no-such-package")
    assert "chromium-driver" in DEBIAN_PACKAGES.read_text().split()
