"""The reproduction report: one self-contained HTML page and a Markdown summary beside the PNGs."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import numpy as np

from mprc.harmonics import fit_harmonics
from mprc.studies.reproduction.paper import CONTRADICTIONS, EXPERIMENT, SIMULATION, TABLE3, TABLE4
from mprc.studies.reproduction.reproduce import PAPER_SIM, Reproduction
from mprc.units import RPM
from mprc.tables import CSS, Table, decibels, engineering, prose_html

__all__ = ["write_report", "tables"]


def _speed(x: float | None) -> str:
    """A speed or a speed amplitude [rad/s], as every one in the report."""
    return engineering(x, "rad/s")


def _current(x: float | None) -> str:
    """A current amplitude [A]."""
    return engineering(x, "A")


def _torque(x: float | None) -> str:
    """A torque [N m]."""
    return engineering(x, "N m")


def _frequency(w_rad_s: float) -> str:
    """A frequency [rad/s], to 4 significant digits."""
    return f"{w_rad_s:.4g} rad/s"


def _speed_range(lo: float, hi: float) -> str:
    """A range of speeds [rad/s], to 0.1 mrad/s."""
    return f"{lo:.4f}-{hi:.4f} rad/s"


def _gain(x: float) -> str:
    """A resonator gain, in the unit of its field."""
    return engineering(x, "", prefix=False)


def _db(after: float, before: float) -> str:
    """The change from ``before`` to ``after``, in dB."""
    return decibels(20 * math.log10(after / before))


def _harmonic_table(rep: Reproduction, number: int) -> Table:
    case, paper_rows = ("case2", TABLE3) if number == 3 else ("case3", TABLE4)
    ideal = rep.case2 if number == 3 else rep.case3
    real = rep.realistic[case]
    rows = []
    pi_exp = {rpm: list(amps.values()) for method, rpm, amps in paper_rows if method == "PI"}
    for method, rpm, exp_amps in paper_rows:
        for i, (w, a_exp) in enumerate(zip(ideal[rpm].freqs_rad_s, exp_amps.values())):
            a_ideal, a_real = ideal[rpm].harmonics[method][i], real[rpm].harmonics[method][i]
            paper_sim = PAPER_SIM[(case, (60.0 if case == "case2" else 0.6) if i == 0 else rpm)]
            cells = [
                method,
                f"{rpm}",
                _frequency(w),
                _speed(a_ideal),
                _speed(paper_sim) if method == "PI" else "~0",
                _speed(a_real),
                _speed(a_exp),
            ]
            if method == "MPRC+PI":
                real_db = _db(a_real, real[rpm].harmonics["PI"][i])
                if case == "case3" and i == 0 and _within_noise(rep.floor[rpm]):
                    real_db += " (fit noise: see below)"
                cells += [_db(a_ideal, ideal[rpm].harmonics["PI"][i]), real_db, _db(a_exp, pi_exp[rpm][i])]
            else:
                cells += ["", "", ""]
            rows.append(cells)
    title = (
        f"Table {number}: speed harmonics, case {2 if number == 3 else 3} "
        f"(omega = {_speed(1.0 if number == 3 else 0.01)})"
    )
    return Table(
        title,
        [
            "method",
            "rotor rpm",
            "frequency",
            "mprc (ideal)",
            "paper sim.",
            "mprc (realistic)",
            "paper exp.",
            "mprc change",
            "mprc realistic change",
            "paper exp. change",
        ],
        rows,
        f"Amplitudes of the plant's true speed; changes: MPRC+PI against PI. mprc (ideal): ideal sensors, "
        f"disturbances calibrated to the paper's simulation; mprc (realistic): {_sensors(rep)}, "
        f"disturbances calibrated to Table 3. The paper's simulation gives "
        "peak-to-peak values (halved here) and says MPRC reduces them 'almost to zero'.",
    )


def _within_noise(check: dict) -> bool:
    """Whether the realistic case 3's PI and MPRC+PI fits in the table's window differ by less than
    twice the spread of that difference (``mprc.studies.reproduction.cases.run_floor_check``, resolver quantization on)."""
    on = check["resolver_quantization"]["on"]
    spread = math.hypot(on["PI"]["sd"], on["MPRC+PI"]["sd"])
    return abs(on["MPRC+PI"]["table_window"] - on["PI"]["table_window"]) < 2 * spread


def _floor_table(rep: Reproduction) -> Table:
    rows = []
    for rpm, check in sorted(rep.floor.items()):
        for state in ("on", "off"):
            for method, v in check["resolver_quantization"][state].items():
                rows.append(
                    [
                        f"{rpm}",
                        state,
                        method,
                        _speed(v["table_window"]),
                        f"{_speed(v['mean'])} +- {_speed(v['sd'])} ({len(v['windows'])})",
                        _speed(v["whole"]),
                        _speed(v["lf_true_rms"]),
                        _speed(v["lf_sensor_error_rms"]),
                        f"{v['lf_correlation']:+.2f}",
                    ]
                )
    check = next(iter(rep.floor.values()))
    lo, hi = check["band_rad_s"]
    return Table(
        f"Table 4's {_frequency(check['frequency_rad_s'])} component with the paper's sensors: the fit and the "
        f"noise under it",
        [
            "rotor rpm",
            "resolver quantization",
            "method",
            "fit, table's window",
            f"mean +- sd of {check['window_s']:g} s windows (count)",
            "fit, whole run",
            f"true speed wander rms, {lo:g}-{_frequency(hi)}",
            f"speed chain error rms, {lo:g}-{_frequency(hi)}",
            "correlation",
        ],
        rows,
        "Case 3 with realistic sensors rerun longer (mprc.studies.reproduction.cases.run_floor_check); its first window is the "
        "table's. Wander: the true speed less its fitted components, band-passed; speed chain error: "
        "the measured speed the loop uses less the true speed, band-passed.",
    )


def _floor_text(rep: Reproduction) -> str:
    """What the realistic Table 4 row's 0.6 rad/s change is made of, from ``rep.floor``."""
    parts = []
    for rpm, check in sorted(rep.floor.items()):
        on, off = check["resolver_quantization"]["on"], check["resolver_quantization"]["off"]
        parts.append(
            f"at {rpm} rpm the table's change is {_db(on['MPRC+PI']['table_window'], on['PI']['table_window'])}; "
            f"without the resolver quantization the component is {_speed(off['PI']['mean'])} (PI) and "
            f"{_speed(off['MPRC+PI']['mean'])} (MPRC+PI), {_db(off['MPRC+PI']['mean'], off['PI']['mean'])}, its "
            f"{check['window_s']:g} s estimate steady to {_speed(max(off['PI']['sd'], off['MPRC+PI']['sd']))}; with it the "
            f"estimate scatters with sd {_speed(on['PI']['sd'])} and {_speed(on['MPRC+PI']['sd'])} from window to window "
            f"(from {_speed(min(on['PI']['windows'] + on['MPRC+PI']['windows']))} to "
            f"{_speed(max(on['PI']['windows'] + on['MPRC+PI']['windows']))}), and the speed chain's error in "
            f"{check['band_rad_s'][0]:g}-{_frequency(check['band_rad_s'][1])} is {_speed(on['PI']['lf_sensor_error_rms'])} and "
            f"{_speed(on['MPRC+PI']['lf_sensor_error_rms'])} rms "
            f"({_db(on['MPRC+PI']['lf_sensor_error_rms'], on['PI']['lf_sensor_error_rms'])}; without the quantization: "
            f"{_speed(off['PI']['lf_sensor_error_rms'])}), "
            f"correlated {on['PI']['lf_correlation']:+.2f} and {on['MPRC+PI']['lf_correlation']:+.2f} with the true "
            f"speed's wander there"
        )
    w = next(iter(rep.floor.values()))["frequency_rad_s"]
    return (
        f"Table 4's {_frequency(w)} row with the paper's sensors: no resonator runs at {_frequency(w)} (at {_speed(0.01)} the "
        f"gimbal-speed resonators are faded out), and the MPRC+PI-against-PI change there is noise of the fit, "
        f"not a loop effect: " + "; ".join(parts) + ". So the 20-bit resolver's quantization, through the "
        f"tracking observer, puts a low-frequency error into the measured speed; the loop holds the measured speed "
        f"at its reference and so moves the true speed by minus that error. This wander is broadband, larger than "
        f"the component, and about the same under PI and MPRC+PI, so one window's fit is a draw from it. Without it the rotor resonator leaves the component unchanged: it "
        f"converts nothing into {_frequency(w)}."
    )


