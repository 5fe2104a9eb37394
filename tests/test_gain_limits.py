"""`mprc.analysis.gain_limits.root_locus_discrete`: the discrete root locus of one resonator beside PI,
in its configuration field's units, against the closed-loop poles of the discrete loop and against
the emergence direction of eqs. (22) and (32)."""

import math

import numpy as np
import pytest

from mprc.analysis.discrete import DiscreteLoop, FrozenResonator
from mprc.analysis.gain_limits import root_locus_discrete
from mprc.analysis.resonator_loop import resonator_loop
from mprc.analysis.resonators import gain_field, gain_per_field
from mprc.config import preset

CORRECTED = preset("corrected")


@pytest.mark.parametrize(
    "name, w0, theta",
    [
        ("speed_ext_1", 1047.2, 0.0),
        ("speed_ext_1", 600.0, math.pi / 2),
        ("speed_mech_60", 60.0, 0.3),
        ("current_elec_6", 60.0, -math.pi / 2),
    ],
)
def test_the_locus_is_the_discrete_loops_closed_loop_poles(name, w0, theta):
    """At 0.05, 0.2 and 1 times the configured field the locus is the eigenvalues of `DiscreteLoop`
    with that resonator frozen at the gain the field makes (speed_ext_1's eps_Omega times eps_v =
    8000 A/rad: a locus that took the field as the gain would be off by that factor). Measured: equal
    to 2.4e-15; required 1e-12."""
    loop = resonator_loop(CORRECTED, name, w0)
    field = CORRECTED[gain_field(CORRECTED, name)]
    fields = np.array([0.05, 0.2, 1.0]) * field
    z = root_locus_discrete(CORRECTED, name, w0, theta, fields)
    assert z.shape == (3, loop.eigenvalues(1.0, theta).size)
    sites = ["current_q", "current_d"] if name.startswith("current") else ["speed"]
    for eps, row in zip(fields, z):
        gain = eps * gain_per_field(CORRECTED, name)
        ref = DiscreteLoop(
            CORRECTED, loop.omega_rad_s, resonators=[FrozenResonator(s, w0, theta, gain) for s in sites]
        )
        np.testing.assert_allclose(
            np.sort_complex(row), np.sort_complex(ref.eigenvalues()), rtol=0, atol=1e-12
        )


@pytest.mark.parametrize(
    "name, w0, theta",
    [
        ("speed_ext_1", 1047.2, 0.0),
        ("speed_ext_1", 600.0, math.pi / 2),
        ("speed_mech_60", 60.0, 0.3),
        ("speed_mech_60", 60.0, -2.0),
    ],
)
def test_the_root_leaves_exp_j_w0_t_along_the_emergence_direction(name, w0, theta):
    """At 1e-4 of the configured field the root nearest exp(j w0 Tv) has moved, in the s plane
    (log(z) / Tv), by -(g / 2) e^{j theta} G'cv0(e^{j w0 Tv}) per unit of the gain g (eqs. 22, 32;
    the design figure's arrow). Measured: within 6.7e-5 relative (the next order in g); required
    1e-3. (The current resonators are left out: the d- and q-axis roots leave the same point.)"""
    T = CORRECTED.T_speed_s
    omega = resonator_loop(CORRECTED, name, w0).omega_rad_s
    eps = 1e-4 * CORRECTED[gain_field(CORRECTED, name)]
    row = root_locus_discrete(CORRECTED, name, w0, theta, eps)[0]
    z = row[np.argmin(np.abs(row - np.exp(1j * w0 * T)))]
    slope = (np.log(z) / T - 1j * w0) / (eps * gain_per_field(CORRECTED, name))
    expected = -0.5 * np.exp(1j * theta) * DiscreteLoop(CORRECTED, omega).speed_prime(w0)
    assert abs(slope - expected) < 1e-3 * abs(expected)
    # the direction decides stability: a phase turned by pi sends the root the other way
    flipped = root_locus_discrete(CORRECTED, name, w0, theta + math.pi, eps)[0]
    z_flipped = flipped[np.argmin(np.abs(flipped - np.exp(1j * w0 * T)))]
    assert (abs(z_flipped) > 1.0) == (abs(z) < 1.0)
