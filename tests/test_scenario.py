"""A Scenario from Python: numbers as constant profiles, the controllers of the command line, and
one-line InputErrors for anything else, at construction."""

import dataclasses
import math

import numpy as np
import pytest

import mprc
from mprc.errors import InputError
from mprc.sim.scenario import Profile, Scenario, scenario_from_options
from mprc.controllers.methods import CONTROLLERS


def test_numbers_are_constant_profiles_and_simulate_runs_them():
    sc = Scenario(duration_s=0.05, speed_ref=1.0, rotor_speed=1047, record_every=10)
    assert sc.speed_ref == Profile.constant(1.0) and sc.rotor_speed == Profile.constant(1047.0)
    assert Scenario(speed_ref=np.float64(0.5)).speed_ref == Profile.constant(0.5)
    r = mprc.simulate("corrected", sc)
    assert r.completed and np.all(r["rotor_speed_rad_s"] == 1047.0) and np.all(r["omega_ref_rad_s"] == 1.0)


def test_method_pi_is_the_run_of_controller_pi():
    """As `--controller pi`: a method of its own that switches nothing on, whatever switch-on times are given,
    and runs as the bank never switched on did, sample for sample."""
    sc = Scenario(duration_s=0.5, method="pi", speed_compensation_on_s=0.0, current_compensation_on_s=0.0)
    assert sc == scenario_from_options(0.5, 1.0, 0, "pi")
    assert (sc.method, sc.speed_compensation_on_s, sc.current_compensation_on_s) == ("pi", math.inf, math.inf)
    never = Scenario(duration_s=0.5, rotor_speed=1047.0, method="mprc")
    pi, off = (mprc.simulate("corrected", dataclasses.replace(never, method=m)) for m in ("pi", "mprc"))
    assert all(np.array_equal(pi[k], off[k]) for k in ("omega_rad_s", "i_q_A", "i_d_A", "u_q_V"))
    # the switch-on of a loop the method does not compensate is stored as never
    eso = Scenario(method="eso", speed_compensation_on_s=0.25, current_compensation_on_s=0.25)
    assert (eso.speed_compensation_on_s, eso.current_compensation_on_s) == (0.25, math.inf)


@pytest.mark.parametrize(
    "fields, words",
    [
        ({"speed_ref": "1"}, "speed_ref = '1' is invalid: expected a finite number [rad/s] or a Profile"),
        ({"rotor_speed": None}, "rotor_speed = None is invalid"),
        ({"speed_ref": math.nan}, "speed_ref = nan is invalid"),
        ({"speed_ref": True}, "speed_ref = True is invalid"),
        ({"method": "ilc"}, f"method = 'ilc' is invalid: expected one of {', '.join(CONTROLLERS)}"),
        ({"method": 3}, "method = 3 is invalid"),
        ({"duration_s": "1"}, "duration = '1' s is invalid"),
        ({"speed_compensation_on_s": None}, "speed_compensation_on_s = None is invalid"),
        ({"steady_from_s": "0.5"}, "steady_from_s = '0.5' is invalid"),
    ],
)
def test_anything_else_is_one_input_error_at_construction(fields, words):
    with pytest.raises(InputError) as error:
        Scenario(**fields)
    assert words in str(error.value) and "\n" not in str(error.value)
