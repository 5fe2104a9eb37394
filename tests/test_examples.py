"""Every example in examples/ runs as a script (the notebooks' cells, top to bottom)."""

import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace = runpy.run_path(str(path), run_name="__main__")
    out = capsys.readouterr().out
    assert out.strip(), "an example answers its question in what it prints"
    assert "UNSTABLE" not in out and "limit_cycle" not in out and "diverg" not in out
    if "runs" in namespace:
        assert all(r.verdict == "settled" for r in namespace["runs"].values())