def _ranges_table(rep: Reproduction) -> Table:
    rows = []
    for case, runs, sim_key, real_runs in (
        ("case 2", rep.case2, "case2_range", rep.realistic["case2"]),
        ("case 3", rep.case3, "case3_range", rep.realistic["case3"]),
    ):
        for rpm in (10000, 6000):
            lo, hi = runs[rpm].extra["PI"]["speed_range_rad_s"]
            rlo, rhi = real_runs[rpm].extra["PI"]["speed_range_rad_s"]
            exp = EXPERIMENT["case2_range"].get(rpm) if case == "case 2" else None
            rows.append(
                [
                    case,
                    f"{rpm}",
                    _speed_range(*SIMULATION[sim_key][rpm]),
                    _speed_range(lo, hi),
                    _speed_range(*exp) if exp else "-",
                    _speed_range(rlo, rhi),
                ]
            )
    return Table(
        "Speed ranges under PI",
        ["case", "rotor rpm", "paper sim.", "mprc (ideal)", "paper exp.", "mprc (realistic)"],
        rows,
        "The paper's case 3 ranges look like typos (see below): 0.0009-0.0191 and 0.0049-0.0151 "
        "would match its own harmonic amplitudes.",
    )


def _case1_table(rep: Reproduction) -> Table:
    e = rep.case1.extra
    rows = []
    for quantity, key in (("i_d", "id_A"), ("i_q_ref - i_q", "iq_error_A"), ("i_q", "iq_A")):
        for i, w in enumerate(rep.case1.freqs_rad_s):
            rows.append(
                [
                    quantity,
                    _frequency(w),
                    _current(e["PI"][key][i]),
                    _current(e["MPRC+PI"][key][i]),
                    _db(e["MPRC+PI"][key][i], e["PI"][key][i]),
                ]
            )
    pp_pi = 2 * e["PI"]["id_A"][0]
    return Table(
        "Case 1: current harmonics, current PI against current MPRC+PI",
        ["signal", "frequency", "current PI", "current MPRC+PI", "change"],
        rows,
        f"i_q keeps the 60 omega current that the speed loop asks for against the cogging torque; "
        f"the current MPRC removes the tracking error. The paper quotes an i_d ripple of "
        f"{_current(SIMULATION['case1_id_pp_A'])} p-p (simulation) and {_current(EXPERIMENT['case1_id_pp_A'])} p-p "
        f"(experiment); mprc's flux harmonics give {_current(pp_pi)} p-p (see the contradictions). "
        f"Speed p-p: paper {_speed(SIMULATION['case1_speed_pp']['PI'])} / "
        f"{_speed(SIMULATION['case1_speed_pp']['MPRC+PI'])}, "
        f"mprc {_speed(e['PI']['speed_pp_rad_s'])} / {_speed(e['MPRC+PI']['speed_pp_rad_s'])}.",
    )


