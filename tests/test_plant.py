"""The C plant against a tight SciPy solve_ivp integration of the same equations, written again here."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mprc import Plant
from mprc.config import preset
from mprc.errors import InputError
from mprc.scenario import RPM


def reference_derivative(cfg, rotor_speed):
    """docs/loop-structure.md, eq. (1) with flux harmonics, cogging, gyro torque and friction."""
    p = cfg["motor.pole_pairs"]
    R, Ld, Lq, psi_f = cfg["motor.R_s_ohm"], cfg["motor.L_d_H"], cfg["motor.L_q_H"], cfg.psi_f_Wb
    d6, q6, d12, q12 = (cfg[f"flux.{k}"] for k in ("psi_d6_Wb", "psi_q6_Wb", "psi_d12_Wb", "psi_q12_Wb"))
    J, B, Tc, wc = (cfg[k] for k in ("gimbal.J_kgm2", "gimbal.B_Nms_per_rad", "gimbal.T_coulomb_Nm",
                                     "gimbal.omega_coulomb_rad_s"))
    Nco, T1, JrAr = cfg.n_cogging, cfg["cogging.T_Nm"][0], cfg["rotor.JrAr_kgm2"]

    def f(t, x, ud, uq):
        i_d, i_q, w, th, phi = x
        te = p * th
        psi_d = psi_f + d6 * np.cos(6 * te) + d12 * np.cos(12 * te)
        psi_q = q6 * np.sin(6 * te) + q12 * np.sin(12 * te)
        dpsi_d = -6 * d6 * np.sin(6 * te) - 12 * d12 * np.sin(12 * te)
        dpsi_q = 6 * q6 * np.cos(6 * te) + 12 * q12 * np.cos(12 * te)
        W = rotor_speed(t)
        Te = 1.5 * p * ((dpsi_d - psi_q) * i_d + (dpsi_q + psi_d) * i_q + (Ld - Lq) * i_d * i_q)
        Td = T1 * np.sin(Nco * th) - JrAr * W ** 2 * np.sin(phi)
        we = p * w
        return [(ud - R * i_d + we * Lq * i_q - we * (dpsi_d - psi_q)) / Ld,
                (uq - R * i_q - we * Ld * i_d - we * (dpsi_q + psi_d)) / Lq,
                (Te - Td - B * w - Tc * np.tanh(w / wc)) / J, w, W]

    return f


def test_plant_matches_solve_ivp_to_1e_6_over_1_s():
    cfg = preset("paper")
    dt, hold, duration = 5e-5, 20, 1.0  # voltage sequence changes every 1 ms, plant step 50 us
    n = int(round(duration / dt))
    k = np.arange(n) // hold
    t_hold = k * hold * dt
    uq = 12.0 + 4.0 * np.sin(2 * np.pi * 3 * t_hold)  # enough torque to pull through the cogging
    ud = 0.3 * np.sin(2 * np.pi * 5 * t_hold)
    rotor = lambda t: (10000 - 4000 * np.clip(t, 0, 1)) * RPM  # ramp 10000 -> 6000 rpm
    t_grid = np.arange(n + 1) * dt

    plant = Plant(cfg, omega_rad_s=0.2)
    out = plant.run(ud, uq, dt, rotor_speed_rad_s=rotor(t_grid))
    got = np.column_stack([out.i_d_A, out.i_q_A, out.omega_rad_s, out.theta_rad, out.rotor_angle_rad])

    f = reference_derivative(cfg, rotor)
    x = np.array([0.0, 0.0, 0.2, 0.0, 0.0])
    ref = []
    for seg in range(n // hold):
        t0, t1 = seg * hold * dt, (seg + 1) * hold * dt
        sol = solve_ivp(f, (t0, t1), x, method="DOP853", rtol=1e-12, atol=1e-12,
                        t_eval=np.linspace(t0 + dt, t1, hold), args=(ud[seg * hold], uq[seg * hold]))
        ref.append(sol.y.T)
        x = sol.y[:, -1]
    ref = np.vstack(ref)
    assert ref[:, 2].max() > 2.0 and np.ptp(ref[:, 1]) > 0.05  # it moved
    scale = np.max(np.abs(ref), axis=0)
    rel = np.max(np.abs(got - ref), axis=0) / scale
    assert np.all(rel < 1e-6), f"relative errors (i_d, i_q, omega, theta, phi_r): {rel}"


def test_plant_state_carries_over_and_torque_balance_holds():
    # no disturbance, no friction: u_q = R i_q keeps i_q constant at rest... and torque accelerates
    cfg = preset("paper").replace({"disturbance.cogging": False, "disturbance.flux": False,
                                   "disturbance.gyro": False, "disturbance.friction": False})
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
