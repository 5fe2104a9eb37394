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


def test_an_example_run_as_a_notebook_shows_its_figure(tmp_path):
    """The example that draws a figure, converted to a notebook (jupytext) and executed in a
    Python kernel (nbclient): its last cell's value, `Result.plot`'s figure, is one PNG image."""
    import jupytext
    import nbclient

    notebook = jupytext.read(EXAMPLES[0].with_name("01_ripple_pi_against_mprc.py"))
    nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()  # raises on an error
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1 and images[0].output_type == "execute_result"  # shown once, as the cell's value
    assert (tmp_path / "ripple.png").exists()