def _case4_table(rep: Reproduction) -> Table:
    e = rep.case4.extra
    return Table(
        "Case 4: maximum tracking error",
        ["controller", "mprc (ideal)", "paper exp."],
        [
            ["PI", _speed(e["PI"]["max_error_rad_s"]), _speed(EXPERIMENT["case4_max_error"]["PI"])],
            [
                "MPRC+PI",
                _speed(e["MPRC+PI"]["max_error_rad_s"]),
                _speed(EXPERIMENT["case4_max_error"]["MPRC+PI"]),
            ],
        ],
        "Over the steady window after the MPRC has converged. The paper's experiment has the "
        "larger, experiment-calibrated disturbances and real sensors.",
    )


def _torque_table(rep: Reproduction) -> Table:
    jr = rep.config["rotor.J_r_kgm2"]
    rows = []
    for rpm, run in sorted(rep.case2.items()):
        h = jr * rpm * RPM
        for label in ("PI", "MPRC+PI"):
            amps = run.harmonics[label]
            rows.append(
                [
                    f"{rpm}",
                    label,
                    f"{h:.1f}",
                    _torque(h * amps[0]),
                    _torque(h * amps[1]),
                    _torque(h * run.extra[label]["max_error_rad_s"]),
                ]
            )
    return Table(
        "CMG output-torque error M = H x omega, case 2",
        ["rotor rpm", "controller", "H [N m s]", "at 60 omega", "at Omega", "max |H (omega - omega_ref)|"],
        rows,
        f"H = J_r Omega with J_r = {jr} kg m^2 (assumed, rotor.J_r_kgm2).",
    )


def _calibration_table(rep: Reproduction) -> Table:
    rows = []
    for name, cal in rep.calibrations.items():
        rows.append(
            [
                name,
                _torque(cal.cogging_T_Nm),
                engineering(cal.JrAr_kgm2[6000], "kg m^2", prefix=False),
                engineering(cal.JrAr_kgm2[10000], "kg m^2", prefix=False),
                ", ".join(f"{k}: {_speed(v)}" for k, v in cal.targets_rad_s.items()),
            ]
        )
    return Table(
        "Calibrated disturbances",
        [
            "calibrated to",
            "60 omega torque",
            "J_r A_r at 6000 rpm",
            "J_r A_r at 10000 rpm",
            "PI speed amplitudes targeted",
        ],
        rows,
        "Each amplitude is a paper PI ripple divided by the discrete loop's |torque -> true speed| "
        "(mprc.studies.reproduction.disturbance_calibration). The simulation calibration runs on ideal sensors, the experiment's on "
        "the realistic ones.",
    )


