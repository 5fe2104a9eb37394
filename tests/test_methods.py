"""The registry of the compensation methods: what each record says, and the commands that read it."""

import pytest

from mprc.cli import build_parser, main
from mprc.controllers.methods import ALIASES, CONTROLLERS, METHODS, REGISTRY, method, names
from mprc.errors import InputError
from mprc.sim.scenario import Scenario


@pytest.mark.parametrize(
    "name, loops, bank, angle, checks",
    [
        ("pi", (), False, False, ()),
        ("mprc", ("current", "speed"), True, False, ("envelope",)),
        ("pr", ("current", "speed"), True, False, ("envelope",)),
        ("rc", ("speed",), False, True, ("rc_condition",)),
        ("eso", ("speed",), False, False, ("eso_loop",)),
        ("eso+res", ("speed",), False, False, ("eso_loop",)),
        ("ff", ("speed",), False, True, ()),
        ("ff+mprc", ("current", "speed"), True, True, ("envelope",)),
    ],
)
def test_each_record_says_what_its_method_switches_reads_and_checks(name, loops, bank, angle, checks):
    m = REGISTRY[name]
    assert (m.loops, m.uses_bank, m.reads_angle, m.checks) == (loops, bank, angle, checks)


def test_the_lists_of_methods_come_from_the_registry():
    assert CONTROLLERS == ("pi", "mprc", "pr", "rc", "eso", "ff", "ff+mprc") and METHODS == CONTROLLERS[1:]
    assert ALIASES == {"ff+pi": "ff"} and method("ff+pi") is REGISTRY["ff"]
    assert REGISTRY["eso+res"].simulated == "eso" and "eso+res" not in CONTROLLERS
    choices = {
        cmd: next(a for a in sub.choices[cmd]._actions if a.dest == "controller").choices
        for sub in [next(a for a in build_parser()._actions if a.dest == "command")]
        for cmd in ("simulate", "design", "export-c")
    }
    assert choices == {cmd: names(cmd) for cmd in choices}


def test_an_unknown_method_is_refused_naming_the_registered_ones(capsys):
    with pytest.raises(
        InputError,
        match=r"^method = 'ilc' is invalid: expected one of pi, mprc, pr, rc, eso, eso\+res, "
        r"ff, ff\+mprc",
    ):
        method("ilc")
    with pytest.raises(
        InputError, match=r"^method = 'eso\+res' is invalid: expected one of pi, mprc, pr, rc, eso, ff, "
    ):
        Scenario(method="eso+res")  # compare's variant of eso, not a run of its own
    for cmd in ("simulate", "design", "export-c"):
        with pytest.raises(SystemExit) as stop:
            main([cmd, "--controller", "ilc", "--out", "never"])
        assert stop.value.code == 2
        err = capsys.readouterr().err
        assert (
            err.count("\n") == 1
            and "invalid choice: 'ilc'" in err
            and all(f"'{n}'" in err for n in names(cmd))
        )


@pytest.mark.parametrize(
    "precision, expected",
    [
        ("double", {"pi": 0, "mprc": 3632, "pr": 3632, "rc": 800, "eso": 416, "ff": 2056, "ff+mprc": 5688}),
        ("float", {"pi": 0, "mprc": 1864, "pr": 1864, "rc": 416, "eso": 224, "ff": 1032, "ff+mprc": 2896}),
    ],
)
def test_each_record_gives_its_state_bytes_from_the_c_sizes(precision, expected):
    """`mprc compare`'s state bytes on the corrected preset with a 256-entry feedforward table: the sum
    over the method's parts of the installed core's struct sizes and mprc_real's."""
    from mprc.config import preset

    cfg = preset("corrected").replace({"ff.table_A": [0.0] * 256})
    got = {m: REGISTRY[m].state_bytes(cfg, precision) for m in expected}
    assert got == expected and REGISTRY["eso+res"].state_bytes(cfg, precision) == expected["eso"]


def test_no_module_but_the_registry_compares_method_names():
    """What a method does is a property of its record: no module tells the methods apart by name."""
    import re
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "src"
    by_name = re.compile(r'[!=]= "(pi|mprc|pr|rc|eso|eso\+res|ff|ff\+mprc)"|"eso\+res"')
    hits = [
        f"{path.relative_to(src)}:{n}"
        for path in sorted(src.rglob("*.py"))
        if path.name != "methods.py"
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if by_name.search(line)
    ]
    assert hits == []


def test_the_comparison_and_the_sweep_read_the_records(monkeypatch):
    """The comparison's descriptions and observer terms, and a sweep's PI reference, follow the
    records (`Method.description`, `.eso_harmonics`, `.compensates`): a record changed changes them."""
    import dataclasses

    from mprc.config import preset
    from mprc.studies.comparison.compare import COMPARED, method_config
    from mprc.studies.sweeps import parse_spec

    assert COMPARED == {m: REGISTRY[m].description for m in names("compare")}
    assert [m for m in REGISTRY if not REGISTRY[m].compensates] == ["pi"]
    cfg = preset("corrected")
    assert cfg["eso.harmonics"] == "none"
    assert method_config(cfg, "eso") is cfg and method_config(cfg, "mprc") is cfg
    assert method_config(cfg, "eso+res")["eso.harmonics"] == "bank"
    orders = cfg.replace({"eso.harmonics": "bank"})
    assert (
        method_config(orders, "eso")["eso.harmonics"] == "none" and method_config(orders, "eso+res") is orders
    )
    monkeypatch.setitem(REGISTRY, "mprc", dataclasses.replace(REGISTRY["mprc"], eso_harmonics="bank"))
    assert method_config(cfg, "mprc")["eso.harmonics"] == "bank"
    data = {
        "base": {"preset": "corrected"},
        "scenario": {"controller": "mprc", "duration_s": 0.4, "compensation_on_s": 0.1},
        "vary": {"mprc.eps_Omega": {"values": [0.1, 0.2]}},
        "metrics": {"harmonics_rad_s": [60]},
    }
    assert parse_spec(data).with_reference
    monkeypatch.setitem(REGISTRY, "mprc", dataclasses.replace(REGISTRY["mprc"], parts=()))
    assert not parse_spec(data).with_reference
