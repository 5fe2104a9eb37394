"""mprc.deploy.cost: the tick driver of the exported controller (templates/ticks.c.in) and what
`mprc compare` does without valgrind or a compiler."""

import math
import subprocess

import pytest

import mprc.deploy.cost as cost
from mprc.studies.comparison.compare import cost_controller, instructions
from mprc.config import preset
from mprc.controllers.from_config import controller_params


def test_the_driver_gives_the_angle_only_to_the_methods_that_read_it_and_switches_as_told():
    with_angle = cost.ticks_main(False, True, True)
    without = cost.ticks_main(True, True, False)
    assert "mprc_servo_set_angle(&servo, (mprc_real)theta_rad);" in with_angle
    assert "mprc_servo_set_angle" not in without and "theta_rad" not in without
    assert (
        "mprc_servo_enable(&servo, false, true);" in with_angle
        and "mprc_servo_enable(&servo, true, true);" in without
    )
    assert "@" not in with_angle and "@" not in without


#: the driver's input sines as its set-up loop computed them with libm before they became constant data
_SINES_IN_C = r"""
#include <math.h>
#include <stdio.h>
#include <string.h>
#define TWO_PI 6.28318530717958647692
extern const double ticks_sin_230hz[20000], ticks_sin_170hz[20000], ticks_sin_3hz[20000 / DIV];
int main(void) {
    const double ts = 1.0 / F_CURRENT;
    long k, differ = 0;
    for (k = 0; k < 20000; ++k) {
        const double t = (double)k * ts, a = sin(TWO_PI * 230.0 * t), b = sin(TWO_PI * 170.0 * t);
        differ += memcmp(&a, &ticks_sin_230hz[k], sizeof a) != 0;
        differ += memcmp(&b, &ticks_sin_170hz[k], sizeof b) != 0;
        if (k % DIV == 0) {
            const double c = sin(TWO_PI * 3.0 * t);
            differ += memcmp(&c, &ticks_sin_3hz[k / DIV], sizeof c) != 0;
        }
    }
    printf("%ld\n", differ);
    return 0;
}
"""


@pytest.mark.parametrize("f_current_hz, divider", [(20000.0, 20), (16000.0, 16)])
def test_the_drivers_input_tables_are_libms_sines_to_the_bit(tmp_path, f_current_hz, divider):
    # the constant data (mprc.deploy.cost.inputs_source, written by Python's math.sin) against the C
    # computation it replaced, compiled at the driver's flags and linked as the driver links it
    obj = cost.compile_inputs(tmp_path, f_current_hz, divider)
    assert cost.compile_inputs(tmp_path, f_current_hz, divider) == obj  # compiled once per folder and rates
    src = tmp_path / "sines.c"
    src.write_text(_SINES_IN_C)
    exe = tmp_path / "sines"
    subprocess.run(
        [
            "cc",
            *cost.FLAGS,
            f"-DF_CURRENT={f_current_hz!r}",
            f"-DDIV={divider}",
            str(src),
            str(obj),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
    )
    assert subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split() == ["0"]


def test_compare_counts_the_controllers_its_runs_switch_on():
    cfg = preset("corrected")
    pi, mprc_, rc = (cost_controller(cfg, m) for m in ("pi", "mprc", "rc"))
    assert (pi["method"], pi["current_on"], pi["speed_on"]) == ("pi", False, False) and pi["cfg"] is cfg
    assert controller_params(cfg, method=pi["method"]).resonators == ()  # the PI cascade without the bank
    assert (mprc_["method"], mprc_["current_on"], mprc_["speed_on"]) == ("mprc", True, True) and mprc_[
        "cfg"
    ] is cfg
    assert (rc["method"], rc["current_on"], rc["speed_on"]) == ("rc", False, True)


def test_without_valgrind_or_a_compiler_the_column_is_na_and_one_note_says_why(monkeypatch):
    assert cost.missing_tools(cc="no-such-cc-here").startswith("a C compiler (no-such-cc-here) not found")
    real = cost.shutil.which
    monkeypatch.setattr(cost.shutil, "which", lambda tool: None if tool == "valgrind" else real(tool))
    counts, notes = instructions(preset("corrected"), ["pi", "mprc"])
    assert all(math.isnan(v) for c in counts.values() for v in c.values()) and set(counts) == {"pi", "mprc"}
    assert notes == [
        "instructions_per_tick: n/a: valgrind not found on PATH (needs valgrind and a C compiler)."
    ]


@pytest.mark.parametrize(
    "kw, message", [({"precision": "half"}, "precision"), ({"n1": 12000, "n2": 4000}, "0 < n1 < n2")]
)
def test_bad_arguments_are_refused_before_any_build(kw, message):
    with pytest.raises(ValueError, match=message):
        cost.instructions_per_tick(preset("corrected"), **kw)