def _design_tables(rep: Reproduction) -> list[Table]:
    d = rep.design
    rows = []
    for name, r in d["resonators"].items():
        rows.append(
            [
                name,
                f"{r['margin_paper_min_deg']['value']:.1f} at {r['margin_paper_min_deg']['at_rad_s']:.4g}",
                f"{r['margin_auto_min_deg']['value']:.1f} at {r['margin_auto_min_deg']['at_rad_s']:.4g}",
                _gain(r["largest_stable_eps_paper"]),
                _gain(r["largest_stable_eps"]),
                r["stable_eps"]["field"],
            ]
        )
    worst = d["worst"]
    verdict = "stable" if d["stable"] else "UNSTABLE"
    chains = [
        [
            chain,
            f"{c['speed_pi']['phase_margin_deg']:.1f}",
            f"{c['speed_ext_1']['margin_paper_min_deg']['value']:.1f}",
            f"{c['speed_ext_1']['largest_stable_eps_paper_min']['value']:.3g}",
        ]
        for chain, c in d["chains"].items()
    ]
    return [
        Table(
            f"Stability of the resonators (discrete 1 kHz / 20 kHz model): the loop is {verdict} over "
            f"the envelope",
            [
                "resonator",
                "least margin, paper schedule [deg at rad/s]",
                "least margin, auto schedule [deg at rad/s]",
                "largest stable eps, paper schedule",
                "largest stable eps, auto schedule",
                "gain field",
            ],
            rows,
            f"Margin: 90 deg - |arg G'(w0) + theta| (eqs. 23, 33) on the discrete loop. Frozen-frequency "
            f"eigenvalue scan of the complete loop over omega 0.1-2 rad/s and Omega 0-1100 rad/s with the "
            f"configured gains and the automatic schedules: worst spectral radius {worst['spectral_radius']:.5f} "
            f"at omega = {worst['omega_rad_s']:g} rad/s, Omega = {worst['Omega_rad_s']:g} rad/s ({worst['mode']}).",
        ),
        _paper_gains_table(rep),
        Table(
            "The paper's gains on each speed-measurement chain",
            [
                "speed chain",
                "speed PI phase margin [deg]",
                "rotor resonator least margin, paper schedule [deg]",
                "largest stable eps_Omega, paper schedule",
            ],
            chains,
            "A quick model with a continuous current loop under a 1 kHz hold puts the eps_Omega limit near 0.1 "
            "and has the paper's 0.6 diverge; the loop the simulator runs (20 kHz current loop, speed sampled "
            "and used at once) keeps 0.6 stable, below a limit near 0.8-1 that the simulator confirms.",
        ),
    ]


def _paper_gains_table(rep: Reproduction) -> Table:
    g = rep.paper_gains
    w = g["worst"]
    verdict = "stable" if g["stable"] else "UNSTABLE"
    return Table(
        f"The paper's gains and schedules (34)-(36), eps_Omega = 0.6: {verdict} over the envelope",
        [
            "worst point",
            "spectral radius",
            "dominant mode",
            "simulated speed p-p, paper gains [rad/s]",
            f"simulated speed p-p, eps_Omega = {rep.config['mprc.eps_Omega']:g} [rad/s]",
        ],
        [
            [
                f"omega = {w['omega_rad_s']:g} rad/s, Omega = {w['Omega_rad_s']:g} rad/s",
                f"{w['spectral_radius']:.4f}",
                str(w["mode"]),
                _speed(g["simulated_pp_rad_s"]),
                _speed(g["config_pp_rad_s"]),
            ]
        ],
        "Frozen-frequency eigenvalues of the complete discrete loop with every resonator; the simulator "
        "is run at the worst point (MPRC on at 0.25 s, p-p over 2-3 s). Just above the paper's switch "
        "of theta_Omega to +pi/2 at 910 rad/s the gyro-torque resonator at 0.6 is too strong for the "
        f"1 kHz loop. With eps_Omega = {rep.config['mprc.eps_Omega']:g} the paper's schedules keep the whole "
        f"envelope {'stable' if g['config_stable'] else 'UNSTABLE'}, as the automatic ones do.",
    )


def _pi_forms_table(rep: Reproduction) -> Table:
    """The paper's gains under each PI discretization (`mprc.analysis.pi_forms.pi_form_table`)."""
    t = rep.pi_forms
    eps = t["eps_Omega"]
    rows = []
    for form, r in t["forms"].items():
        cells = [form, f"{r['speed_pi_phase_margin_deg']:.1f}"]
        cells += [
            f"{p['spectral_radius']:.4f}, {'stable' if p['stable'] else 'UNSTABLE'}" for p in r["points"]
        ]
        cells += [
            f"{p['largest_stable_eps_Omega']:.3g} ({p['largest_stable_eps_Omega_alone']:.3g})"
            for p in r["points"]
        ]
        w = r["envelope_worst"]
        cells.append(
            ("stable" if r["envelope_stable"] else "UNSTABLE")
            + f", worst {w['spectral_radius']:.4f} at omega = {w['omega_rad_s']:g}, Omega = {w['Omega_rad_s']:g} rad/s"
        )
        rows.append(cells)
    speeds = [
        f"{p['Omega_rad_s']:.0f} rad/s ({p['Omega_rad_s'] / RPM:.0f} rpm)"
        for p in next(iter(t["forms"].values()))["points"]
    ]
    verdicts = {form: all(p["stable"] for p in r["points"]) for form, r in t["forms"].items()}
    stable_in = [f for f, ok in verdicts.items() if ok] or ["none"]
    return Table(
        f"The PI discretization decides the verdict on the paper's eps_Omega = {eps:g}: stable at both rotor "
        f"speeds under {', '.join(stable_in)}",
        [
            "PI form (current and speed)",
            "speed PI phase margin [deg]",
            *[f"eps_Omega = {eps:g} at {s}: spectral radius" for s in speeds],
            *[f"largest stable eps_Omega at {s} (rotor resonator alone)" for s in speeds],
            f"envelope with eps_Omega = {eps:g}",
        ],
        rows,
        "The paper does not say how its DSP discretized the PIs C(s) = Kp + Ki/s; mprc simulates the form "
        "of current.form and speed.form (default backward: x[n] = x[n-1] + Ki Ts e[n], u[n] = Kp e[n] + "
        "x[n]; forward: u[n] = Kp e[n] + x[n-1], then the update; tustin: x[n] = x[n-1] + Ki Ts (e[n] + "
        f"e[n-1])/2). Computed on the discrete loop the simulator runs (mprc.analysis.pi_forms), paper "
        f"preset, omega = {t['omega_rad_s']:g} rad/s, every resonator on with the paper's schedules; the "
        "largest stable eps_Omega is the first crossing of the unit circle from 0 with the other "
        "resonators in the loop (in brackets: the rotor resonator alone beside PI, as in the design "
        "table). tests/test_pi_forms.py checks the limits in the simulator (0.9 times settles, 1.1 times "
        "does not). The envelope column is the frozen-frequency scan over omega 0.1-2 rad/s, Omega "
        "0-1100 rad/s: with schedule (36) the rotor resonator at 0.6 is unstable just above 910 rad/s "
        "whatever the form.",
    )


