"""The C plant against a tight SciPy solve_ivp integration of the same equations, written again here."""

import ctypes
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mprc import Plant
from mprc.config import preset
from mprc.errors import InputError
from mprc.units import RPM


def reference_derivative(cfg, rotor_speed):
    """docs/loop-structure.md, eq. (1) with the flux harmonics, cogging, load harmonics, rotor-angle
    torques and friction of the configuration's lists (cos/sin of every order evaluated directly)."""
    p = cfg["motor.pole_pairs"]
    R, Ld, Lq, psi_f = cfg["motor.R_s_ohm"], cfg["motor.L_d_H"], cfg["motor.L_q_H"], cfg.psi_f_Wb
    flux = [(r["order"], r["psi_d_Wb"], r["psi_q_Wb"]) for r in cfg["flux"]]
    J, B, Tc, wc = (
        cfg[k]
        for k in (
            "gimbal.J_kgm2",
            "gimbal.B_Nms_per_rad",
            "gimbal.T_coulomb_Nm",
            "gimbal.omega_coulomb_rad_s",
        )
    )
    Nco = cfg.n_cogging
    cogging = [(r["n"] * Nco, r["T_Nm"], r["phase_rad"]) for r in cfg["cogging"]]
    load = [(r["order"], r["T_Nm"], r["phase_rad"]) for r in cfg["load"]]
    rotor_torques = [(r["order"], r["JrAr_kgm2"], r["T_Nm"], r["phase_rad"]) for r in cfg.rotor_torques]
    torques = cogging + load

    def f(t, x, ud, uq):  # scalar math on Python floats, cos and sin once an order: solve_ivp
        i_d, i_q, w, th, phi = x.tolist()  # calls it about 70000 times a second of the run
        te = p * th
        psi_d, psi_q, dpsi_d, dpsi_q = psi_f, 0.0, 0.0, 0.0
        for k, d, q in flux:
            c, s = math.cos(k * te), math.sin(k * te)
            psi_d += d * c
            psi_q += q * s
            dpsi_d -= k * d * s
            dpsi_q += k * q * c
        W = rotor_speed(t)
        Te = 1.5 * p * ((dpsi_d - psi_q) * i_d + (dpsi_q + psi_d) * i_q + (Ld - Lq) * i_d * i_q)
        Td = 0.0
        for m, T, ph in torques:
            Td += T * math.sin(m * th + ph)
        for m, a, T, ph in rotor_torques:
            Td -= (a * W**2 + T) * math.sin(m * phi + ph)
        we = p * w
        return [
            (ud - R * i_d + we * Lq * i_q - we * (dpsi_d - psi_q)) / Ld,
            (uq - R * i_q - we * Ld * i_d - we * (dpsi_q + psi_d)) / Lq,
            (Te - Td - B * w - Tc * math.tanh(w / wc)) / J,
            w,
            W,
        ]

    return f


#: beside the paper's disturbances: flux harmonics at electrical orders 2 and 18 (an unbalanced
#: machine, and 18 twice no other row's order: cos/sin evaluated directly), a second cogging
#: harmonic, load harmonics at mechanical orders 1 and 2, a torque at twice the rotor angle
GENERAL = {
    "flux": [
        {"order": 6, "psi_d_Wb": 7.3e-4, "psi_q_Wb": 7.3e-4},
        {"order": 12, "psi_d_Wb": 3.7e-4, "psi_q_Wb": 3.7e-4},
        {"order": 2, "psi_d_Wb": 1.5e-3, "psi_q_Wb": -8e-4},
        {"order": 18, "psi_d_Wb": 2e-4, "psi_q_Wb": 3e-4},
    ],
    "cogging": [{"n": 1, "T_Nm": 1.13}, {"n": 2, "T_Nm": 0.3, "phase_rad": 0.4}],
    "load": [{"order": 1, "T_Nm": 0.2, "phase_rad": 0.3}, {"order": 2, "T_Nm": 0.1, "phase_rad": -1.0}],
    "rotor_torque": [{"order": 2, "JrAr_kgm2": 4e-8, "T_Nm": 0.05, "phase_rad": 0.7}],
}


