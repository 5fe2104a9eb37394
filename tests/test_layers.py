"""The package's layers, read from the imports of its sources (every import, at the top of a module or
inside a function): the configuration is data, the controllers' parameters and the reference
implementation sit below both the simulator and the analysis, and the simulator reaches neither the
analysis, the studies nor the export. The studies (reproduction, sweeps, comparison) stand on all of them
and nothing below the command line imports them."""

import ast
from pathlib import Path

import pytest

from mprc.config import ConfigError, preset
from mprc.controllers.schedule_choice import resolve_schedules

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "mprc"

#: the small utilities every layer may use
SHARED = {
    "errors",
    "outputs",
    "interrupts",
    "plotting",
    "tables",
    "logs",
    "workers",
    "harmonics",
    "excitation",
    "png_figure",
    "core_tables",
    "units",
    "version",
}
#: for each layer (a folder of the package), the layers it may import besides its own and `SHARED`
ALLOWED = {
    "config": set(),
    "controllers": {"config"},
    "reference": {"config", "controllers"},
    "sim": {"config", "controllers"},
    "analysis": {"config", "controllers", "reference", "sim"},
    "deploy": {"config", "controllers", "sim", "analysis"},
    "studies": {"config", "controllers", "reference", "sim", "analysis", "deploy"},
}


def mprc_imports(path: Path) -> set[str]:
    """The first part below ``mprc`` of every module of the package that ``path`` imports."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = (
            [a.name for a in node.names]
            if isinstance(node, ast.Import)
            else [node.module]
            if isinstance(node, ast.ImportFrom) and node.module and not node.level
            else []
        )
        out |= {name.split(".")[1] for name in names if name.startswith("mprc.")}
    return out


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_each_layer_imports_only_the_layers_below_it(layer):
    folder = PACKAGE / layer
    assert folder.is_dir()
    wrong = {
        str(p.relative_to(PACKAGE)): sorted(mprc_imports(p) - ALLOWED[layer] - SHARED - {layer})
        for p in sorted(folder.rglob("*.py"))
    }
    assert {k: v for k, v in wrong.items() if v} == {}


def test_an_auto_row_needs_the_analysis_design():
    cfg = preset("corrected").replace(
        {
            "resonator": [
                dict(row, schedule="auto") if i == 0 else row
                for i, row in enumerate(preset("corrected")["resonator"])
            ]
        }
    )
    with pytest.raises(ConfigError, match=r"resonator\[1\]\.schedule = 'auto' is not resolved"):
        resolve_schedules(cfg)
    calls = []
    designed = resolve_schedules(
        cfg,
        auto=lambda c: calls.append(c) or {d: s for d, s in resolve_schedules(preset("corrected")).items()},
    )
    assert len(calls) == 1 and set(designed) == set(resolve_schedules(preset("corrected")))