def _sensors(rep: Reproduction) -> str:
    """The realistic sensors, in words, from their configuration."""
    c = rep.realistic_config
    return (
        f"{c['sensors.current_adc_bits']}-bit current ADC, {c['sensors.resolver_bits']}-bit resolver, speed from a "
        f"tracking observer at {_frequency(c['sensors.observer_bandwidth_rad_s'])}"
    )


def _candidate(rep: Reproduction, name_start: str) -> dict:
    return next(c for c in rep.suppression_gap["candidates"] if c["name"].startswith(name_start))


def _realistic_text(rep: Reproduction) -> str:
    run, ideal = rep.realistic["case2"][10000], rep.case2[10000]
    m = run.mprc.t_s >= run.mprc.steady_window_s[0]
    noise = float(np.std(run.mprc["omega_rad_s"][m] - 1.0))
    sup = run.suppression_db()
    bits = rep.realistic_config["sensors.resolver_bits"]
    finer = _candidate(rep, "resolver of 23 bits")["by_rpm"]
    return (
        f"With the paper's sensors ({_sensors(rep)}) the MPRC changes the 60 rad/s and 1047 rad/s harmonics at "
        f"10000 rpm by {decibels(sup[0])} and {decibels(sup[1])} (ideal sensors: "
        f"{decibels(ideal.suppression_db()[0])} and {decibels(ideal.suppression_db()[1])}), but the speed keeps a "
        f"broadband error of {_speed(noise)} rms: the resolver's {engineering(2 * math.pi / 2**bits, 'rad')} "
        f"steps, differentiated by the observer, enter the speed loop as noise that no resonator removes. The "
        f"paper's experiment shows a smaller floor (within +-{_speed(EXPERIMENT['case2_mprc_error'])} under "
        f"MPRC+PI, section 4.3): its twin-channel resolver's speed must be finer than {bits} bits per turn "
        f"differentiated at this bandwidth (with a 23-bit resolver mprc's largest MPRC+PI error is "
        f"{_speed(finer['6000']['mprc_max_error_rad_s'])} at 6000 rpm and "
        f"{_speed(finer['10000']['mprc_max_error_rad_s'])} at 10000 rpm)."
    )


def _paper_changes() -> dict[tuple[int, int], float]:
    """Table 3's MPRC+PI-against-PI changes [dB], by (rotor rpm, harmonic index: 0 for 60 omega, 1 for Omega)."""
    amps = {(method, rpm): list(a.values()) for method, rpm, a in TABLE3}
    return {
        (rpm, i): 20 * math.log10(amps[("MPRC+PI", rpm)][i] / amps[("PI", rpm)][i])
        for _, rpm, _ in TABLE3
        for i in (0, 1)
    }


def _harmonic_labels(rep: Reproduction) -> list[tuple[int, int, str]]:
    """(rotor rpm, harmonic index, label) of Table 3's four changes."""
    return [
        (rpm, i, f"{_frequency(rep.case2[rpm].freqs_rad_s[i])} at {rpm} rpm")
        for rpm in sorted(rep.case2)
        for i in (0, 1)
    ]


