"""The README's Python runs as written (each ```python block, in a fresh folder), and CI runs its test command."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_python_to_run():
    assert BLOCKS


@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_python_block_runs(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, str(README), "exec"), namespace)  # noqa: S102 - the README's own example
    if "result" in namespace:  # the quick start: its comments say what the run gives
        assert namespace["result"].verdict == "settled"
        assert (tmp_path / "run.png").exists() and (tmp_path / "run.csv").exists()


def test_ci_runs_exactly_the_readmes_test_command():
    """.ci/run's last line is the README's whole-suite command (the one after "Run the whole test suite")."""
    command = re.search(r"Run the whole test suite.*?```sh\n(.*?)\n```", README.read_text(), flags=re.S)[1]
    ci = (README.parent / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert command == ci and "pytest -n auto" in command, (command, ci)