@pytest.mark.parametrize("changes", [{}, GENERAL], ids=["paper", "general lists"])
def test_plant_matches_solve_ivp_to_1e_6_over_1_s(changes):
    cfg = preset("paper").replace(changes)
    dt, hold, duration = 5e-5, 20, 1.0  # voltage sequence changes every 1 ms, plant step 50 us
    n = int(round(duration / dt))
    k = np.arange(n) // hold
    t_hold = k * hold * dt
    uq = 12.0 + 4.0 * np.sin(2 * np.pi * 3 * t_hold)  # enough torque to pull through the cogging
    ud = 0.3 * np.sin(2 * np.pi * 5 * t_hold)

    def rotor(t):  # ramp 10000 -> 6000 rpm
        return (10000 - 4000 * min(max(t, 0.0), 1.0)) * RPM

    t_grid = np.arange(n + 1) * dt

    plant = Plant(cfg, omega_rad_s=0.2)
    out = plant.run(ud, uq, dt, rotor_speed_rad_s=np.array([rotor(t) for t in t_grid]))
    got = np.column_stack([out.i_d_A, out.i_q_A, out.omega_rad_s, out.theta_rad, out.rotor_angle_rad])

    f = reference_derivative(cfg, rotor)
    x = np.array([0.0, 0.0, 0.2, 0.0, 0.0])
    ref = []
    for seg in range(n // hold):
        t0, t1 = seg * hold * dt, (seg + 1) * hold * dt
        # at 1e-10 the reference moves the errors below by at most 1e-8 of their scale (against 1e-12)
        sol = solve_ivp(
            f,
            (t0, t1),
            x,
            method="DOP853",
            rtol=1e-10,
            atol=1e-10,
            t_eval=np.linspace(t0 + dt, t1, hold),
            args=(ud[seg * hold], uq[seg * hold]),
        )
        ref.append(sol.y.T)
        x = sol.y[:, -1]
    ref = np.vstack(ref)
    assert ref[:, 2].max() > 2.0 and np.ptp(ref[:, 1]) > 0.05  # it moved
    scale = np.max(np.abs(ref), axis=0)
    rel = np.max(np.abs(got - ref), axis=0) / scale
    # measured: paper 7.2e-8 (i_d), general lists 3.7e-7 (i_d) (the reference with sum() over
    # generators, which took twice the CPU, gave the same to 5 digits)
    assert np.all(rel < 1e-6), f"relative errors (i_d, i_q, omega, theta, phi_r): {rel}"


def test_each_listed_disturbance_enters_the_torque_it_describes():
    """One row at a time, T_d at a state is the row's formula (the C plant, not the reference above)."""
    from mprc.sim.binding import PlantState, core
    from mprc.sim.kernel import plant_params

    lib = core("double").lib  # mprc_plant_torques_at returns the mirror PlantTorques (mprc.sim.binding)
    off = {"disturbance.flux": False, "disturbance.cogging": False, "disturbance.gyro": False}
    th, phi, W = 0.37, 2.1, 900.0
    x = PlantState(0.0, 0.0, 0.0, th, phi)
    cases = [
        (
            {
                "disturbance.cogging": True,
                "cogging": [{"n": 3, "T_Nm": 0.4, "phase_rad": 0.2}],
                "disturbance.cogging_order": 72,
            },
            0.4 * math.sin(3 * 72 * th + 0.2),
        ),
        ({"load": [{"order": 2, "T_Nm": 0.1, "phase_rad": -0.5}]}, 0.1 * math.sin(2 * th - 0.5)),
        (
            {
                "disturbance.gyro": True,
                "rotor.JrAr_kgm2": 0.0,
                "rotor_torque": [{"order": 2, "JrAr_kgm2": 1e-8, "T_Nm": 0.02, "phase_rad": 0.1}],
            },
            -(1e-8 * W**2 + 0.02) * math.sin(2 * phi + 0.1),
        ),
    ]
    for changes, expected in cases:
        p = plant_params(preset("paper").replace(off | changes))
        got = lib.mprc_plant_torques_at(ctypes.byref(p), ctypes.byref(x), W).T_d_Nm
        assert got == pytest.approx(expected, rel=1e-12), changes


def test_plant_state_carries_over_and_torque_balance_holds():
    # no disturbance, no friction: u_q = R i_q keeps i_q constant at rest... and torque accelerates
    cfg = preset("paper").replace(
        {
            "disturbance.cogging": False,
            "disturbance.flux": False,
            "disturbance.gyro": False,
            "disturbance.friction": False,
        }
    )
    plant = Plant(cfg, i_q_A=0.5)
    a = plant.run(np.zeros(10), np.full(10, 7.4 * 0.5), 5e-5)
    b = plant.run(np.zeros(10), np.full(10, 7.4 * 0.5), 5e-5)
    assert b.t_s[0] == pytest.approx(11 * 5e-5)
    # domega/dt = K_T i_q / J at the start (back-EMF small)
    assert a.omega_rad_s[0] / 5e-5 == pytest.approx(1.1 * 0.5 / 0.024, rel=1e-3)
    assert b.omega_rad_s[-1] > a.omega_rad_s[-1]


def test_plant_rejects_bad_input():
    plant = Plant("paper")
    with pytest.raises(InputError, match="one length"):
        plant.run(np.zeros(3), np.zeros(4), 5e-5)
    with pytest.raises(InputError, match="finite"):
        plant.run(np.array([math.nan]), np.zeros(1), 5e-5)
    with pytest.raises(InputError, match="dt_s"):
        plant.run(np.zeros(1), np.zeros(1), -1.0)