def _headline(rep: Reproduction) -> tuple[str, Table]:
    """The result first: what MPRC+PI achieves against PI on case 2, beside the paper's experiment."""
    paper = _paper_changes()
    rows, ideal, real = [], [], []
    for rpm, i, label in _harmonic_labels(rep):
        a, b = rep.case2[rpm].suppression_db()[i], rep.realistic["case2"][rpm].suppression_db()[i]
        ideal.append(a)
        real.append(b)
        rows.append([label, decibels(a), decibels(b), decibels(paper[(rpm, i)])])
    c4 = rep.case4.extra
    span = lambda xs: f"{decibels(max(xs))} to {decibels(min(xs))}"  # noqa: E731
    text = (
        f"On the paper's case 2 (omega = {_speed(1.0)}, rotor at 6000 and 10000 rpm) mprc's MPRC+PI changes the "
        f"harmonics it targets by {span(ideal)} against PI with ideal sensors and by {span(real)} with the "
        f"paper's sensors; the paper's experiment (Table 3) reports {span(list(paper.values()))}, and its "
        f"simulation (section 4.2) that they fall almost to zero. In case 4 (a 3 Hz reference) the largest "
        f"tracking error falls from {_speed(c4['PI']['max_error_rad_s'])} under PI to "
        f"{_speed(c4['MPRC+PI']['max_error_rad_s'])} (paper's experiment, Figure 16: "
        f"{_speed(EXPERIMENT['case4_max_error']['PI'])} to {_speed(EXPERIMENT['case4_max_error']['MPRC+PI'])}). "
        f"Why the realistic-sensor suppression is deeper than the paper's: see the section below."
    )
    return text, Table(
        "MPRC+PI against PI, case 2 (Table 3): change of each targeted harmonic of the speed",
        ["harmonic", "mprc, ideal sensors", "mprc, paper's sensors", "paper's experiment (Table 3)"],
        rows,
        "Ideal sensors: disturbances calibrated to the paper's simulation; the paper's sensors: "
        f"{_sensors(rep)}, disturbances calibrated to Table 3's PI values.",
    )


#: how close to a paper's change a candidate's must come to reach the paper's level [dB]
LEVEL_MARGIN_DB = 3.0
#: how far above the as-modelled run's largest speed error a candidate's may be and still be the paper's reason
#: (its harmonics then stand out of the speed error, not buried under a broadband one raised by the candidate)
CONSISTENT_ERROR_FACTOR = 2.0


def _reaches(changes: list[float], paper: list[float]) -> bool:
    """Whether every change is no deeper than the paper's deepest by more than `LEVEL_MARGIN_DB`."""
    return min(changes) >= min(paper) - LEVEL_MARGIN_DB


def _gap(rep: Reproduction) -> tuple[Table, str]:
    """The candidate imperfections' table and what it shows (`mprc.studies.reproduction.suppression_gap`)."""
    paper = _paper_changes()
    labels = _harmonic_labels(rep)
    bound = EXPERIMENT["case2_mprc_error"]
    rows, reach, modelled, modelled_error = [], [], None, None
    for c in rep.suppression_gap["candidates"]:  # the configuration as modelled first
        changes = [c["by_rpm"][str(rpm)]["change_dB"][i] for rpm, i, _ in labels]
        errors = [c["by_rpm"][str(rpm)]["mprc_max_error_rad_s"] for rpm in sorted(rep.case2)]
        modelled = modelled or changes
        modelled_error = modelled_error or max(errors)
        shift = sum(changes) / len(changes) - sum(modelled) / len(modelled)
        ok = _reaches(changes, list(paper.values()))
        if ok:
            reach.append((c["name"], shift, max(errors)))
        rows.append(
            [
                c["name"],
                *map(decibels, changes),
                decibels(shift),
                " / ".join(map(_speed, errors)),
                "yes" if ok else "no",
            ]
        )
    for d in rep.suppression_gap["detuning"]:
        for i, what in ((0, "60 omega"), (1, "Omega")):
            changes = [d["by_rpm"][str(rpm)]["change_dB"][i] if j == i else None for rpm, j, _ in labels]
            rows.append(
                [
                    f"{what} resonator {100 * d['error']:g} % off its harmonic's frequency (linear model)",
                    *("" if x is None else decibels(x) for x in changes),
                    "",
                    "-",
                    "",
                ]
            )
    table = Table(
        "Case 2 with the paper's sensors and one candidate imperfection each: MPRC+PI against PI",
        [
            "candidate",
            *(label for *_, label in labels),
            "mean shift from as modelled",
            "largest MPRC+PI speed error, 6000 / 10000 rpm",
            "at the paper's level",
        ],
        rows
        + [
            [
                "paper's experiment (Table 3, section 4.3)",
                *(decibels(paper[(rpm, i)]) for rpm, i, _ in labels),
                "",
                f"+-{_speed(bound)}",
                "",
            ]
        ],
        f"Simulated runs of mprc.studies.reproduction.suppression_gap, made by this command; at the paper's level: "
        f"none of the four changes deeper than the paper's deepest by more than {LEVEL_MARGIN_DB:.1f} dB. The "
        f"detuned rows come from the linear loop model with that speed resonator frozen off its "
        f"frequency (the simulator's resonators follow the exact speeds).",
    )
    consistent = [name for name, _, err in reach if err <= CONSISTENT_ERROR_FACTOR * modelled_error]
    if reach:
        found = "; ".join(
            f"{name} (mean shift {decibels(shift)}, largest error {_speed(err)}: "
            f"{err / modelled_error:.1f} times the as-modelled run's, {err / bound:.0f} times the paper's)"
            for name, shift, err in reach
        )
        verdict = (
            f"Of the imperfections simulated, these bring the suppression to the paper's level: {found}. "
        )
        modelled_text = (
            f"the as-modelled run's largest speed error, {_speed(modelled_error)} (itself "
            f"{modelled_error / bound:.1f} times the paper's +-{_speed(bound)})"
        )
        verdict += (
            f"Of them, these keep the speed error within {CONSISTENT_ERROR_FACTOR:g} times {modelled_text}: "
            f"{', '.join(consistent)}."
            if consistent
            else f"Each does so only by raising the speed error to more than {CONSISTENT_ERROR_FACTOR:g} times "
            f"{modelled_text}, burying the harmonics under a broadband error, so none of them is the paper's "
            f"reason: its residual harmonics stand out of a speed error smaller than the as-modelled run's."
        )
    else:
        verdict = "None of the imperfections simulated brings the suppression to the paper's level."
    detuned = {d["error"]: d["by_rpm"] for d in rep.suppression_gap["detuning"]}
    largest = max(detuned)
    omega = [detuned[largest][str(rpm)]["change_dB"][1] for rpm in sorted(rep.case2)]
    text = (
        f"{verdict} A constant error of the resonant frequency leaves, in mprc's linear model, "
        + ", ".join(
            f"{decibels(detuned[e]['10000']['change_dB'][1])} at {100 * e:g} %" for e in sorted(detuned)
        )
        + f" of the 10000 rpm rotor harmonic, and at {100 * largest:g} % {', '.join(map(decibels, omega))} of the "
        f"rotor harmonics at {' and '.join(map(str, sorted(rep.case2)))} rpm, against the paper's experiment's "
        f"{', '.join(decibels(paper[(rpm, 1)]) for rpm in sorted(rep.case2))} (Table 3): the paper's level of the "
        f"rotor harmonics needs an error of a few per cent in the rotor speed the resonator is tuned by, and "
        f"it would not explain the 60 omega harmonic, whose frequency "
        f"comes from the gimbal speed the loop holds. So the reason cannot be known from the paper, and the "
        f"candidates stay candidates: such a frequency error or a rippling rotor speed for the rotor harmonic; "
        f"imperfections mprc does not model: sensor noise beyond quantization, the resolver's own errors, "
        f"offset, gain error and noise of the current ADC, disturbances that are not periodic; the paper's "
        f"gains, schedules and arithmetic as its DSP ran them, which it states only in part; and how its Table 3 "
        f"was computed from the measured speed (window and method are not given)."
    )
    return table, text


