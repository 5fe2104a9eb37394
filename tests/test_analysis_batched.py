"""The batched discrete analysis gives the values of the one-by-one computation, bit for bit:
`largest_stable_gains` (lockstep search, stopping at the first unstable chunk) against the plain
search over every point, and `CompleteLoop.spectral_radii` (closures in arrays over the rotor
speeds, one eigenvalue batch) against each rotor speed closed with `speed_resonator_closure`."""

import math

import control as ct
import numpy as np
import pytest

from mprc.analysis.discrete import frozen_resonators
from mprc.analysis.envelope import CompleteLoop
from mprc.analysis.resonator_loop import largest_stable_gains, resonator_loop, speed_resonator_closure
from mprc.config import preset

CORRECTED = preset("corrected")


def _plain_largest_stable_gain(loop, theta_rad, gain_ref, decades=4.0):
    """The search of `ResonatorLoop.largest_stable_gain` with every point of the scan and of each
    14-point refinement evaluated."""
    scan = gain_ref * np.logspace(-decades, decades, int(8 * decades) + 1)
    bad = np.flatnonzero(loop.spectral_radius(scan, theta_rad) >= 1.0)
    if bad.size == 0:
        return math.inf
    if bad[0] == 0:
        return 0.0
    lo, hi = scan[bad[0] - 1], scan[bad[0]]
    for _ in range(3):
        grid = np.geomspace(lo, hi, 14)
        unstable = np.flatnonzero(loop.spectral_radius(grid, theta_rad) >= 1.0)
        lo, hi = grid[unstable[0] - 1], grid[unstable[0]]
    return float(lo)


@pytest.mark.parametrize(
    "name, freqs, ref",
    [
        ("speed_ext_1", [300.0, 600.0, 1047.2], 1e3),
        ("speed_mech_60", [6.0, 60.0, 120.0], 1e3),
        ("current_elec_6", [60.0, 600.0], 1e4),
    ],
)
def test_lockstep_largest_stable_gains_equal_the_plain_search(name, freqs, ref):
    """Each loop's phase varied over the circle (the emergence condition failing at some: 0.0) and
    a loop twice, with a small reference gain (inf: stable over the whole scan). Equal exactly."""
    loops, thetas, refs = [], [], []
    for w in freqs:
        for theta in (-2.5, -0.8, 0.0, 1.2, 2.9):
            loops.append(resonator_loop(CORRECTED, name, w))
            thetas.append(theta)
            refs.append(ref)
    loops.append(loops[0])
    thetas.append(thetas[0])
    refs.append(1e-6 * ref)
    got = largest_stable_gains(loops, thetas, refs)
    want = [_plain_largest_stable_gain(loop, th, r) for loop, th, r in zip(loops, thetas, refs)]
    assert got.tolist() == want
    assert 0.0 in want and any(0.0 < v < math.inf for v in want)
    assert loops[0].largest_stable_gain(thetas[0], refs[0]) == want[0]


@pytest.mark.parametrize("omega", [0.1, 0.7, 2.0])
def test_batched_envelope_radii_equal_each_rotor_speed_closed_alone(omega):
    """Rotor speeds through 0 (the rotor resonator at w0 = 0, its eigenvalue 1 left out), the
    coincidence with the 60 omega resonator and the envelope's end. Equal exactly."""
    rotors = np.concatenate([[0.0, 60 * omega], np.linspace(0.0, 1100.0, 12)])
    point = CompleteLoop(CORRECTED, None, omega)
    sys, _, w_speed = point._fixed
    want = []
    for rotor in rotors:
        A, B, C = np.asarray(sys.A), np.asarray(sys.B)[:, :1], np.asarray(sys.C)[:1]
        drop = []
        for name in point.external:
            res = frozen_resonators(CORRECTED, omega, float(rotor), [name], None)
            if not res:
                continue
            r = res[0]
            base, d_cos, d_sin = speed_resonator_closure(ct.ss(A, B, C, 0, CORRECTED.T_speed_s), r.w0_rad_s)
            A = base + r.gain * (math.cos(r.theta_rad) * d_cos + math.sin(r.theta_rad) * d_sin)
            B, C = np.vstack([B, np.zeros((2, 1))]), np.hstack([C, np.zeros((1, 2))])
            if r.w0_rad_s == 0.0:
                drop.append(1.0)
            elif any(abs(r.w0_rad_s - w) <= 1e-9 * r.w0_rad_s for w in w_speed):
                z = np.exp(1j * r.w0_rad_s * CORRECTED.T_speed_s)
                drop += [z, np.conj(z)]
        eig = np.linalg.eigvals(A)
        for z in drop:
            eig = eig[np.abs(eig - z) > 1e-9]
        want.append(float(np.abs(eig).max()))
    assert point.spectral_radii(rotors).tolist() == want
    assert [float(np.abs(point.eigenvalues(float(r))).max()) for r in rotors] == want
