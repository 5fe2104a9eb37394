"""The suite's map: its markers (tests/conftest.py), each tool marker on the tests that reach the tool
through their code, fixtures or helpers and none in the fast tier; every test file opening with a
docstring that says what it tests, not which issue it came from."""

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent
#: a pytest plugin that prints every collected test's markers, one line each: MARKS, the node id, the marks
DUMP = """
def pytest_collection_finish(session):
    for item in session.items:
        print("MARKS", item.nodeid, *sorted({m.name for m in item.iter_markers() if m.name != "parametrize"}), sep="\\t")
"""
FILES = (
    "test_core_c.py",
    "test_compare.py",
    "test_sweep.py",
    "test_fuzz.py",
    "test_cost.py",
    "test_twin.py",
    "test_systools.py",
    "test_target.py",
)


def test_each_tool_marker_is_on_the_tests_that_reach_the_tool_and_never_beside_fast(tmp_path):
    (tmp_path / "markdump.py").write_text(DUMP)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, (str(tmp_path), os.environ.get("PYTHONPATH")))),
    }
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--collect-only",
            "-q",
            "-n",
            "0",
            "-p",
            "markdump",
            "-p",
            "no:cacheprovider",
            *(str(TESTS / f) for f in FILES),
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=TESTS.parent,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    marks = {
        line.split("\t")[1]: set(line.split("\t")[2:])
        for line in r.stdout.splitlines()
        if line.startswith("MARKS\t")
    }
    of = lambda file, name="": [m for node, m in marks.items() if node.startswith(f"tests/{file}::{name}")]  # noqa: E731
    # the core_build fixture (CMake and gcc); the chromium fixture, and a module fixture that calls
    # need("valgrind") through another (test_compare's comparison -> counted)
    assert of("test_core_c.py") and all(m == {"compiler"} for m in of("test_core_c.py"))
    assert of("test_compare.py", "test_the_page_fits") == [{"browser", "valgrind", "compiler"}]
    assert of("test_compare.py", "test_a_sweep_takes_every_controller") == [set()]
    # a module fixture that imports distributed (Dask's LocalCluster)
    assert len(of("test_sweep.py", "test_process_pool_and_dask_local_cluster")) == 1
    assert all("dask" in m for m in of("test_sweep.py", "test_process_pool_and_dask_local_cluster"))
    assert not any("dask" in m for m in of("test_sweep.py", "test_a_row_is_the_run_of_mprc_simulate"))
    # a module helper (fuzz's clang(), which calls need("clang", ...)) called by another helper
    assert of("test_fuzz.py", "test_fuzz_harness_runs_clean") and all(
        {"clang", "compiler"} <= m for m in of("test_fuzz.py", "test_fuzz_harness_runs_clean")
    )
    # mprc.deploy.cost's compiled tick-driver inputs; the tests that compile nothing stay unmarked
    assert all("compiler" in m for m in of("test_cost.py", "test_the_drivers_input_tables"))
    assert of("test_cost.py", "test_bad_arguments") and not any(of("test_cost.py", "test_bad_arguments"))
    # the arm toolchain and QEMU through a module fixture (test_target's firmware, which also compiles
    # the host build); the tests without the fixture stay unmarked
    assert of("test_target.py", "test_m4f") and all(
        {"arm", "compiler"} <= m for m in of("test_target.py", "test_m4f")
    )
    assert of("test_target.py", "test_bad_target") == [set()]
    # the fast tier: every twin and systools test, and no test beside a tool marker or slow
    assert all(m == {"fast"} for m in of("test_twin.py") + of("test_systools.py"))
    tools = {"compiler", "valgrind", "clang", "browser", "dask", "arm", "slow"}
    assert not [node for node, m in marks.items() if "fast" in m and m & tools]


def test_every_test_file_says_what_it_tests_without_issue_numbers():
    docs = {f.name: ast.get_docstring(ast.parse(f.read_text())) for f in sorted(TESTS.glob("test_*.py"))}
    assert len(docs) > 40 and not [name for name, doc in docs.items() if not doc or len(doc) < 40]
    assert not [name for name, doc in docs.items() if re.search(r"\b(issues?|items?) \d", doc, flags=re.I)]


def test_every_test_file_is_on_the_map():
    """tests/README.md's areas name every test file, so that a newcomer finds each one."""
    readme = (TESTS / "README.md").read_text()
    assert not [f.name for f in sorted(TESTS.glob("test_*.py")) if f"`{f.name}`" not in readme]