def tables(rep: Reproduction) -> list[Table]:
    return [
        _calibration_table(rep),
        _harmonic_table(rep, 3),
        _harmonic_table(rep, 4),
        _floor_table(rep),
        _ranges_table(rep),
        _case1_table(rep),
        _case4_table(rep),
        _torque_table(rep),
        *_design_tables(rep),
        _pi_forms_table(rep),
    ]


_CAPTIONS = {
    "fig8_bode": "Figure 8: Bode plots of G'cq0 and G'cv0, continuous and discrete.",
    "schedules": "Phase schedules against the plant phase, with the +-90 degree admissible band.",
    "stability_map": "Stability of the complete discrete loop over (omega, Omega), each panel with one set of "
    "schedules: the colour is the slowest mode's time constant -T/ln(rho) (red where the "
    "spectral radius rho >= 1: unstable); circles on the automatic schedules' panel mark the "
    "points where MPRC+PI is predicted to need more voltage or current than the limits "
    "(mprc.analysis.saturation).",
    "root_locus": "Root loci of the resonant modes as eps grows, paper and automatic schedules (mprc design).",
    "fig12_case4": "Figure 12: case 4, the 3 Hz sine reference of amplitude 1 rad/s, PI against MPRC+PI "
    "(resonators on at 0.5 s): speed and tracking error.",
    "realistic": "Case 2 at 10000 rpm with ideal and with realistic sensors.",
}


