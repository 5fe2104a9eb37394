"""Time mprc's simulated loop against a plain Python/SciPy loop and a bare hand-written C loop.

    python benchmarks/bench_simulate.py [--repeat N] [--rounds R] [--scipy-duration S] [--bare-opt O2|O3]

The run: 1 s of the ``paper`` preset, PI only, every disturbance on (cogging, flux harmonics,
gyro torque at a rotor speed of 10000 rpm, friction), speed reference 1 rad/s.

1. mprc: ``mprc.simulate(preset("paper"), Scenario(duration_s=1.0,
   rotor_speed=Profile.constant(10000 * RPM)))``, best of R x N.
2. SciPy: the same loop written in plain Python (docs/loop-structure.md): the plant's
   right-hand side in Python, integrated with ``scipy.integrate.solve_ivp`` (RK45) once per
   50 us current-loop sample with the voltages held, the same PI cascade in Python (current
   PI at 20 kHz with the circular voltage limit, speed PI at 1 kHz, one PWM period of voltage
   delay, ideal speed sample). It is slow, so it simulates ``--scipy-duration`` seconds
   (default 0.05; best of 3) and its time is scaled linearly to 1 s. Its speed trajectory is
   compared with mprc's over the common span, so that both are known to run the same loop.
3. bare C: ``benchmarks/bare_loop.c``, compiled here with the system ``cc -O2`` (``--bare-opt``)
   in a temporary folder and run N times; its speed is compared with mprc's too.
mprc and the bare loop are timed in ``--rounds`` alternating rounds of N runs each, and in the same
rounds ``run_kernel`` with one verdict window per call of the C kernel instead of
``mprc.sim.kernel.WINDOWS_PER_CALL`` (the ratio of the two is printed).

Prints the seconds of each and the ratios scipy/mprc (target >= 250) and mprc/bare_c
(target <= 2). Timing claims live only here: no test asserts on time.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import mprc
from mprc import Profile, Scenario, preset
from mprc.sim.binding import N_CH
from mprc.sim import kernel
from mprc.sim.kernel import run_kernel
from mprc.units import RPM

simulate = mprc.simulate
if not callable(simulate):  # a tree where the submodule mprc/simulate.py shadows the function
    simulate = simulate.simulate

HERE = Path(__file__).resolve().parent
TARGET_SCIPY = 250.0
TARGET_BARE = 2.0


def bench_scenario(duration_s: float = 1.0) -> Scenario:
    return Scenario(duration_s=duration_s, rotor_speed=Profile.constant(10000 * RPM))


def best_of(fn, repeat: int) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


# --------------------------------------------------------------------------------------------
# The loop in plain Python + SciPy
# --------------------------------------------------------------------------------------------


def scipy_loop(cfg, scenario: Scenario, rtol: float = 1e-8, atol: float = 1e-10):
    """Run ``scenario`` with solve_ivp per current-loop sample.

    Returns the speed at every t_k, and the total right-hand-side evaluations and RK45 steps."""
    if (
        cfg["sensors.current_quantization"]
        or cfg["sensors.resolver_quantization"]
        or cfg["sensors.speed_chain"] != "sample"
        or cfg["sampling.speed_delay_ticks"] != 0
    ):
        raise ValueError("the SciPy loop implements the ideal sensors and no iq_ref delay only")
    # plant parameters, the switched-off disturbances at zero (as mprc.sim.kernel.plant_params)
    flux, fric = cfg["disturbance.flux"], cfg["disturbance.friction"]
    p = float(cfg["motor.pole_pairs"])
    R, Ld, Lq = cfg["motor.R_s_ohm"], cfg["motor.L_d_H"], cfg["motor.L_q_H"]
    psi_f = cfg.psi_f_Wb
    harmonics = [(float(r["order"]), r["psi_d_Wb"], r["psi_q_Wb"]) for r in cfg["flux"]] if flux else []
    J = cfg["gimbal.J_kgm2"]
    B = cfg["gimbal.B_Nms_per_rad"] if fric else 0.0
    Tc = cfg["gimbal.T_coulomb_Nm"] if fric else 0.0
    wc, TL = cfg["gimbal.omega_coulomb_rad_s"], cfg["gimbal.T_load_Nm"]
    nco = float(cfg.n_cogging)
    cog = (
        [(r["n"] * nco, r["T_Nm"], r["phase_rad"]) for r in cfg["cogging"]]
        if cfg["disturbance.cogging"]
        else []
    )
    cog += (
        [(float(r["order"]), r["T_Nm"], r["phase_rad"]) for r in cfg["load"]]
        if cfg["disturbance.load"]
        else []
    )
    rotor_torques = (
        [(float(r["order"]), r["JrAr_kgm2"], r["T_Nm"], r["phase_rad"]) for r in cfg.rotor_torques]
        if cfg["disturbance.gyro"]
        else []
    )
    sin, cos, tanh = math.sin, math.cos, math.tanh

    def rhs(t, y, ud, uq, W0, dWdt, t0):
        i_d, i_q, w, th, phr = y
        W = W0 + dWdt * (t - t0)  # Omega(t), linear over the tick
        we, the = p * w, p * th
        pd, pq, dpd, dpq = psi_f, 0.0, 0.0, 0.0
        for k, d, q in harmonics:
            ck, sk = cos(k * the), sin(k * the)
            pd, pq, dpd, dpq = pd + d * ck, pq + q * sk, dpd - k * d * sk, dpq + k * q * ck
        Te = 1.5 * p * ((dpd - pq) * i_d + (dpq + pd) * i_q + (Ld - Lq) * i_d * i_q)
        Td = sum(T * sin(k * th + ph) for k, T, ph in cog) - sum(
            (a * W * W + T) * sin(m * phr + ph) for m, a, T, ph in rotor_torques
        )
        Tf = B * w + Tc * tanh(w / wc)
        return [
            (ud - R * i_d + we * Lq * i_q - we * (dpd - pq)) / Ld,
            (uq - R * i_q - we * Ld * i_d - we * (dpq + pd)) / Lq,
            (Te - TL - Td - Tf) / J,
            w,
            W,
        ]

    # controller
    ti, m = cfg.T_current_s, cfg.speed_divider
    tv = m * ti
    kp_i, ki_i = cfg["current.K_p_V_per_A"], cfg["current.K_i_V_per_As"]
    kp_v, ki_v = cfg["speed.K_p_As_per_rad"], cfg["speed.K_i_A_per_rad"]
    iq_max = cfg["speed.i_q_max_A"]
    vmax = cfg["inverter.V_dc_V"] / math.sqrt(3.0) if cfg["inverter.limit"] else 0.0
    delay = cfg["inverter.delay_periods"]
    n = int(round(scenario.duration_s / ti))
    t = np.arange(n + 1) * ti
    omega_ref = scenario.speed_ref(t[:n])
    rotor = scenario.rotor_speed(t)

    # initial state: the PI loop's steady state at omega_ref(0)
    w0 = float(omega_ref[0])
    iq0 = (TL + B * w0 + Tc * math.tanh(w0 / wc)) / cfg["motor.K_T_Nm_per_A"]
    ud0, uq0 = -p * w0 * Lq * iq0, R * iq0 + p * w0 * psi_f
    y = np.array([0.0, iq0, w0, 0.0, 0.0])
    xv, xd, xq = iq0, ud0, uq0
    iq_ref = iq0
    ucmd = [(ud0, uq0)] * 3
    omega = np.empty(n)
    nfev = nstep = 0
    for k in range(n):
        i_d, i_q, w = y[0], y[1], y[2]
        omega[k] = w
        if k % m == 0:  # speed task, ideal speed sample
            e = omega_ref[k] - w
            xv_prev, xv = xv, xv + ki_v * tv * e
            u = kp_v * e + xv
            out = min(max(u, -iq_max), iq_max)
            if out != u and e * u > 0:
                xv = xv_prev
            iq_ref = out
        ed, eq = -i_d, iq_ref - i_q  # current task, id_ref = 0
        xd_prev, xd = xd, xd + ki_i * ti * ed
        xq_prev, xq = xq, xq + ki_i * ti * eq
        ud, uq = kp_i * ed + xd, kp_i * eq + xq
        mag = math.hypot(ud, uq)
        if vmax > 0 and mag > vmax:  # circular limit, conditional integration
            if ed * ud > 0:
                xd = xd_prev
            if eq * uq > 0:
                xq = xq_prev
            ud, uq = ud * vmax / mag, uq * vmax / mag
        ucmd = [(ud, uq)] + ucmd[:2]  # inverter: command of tick k - delay
        ua, ub = ucmd[delay]
        t0 = k * ti
        sol = solve_ivp(
            rhs,
            (t0, t0 + ti),
            y,
            method="RK45",
            rtol=rtol,
            atol=atol,
            args=(ua, ub, rotor[k], (rotor[k + 1] - rotor[k]) / ti, t0),
        )
        y = sol.y[:, -1]
        nfev += sol.nfev
        nstep += len(sol.t) - 1
    return omega, nfev, nstep


# --------------------------------------------------------------------------------------------
# The bare C loop
# --------------------------------------------------------------------------------------------


def bare_args(cfg, scenario: Scenario) -> list[str]:
    """The parameters of the run for bare_loop.c, as name=value (all passed: nothing folds).

    bare_loop.c is the plant of the built-in presets written out by hand: flux harmonics at the
    electrical orders 6 and 12, cogging harmonics n = 1, 2, ..., the rotor unbalance; a
    configuration with other rows is refused."""
    flux, fric = cfg["disturbance.flux"], cfg["disturbance.friction"]
    orders = [r["order"] for r in cfg["flux"]]
    cog = cfg["cogging"] if cfg["disturbance.cogging"] else ()
    if (
        orders not in ([], [6], [6, 12])
        or [r["n"] for r in cog] != list(range(1, len(cog) + 1))
        or (cfg["load"] and cfg["disturbance.load"])
        or cfg["rotor_torque"]
    ):
        raise ValueError(
            "bare_loop.c models the flux orders 6 and 12, cogging rows n = 1, 2, ... and the "
            "rotor unbalance only"
        )
    psi = {(axis, r["order"]): r[f"psi_{axis}_Wb"] for r in cfg["flux"] for axis in "dq"}
    cog_T = [r["T_Nm"] for r in cog]
    cog_ph = [r["phase_rad"] for r in cog]
    rotor = scenario.rotor_speed(np.array([0.0]))[0]
    v = {
        "pole_pairs": cfg["motor.pole_pairs"],
        "R_s": cfg["motor.R_s_ohm"],
        "L_d": cfg["motor.L_d_H"],
        "L_q": cfg["motor.L_q_H"],
        "psi_f": cfg.psi_f_Wb,
        "K_T": cfg["motor.K_T_Nm_per_A"],
        "J": cfg["gimbal.J_kgm2"],
        "B": cfg["gimbal.B_Nms_per_rad"] if fric else 0.0,
        "T_c": cfg["gimbal.T_coulomb_Nm"] if fric else 0.0,
        "omega_c": cfg["gimbal.omega_coulomb_rad_s"],
        "T_load": cfg["gimbal.T_load_Nm"],
        "n_cogging": cfg.n_cogging,
        "n_cog_harm": len(cog_T),
        "JrAr": cfg["rotor.JrAr_kgm2"] if cfg["disturbance.gyro"] else 0.0,
        "rotor_phase": cfg["rotor.phase_rad"],
        "ts": cfg.T_current_s,
        "speed_divider": cfg.speed_divider,
        "inverter_delay": cfg["inverter.delay_periods"],
        "ticks": int(round(scenario.duration_s / cfg.T_current_s)),
        "kp_i": cfg["current.K_p_V_per_A"],
        "ki_i": cfg["current.K_i_V_per_As"],
        "kp_v": cfg["speed.K_p_As_per_rad"],
        "ki_v": cfg["speed.K_i_A_per_rad"],
        "iq_max": cfg["speed.i_q_max_A"],
        "v_max": cfg["inverter.V_dc_V"] / math.sqrt(3.0) if cfg["inverter.limit"] else 0.0,
        "omega_ref": scenario.speed_ref(np.array([0.0]))[0],
        "rotor_speed": rotor,
    }
    for axis in "dq":
        for k in (6, 12):
            v[f"psi_{axis}{k}"] = psi.get((axis, k), 0.0) if flux else 0.0
    for i, (T, ph) in enumerate(zip(cog_T, cog_ph)):
        v[f"cog_T{i}"], v[f"cog_phase{i}"] = T, ph
    return [f"{k}={float(x)!r}" for k, x in v.items()]


def compile_bare(folder: str, opt: str = "-O2") -> Path:
    """bare_loop.c compiled with the system C compiler into ``folder``."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise RuntimeError(f"no C compiler {cc!r} on PATH")
    exe = Path(folder) / "bare_loop"
    # -ffp-contract=off as mprc's own build (core/CMakeLists.txt): the same arithmetic
    cmd = [cc, opt, "-ffp-contract=off", "-std=c99", str(HERE / "bare_loop.c"), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True)
    return exe


