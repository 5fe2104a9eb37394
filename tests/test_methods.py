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