def _captions(rep: Reproduction) -> dict[str, str]:
    """The figures' captions; those of Figures 9-11 say what their spectra show beside the tables."""
    run = rep.case1
    t0, t1 = run.mprc.steady_window_s
    t1 = min(t1, float(run.mprc.t_s[-1]))
    short = (t0, t1 - 0.1 * (t1 - t0))
    freqs = [run.freqs_rad_s[0] * n for n in (1, 2, 3, 4)]  # as the table's fit (run_case1)
    err = run.mprc["i_q_ref_A"] - run.mprc["i_q_A"]
    refit = [h.amplitude for h in fit_harmonics(run.mprc.t_s, err, freqs, window=short)][:2]
    panel = next(p for p in rep.spectra["fig9_case1"].panels if p.signal == "i_q_error_A")
    at = " and ".join(f"{w:g}" for w in panel.freqs_rad_s)
    case3 = rep.case3[min(rep.case3)]
    w60, (c0, c1) = case3.freqs_rad_s[0], case3.mprc.steady_window_s
    periods = (min(c1, float(case3.mprc.t_s[-1])) - c0) * w60 / (2 * math.pi)
    return {
        **_CAPTIONS,
        "fig9_case1": f"Figure 9: case 1, the amplitude spectra (Hann window) of i_d and of the q tracking error "
        f"i_q_ref - i_q over the table's window, current PI (grey) against current MPRC+PI (red); "
        f"markers: the table's fitted amplitudes. Under MPRC+PI the table's rectangular-window fit "
        f"reads the leakage of the 1 kHz staircase of i_q_ref, not the component: at {at} rad/s it "
        f"gives {_current(panel.table['MPRC+PI'][0])} and {_current(panel.table['MPRC+PI'][1])} A over "
        f"{t0:.2f}-{t1:.2f} s and {_current(refit[0])} and {_current(refit[1])} A over {short[0]:.2f}-{short[1]:.2f} s, "
        f"where the spectrum reads {_current(panel.plotted['MPRC+PI'][0])} and "
        f"{_current(panel.plotted['MPRC+PI'][1])} A: the suppression is at least the table's.",
        "fig10_case2": "Figure 10: case 2, the amplitude spectra of the true speed over Table 3's window, PI against "
        "MPRC+PI, Table 3's amplitudes marked. What MPRC+PI leaves is at the further multiples of "
        "60 omega, which no resonator targets, and beside the rotor frequency.",
        "fig11_case3": f"Figure 11: case 3, the amplitude spectra of the true speed around the rotor frequency over "
        f"Table 4's window, PI "
        f"against MPRC+PI, Table 4's amplitudes marked. The {w60:g} rad/s component turns "
        f"{periods:.1f} times in the window, below the spectrum's resolution: its fitted values "
        f"are in the panels' titles.",
    }


def write_report(rep: Reproduction, out_dir: str | Path) -> dict[str, Path]:
    """Write ``report.html`` (figures embedded) and ``summary.md`` into ``out_dir``."""
    out = Path(out_dir)
    tabs = tables(rep)
    captions = _captions(rep)
    headline, headline_table = _headline(rep)
    gap_table, gap = _gap(rep)
    realistic = _realistic_text(rep)
    floor = _floor_text(rep)
    intro = (
        f"Generated by `mprc reproduce{' --quick' if rep.quick else ''}` in {rep.seconds:.1f} s. "
        f"Configuration: the paper's Tables 1-2 with eps_Omega = {rep.config['mprc.eps_Omega']:g} "
        f"(with the paper's 0.6 and its schedules the 1 kHz loop is unstable in a band above 910 rad/s: see the "
        f"stability tables), ideal sensors; and the paper's sensors ({_sensors(rep)})."
    )
    gap_title = "Why the suppression with the paper's sensors is deeper than the paper's experiment"
    figs = "".join(
        f"<figure><img alt='{html.escape(name)}' src='data:image/png;base64,"
        f"{base64.b64encode(Path(path).read_bytes()).decode()}'><figcaption>{prose_html(captions.get(name, name))}"
        f"</figcaption></figure>"
        for name, path in rep.figures.items()
    )
    contradictions = "".join(f"<li>{prose_html(c)}</li>" for c in CONTRADICTIONS)
    page = (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>mprc: reproduction of Cui et al. 2018"
        f"</title><style>{CSS}</style></head><body><h1>mprc: the paper's section 4, reproduced</h1>"
        f"<p>{prose_html(headline)}</p>{headline_table.html()}<p>{prose_html(intro)}</p>"
        f"<h2>{html.escape(gap_title)}</h2>{gap_table.html()}<p>{prose_html(gap)}</p>"
        f"<h2>Tables</h2>{''.join(t.html() for t in tabs)}"
        f"<h2>Realistic sensors</h2><p>{prose_html(realistic)}</p><p>{prose_html(floor)}</p>"
        f"<h2>Where the paper's numbers disagree</h2><ul>{contradictions}</ul>"
        f"<h2>Figures</h2>{figs}</body></html>"
    )
    html_path = out / "report.html"
    html_path.write_text(page)
    md = [
        "# mprc: the paper's section 4, reproduced",
        "",
        headline,
        "",
        headline_table.markdown(),
        intro,
        "",
        f"## {gap_title}",
        "",
        gap_table.markdown(),
        gap,
        "",
        "## Tables",
        "",
    ] + [t.markdown() for t in tabs]
    md += ["## Realistic sensors", "", realistic, "", floor, "", "## Where the paper's numbers disagree", ""]
    md += [f"- {c}" for c in CONTRADICTIONS] + ["", "## Figures", ""]
    md += [f"![{captions.get(name, name)}]({Path(path).name})" for name, path in rep.figures.items()]
    md_path = out / "summary.md"
    md_path.write_text("\n".join(md) + "\n")
    return {"html": html_path, "markdown": md_path}
