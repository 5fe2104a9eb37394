"""Every example in examples/ runs as a script (the notebooks' cells, top to bottom), prints the
numbers the documentation's home page (docs/index.md) quotes for it, and runs as a notebook."""

import re
import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def quoted_numbers(stem: str) -> list[str]:
    """The decimal numbers of docs/index.md's bullet for examples/<stem>.py, in order."""
    bullet = re.search(
        rf"^- \[`{re.escape(stem)}\.py`\]\([^)]*\): (.*?)(?=^- \[|^$)",
        (ROOT / "docs" / "index.md").read_text(),
        re.M | re.S,
    )
    assert bullet, f"docs/index.md has no bullet for examples/{stem}.py"
    return re.findall(r"-?\d+\.\d+", bullet[1])


def _ripple(out, ns):  # "   60.0 rad/s: PI ..., -38.6 dB", then the rotor frequency's line
    return re.findall(r"^\s*[\d.]+ rad/s: PI .*, ([+-]\d+\.\d) dB$", out, re.M)


def _eps_range(out, ns):  # the largest stable eps_Omega at the lowest and the highest rotor speed
    limits = re.findall(r"rpm: largest stable eps_Omega (\S+), at half of it settled", out)
    return [limits[0], limits[-1]]


def _robustness(out, ns):  # "all settled", and the least suppression of either harmonic
    table = ns["table"]
    assert (table["verdict"] == "settled").all()
    return [f"{min(table['suppression_dB_60rad_s'].min(), table['suppression_dB_rotor'].min()):.1f}"]


#: example -> what it printed, as docs/index.md's bullet for it quotes it (the examples not listed
#: here have no number in their bullet)
PRINTED = {
    "01_ripple_pi_against_mprc": _ripple,
    "03_tune_eps_for_the_rotor_speed": _eps_range,
    "05_robustness_sweep": _robustness,
}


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
    printed = PRINTED[path.stem](out, namespace) if path.stem in PRINTED else []
    assert printed == quoted_numbers(path.stem), out


def test_an_example_run_as_a_notebook_shows_its_figure(tmp_path):
    """The example that draws a figure, converted to a notebook (jupytext) and executed in a
    Python kernel (nbclient): its last cell's value, `Result.plot`'s figure, is one PNG image."""
    import jupytext
    import nbclient

    notebook = jupytext.read(EXAMPLES[0].with_name("01_ripple_pi_against_mprc.py"))
    nbclient.NotebookClient(
        notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()  # raises on an error
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1 and images[0].output_type == "execute_result"  # shown once, as the cell's value
    assert (tmp_path / "ripple.png").exists()