def run_bare(exe: Path, cfg, scenario: Scenario, repeat: int) -> dict[str, float]:
    out = subprocess.run(
        [str(exe), str(repeat)] + bare_args(cfg, scenario), check=True, capture_output=True, text=True
    ).stdout
    vals = dict(line.split() for line in out.splitlines() if line.strip())
    return {k: float(x) for k, x in vals.items()}


# --------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--repeat", type=int, default=10, help="runs of mprc and of the bare C loop (best is kept)"
    )
    ap.add_argument(
        "--scipy-duration",
        type=float,
        default=0.05,
        help="simulated seconds of the SciPy loop (its time is scaled to 1 s)",
    )
    ap.add_argument(
        "--bare-opt",
        default="O2",
        choices=("O2", "O3"),
        help="optimization of the bare C loop (mprc's own build is CMake Release, -O3)",
    )
    ap.add_argument(
        "--rounds",
        type=int,
        default=10,
        help="alternating rounds of mprc and bare C timing (best of all is kept)",
    )
    args = ap.parse_args(argv)
    if args.repeat < 1 or args.rounds < 1 or not 0 < args.scipy_duration <= 1.0:
        ap.error("expected --repeat >= 1, --rounds >= 1 and 0 < --scipy-duration <= 1")

    cfg = preset("paper")
    scenario = bench_scenario(1.0)
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} CPUs")
    print(
        "run: preset 'paper', PI only, cogging + flux + gyro (10000 rpm) + friction, 1 s = "
        f"{round(1.0 / cfg.T_current_s)} ticks\n"
    )

    # mprc and the bare C loop are timed in alternating rounds (best of all): the machine's
    # speed drifts by tens of percent over seconds, and a ratio of two timings taken far
    # apart would show that drift
    simulate(cfg, scenario)  # warm up: load the core, first-touch pages
    t_mprc = t_kernel = t_one = t_bare = math.inf
    per_call = kernel.WINDOWS_PER_CALL
    with tempfile.TemporaryDirectory() as tmp:
        exe = compile_bare(tmp, "-" + args.bare_opt)
        for _ in range(args.rounds):
            t, res = best_of(lambda: simulate(cfg, scenario), args.repeat)
            t_mprc = min(t_mprc, t)
            t_kernel = min(t_kernel, best_of(lambda: run_kernel(cfg, scenario), args.repeat)[0])
            kernel.WINDOWS_PER_CALL = 1  # the reference: one verdict window per call of the C kernel
            t_one = min(t_one, best_of(lambda: run_kernel(cfg, scenario), args.repeat)[0])
            kernel.WINDOWS_PER_CALL = per_call
            bare = run_bare(exe, cfg, scenario, args.repeat)
            t_bare = min(t_bare, bare["best_s"])
    omega_mprc = res["omega_rad_s"]
    dw_bare = abs(bare["omega_last_tick_rad_s"] - float(omega_mprc[-1]))

    # the SciPy loop, on a shorter span, scaled to 1 s
    d = args.scipy_duration
    n_sp = min(3, args.repeat)
    t_sp_run, (omega_sp, nfev, nstep) = best_of(lambda: scipy_loop(cfg, bench_scenario(d)), n_sp)
    t_sp = t_sp_run * (1.0 / d)
    dw_sp = float(np.max(np.abs(omega_sp - omega_mprc[: len(omega_sp)])))

    print(
        f"SciPy loop: simulated {d:g} s ({len(omega_sp)} solve_ivp calls, RK45 rtol 1e-8: "
        f"{nstep / len(omega_sp):.2f} steps, {nfev / len(omega_sp):.1f} evaluations per call) in "
        f"{t_sp_run:.3f} s (best of {n_sp})" + (f", scaled linearly to 1 s: {t_sp:.2f} s" if d != 1.0 else "")
    )
    print(
        f"  max |omega_scipy - omega_mprc| over the common {d:g} s: {dw_sp:.3e} rad/s "
        f"(speed {omega_mprc[: len(omega_sp)].min():.6f}..{omega_mprc[: len(omega_sp)].max():.6f} rad/s)"
    )
    print(
        f"bare C: {exe.name} (cc -{args.bare_opt}), records nothing (mprc records {N_CH} channels "
        f"per tick); "
        f"|omega_bare - omega_mprc| at the last tick: "
        f"{dw_bare:.3e} rad/s ({'bit-identical' if dw_bare == 0 else 'differs'})\n"
    )

    best = f"best of {args.rounds} x {args.repeat}"
    rows = [
        (f"mprc.simulate ({best})", t_mprc),
        (f"  of which run_kernel ({best})", t_kernel),
        (f"  run_kernel, 1 window per call ({best})", t_one),
        (f"SciPy loop ({d:g} s scaled to 1 s)" if d != 1.0 else "SciPy loop (1 s)", t_sp),
        (f"bare C loop, cc -{args.bare_opt} ({best})", t_bare),
    ]
    print(f"{'1 s simulated':<50}{'seconds':>12}")
    for name, sec in rows:
        print(f"{name:<50}{sec:>12.6f}")
    r_sp, r_bare = t_sp / t_mprc, t_mprc / t_bare
    print()
    print(
        f"scipy/mprc  = {r_sp:8.1f}   target >= {TARGET_SCIPY:g}: {'met' if r_sp >= TARGET_SCIPY else 'NOT met'}"
    )
    print(
        f"mprc/bare_c = {r_bare:8.2f}   target <= {TARGET_BARE:g}: {'met' if r_bare <= TARGET_BARE else 'NOT met'}"
    )
    print(f"run_kernel, 1 window per call / {per_call} (the default) = {t_one / t_kernel:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
