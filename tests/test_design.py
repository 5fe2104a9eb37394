"""The paper's section 3 as tools: phases, automatic schedules, envelope stability, harmonic
prediction against the C simulator, and the ``mprc design`` command."""

import json
import math

import numpy as np
import pytest

import mprc
from mprc.config.capacities import SCHEDULE_MAX
from mprc.analysis.auto_schedule import auto_schedules
from mprc.analysis.discrete import DiscreteLoop, FrozenResonator
from mprc.analysis.envelope import stability_scan
from mprc.analysis.gain_limits import largest_stable_eps
from mprc.analysis.phases import resonator_phases
from mprc.analysis.piecewise_schedule import piecewise_schedules
from mprc.analysis.prediction import predict_harmonics, time_constants
from mprc.analysis.resonator_loop import ResonatorLoop
from mprc.analysis.phases import phase_margin_deg
from mprc.analysis.resonators import frequency_range, table_frequencies
from mprc.cli import main
from mprc.config import preset
from mprc.harmonics import fit_harmonics
from mprc.controllers.schedule_choice import paper_schedules
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.config.schedules import Schedule, load_schedules
from mprc.config.bank import names

RESONATORS = names(preset("paper"))

PAPER = preset("paper")
CORRECTED = preset("corrected")
W6000, W10000 = 6000 * RPM, 10000 * RPM
ENVELOPE = (np.geomspace(0.1, 2.0, 10), np.linspace(0.0, 1100.0, 45))


@pytest.fixture(scope="module")
def auto():
    return auto_schedules(CORRECTED)


@pytest.fixture(scope="module")
def auto_paper():
    return auto_schedules(PAPER)


def dense(cfg, name):
    """The table points and the midpoints between them (where interpolation errs most)."""
    f = table_frequencies(cfg, name)
    return np.sort(np.concatenate([f, 0.5 * (f[1:] + f[:-1])]))


# --- arg G' and the paper's switching points ---------------------------------------------------


def test_continuous_phase_gives_the_papers_switching_points():
    """docs/model.md: arg G'cv0 about +50 deg at 382 and -43 at 910 rad/s: (36) switches near +-45 deg."""
    phase = np.degrees(resonator_phases(PAPER, "speed_ext_1", [382.0, 910.0], model="continuous"))
    assert phase[0] == pytest.approx(50.0, abs=5)
    assert phase[1] == pytest.approx(-43.0, abs=5)
    # restricted to the paper's levels, the best schedule switches within 10% of 382 and 910 rad/s
    levels = piecewise_schedules(PAPER, 3, "continuous", levels=(-math.pi / 2, 0.0, math.pi / 2))[
        "speed_ext_1"
    ]
    assert levels.theta_rad == pytest.approx((-math.pi / 2, 0.0, math.pi / 2))
    assert levels.frequency_rad_s[1] == pytest.approx(382.0, rel=0.10)
    assert levels.frequency_rad_s[2] == pytest.approx(910.0, rel=0.10)


def test_speed_resonators_see_the_same_loop_at_any_gimbal_speed():
    # (the values at 1047 rad/s are tests/test_analysis_discrete.py's) the gimbal speed hardly matters for G'cv0: speed_mech_60's points (at omega = w0/6p) and the rotor's (1 rad/s)
    w = np.geomspace(6.0, 120.0, 6)
    rotor_at_1 = np.angle(DiscreteLoop(PAPER, 1.0).speed_prime(w))
    assert np.degrees(np.abs(resonator_phases(PAPER, "speed_mech_60", w) - rotor_at_1)).max() < 0.01


# --- the frozen loops used by the design are the discrete model --------------------------------


@pytest.mark.parametrize("chain", ["sample", "position_difference"])
@pytest.mark.parametrize(
    "name, w0",
    [("current_elec_6", 60.0), ("current_elec_12", 240.0), ("speed_mech_60", 60.0), ("speed_ext_1", 1047.0)],
)
def test_resonator_loop_equals_the_discrete_loop(name, w0, chain):
    cfg = CORRECTED.replace({"sensors.speed_chain": chain})
    loop = ResonatorLoop(cfg, name, w0)
    sites = ["current_q", "current_d"] if name.startswith("current") else ["speed"]
    for gain, theta in ((3000.0, 0.4), (800.0, -2.0)):
        ref = DiscreteLoop(
            cfg, loop.omega_rad_s, resonators=[FrozenResonator(s, w0, theta, gain) for s in sites]
        )
        assert loop.spectral_radius(gain, theta) == pytest.approx(ref.spectral_radius(), rel=1e-10)
        np.testing.assert_allclose(
            np.sort_complex(loop.eigenvalues(gain, theta)), np.sort_complex(ref.eigenvalues()), atol=1e-9
        )


def test_envelope_scan_equals_the_complete_discrete_loop(auto):
    scan = stability_scan(CORRECTED, auto, [0.3, 1.0, 2.0], [300.0, W10000])
    for i, omega in enumerate(scan.omegas_rad_s):
        for j, rotor in enumerate(scan.rotor_speeds_rad_s):
            ref = DiscreteLoop(CORRECTED, omega, rotor, RESONATORS, auto).spectral_radius()
            assert scan.spectral_radius[i, j] == pytest.approx(ref, rel=1e-10)
    # at rest the rotor resonator's states sit at exactly 1, undriven and unseen: left out
    at_rest = stability_scan(CORRECTED, auto, [1.0], [0.0])
    assert DiscreteLoop(CORRECTED, 1.0, 0.0, RESONATORS, auto).spectral_radius() == pytest.approx(
        1.0, abs=1e-12
    )
    without = DiscreteLoop(CORRECTED, 1.0, 0.0, [n for n in RESONATORS if n != "speed_ext_1"], auto)
    assert at_rest.spectral_radius[0, 0] == pytest.approx(without.spectral_radius(), rel=1e-9)


# --- automatic schedules -------------------------------------------------------------------------


def test_auto_schedules_are_C_sized_lookup_tables(auto):
    for name, s in auto.items():
        assert s.interpolate and 2 <= len(s.frequency_rad_s) <= SCHEDULE_MAX
        lo, hi = frequency_range(CORRECTED, name)
        assert s.frequency_rad_s[0] <= lo and s.frequency_rad_s[-1] >= hi
    # the two speed resonators share the speed loop's table
    assert auto["speed_mech_60"] == auto["speed_ext_1"]


@pytest.mark.parametrize("cfg", [CORRECTED, PAPER], ids=["corrected", "paper"])
def test_auto_schedule_keeps_every_resonator_60_degrees_inside_the_bound(cfg, auto, auto_paper):
    schedules = auto if cfg is CORRECTED else auto_paper
    for name in RESONATORS:
        w = dense(cfg, name)
        margin = phase_margin_deg(resonator_phases(cfg, name, w), schedules[name].theta(w))
        assert margin.min() >= 60.0, (name, w[np.argmin(margin)], margin.min())


def test_auto_schedule_corrects_only_where_it_pays(auto):
    """Corrections stay within 25 degrees, and at each corrected point the loop with that resonator
    at the configured eps converges faster than with theta = -arg G'."""
    for name in ("current_elec_6", "speed_ext_1"):
        s = auto[name]
        f = np.array(s.frequency_rad_s)
        f = f[(f > 0) & (f > (120.0 if name == "speed_ext_1" else 0))]
        phase = resonator_phases(CORRECTED, name, f)
        correction = np.asarray(s.theta(f)) + phase
        assert np.degrees(np.abs(correction)).max() <= 25.0 + 1e-9
        gain = (
            CORRECTED["mprc.eps_i"]
            if name == "current_elec_6"
            else CORRECTED["mprc.eps_v"] * CORRECTED["mprc.eps_Omega"]
        )
        for w0, d, ph in zip(f[::6], correction[::6], phase[::6]):
            if abs(d) > 0:
                loop = ResonatorLoop(CORRECTED, name, w0)
                assert loop.spectral_radius(gain, -ph + d) < loop.spectral_radius(gain, -ph)


def test_corrected_schedule_stabilizes_the_papers_eps_omega_with_the_tracking_observer():
    """eps_Omega = 0.6 is too large for the small-gain phase at the top of the rotor range with the
    tracking observer; the correction makes the whole envelope stable."""
    cfg = PAPER.replace({"sensors.speed_chain": "tracking_observer"})
    assert not stability_scan(cfg, auto_schedules(cfg, corrected=False), *ENVELOPE).stable
    assert stability_scan(cfg, auto_schedules(cfg), *ENVELOPE).stable


def test_misaligned_speed_resonators_are_unstable_near_their_coincidence():
    """Why the speed pair shares one table: speed_mech_60 25 degrees off -arg G' while the rotor resonator
    keeps -arg G' is unstable when Omega passes near 6p omega (here 120 rad/s at omega = 2)."""
    small = auto_schedules(CORRECTED, corrected=False)
    f = np.array(small["speed_mech_60"].frequency_rad_s)
    shifted = Schedule(tuple(f), tuple(np.array(small["speed_mech_60"].theta_rad) - math.radians(25)), True)
    bad = small | {"speed_mech_60": shifted}
    assert stability_scan(CORRECTED, small, [2.0], np.linspace(100, 200, 21)).stable
    assert not stability_scan(CORRECTED, bad, [2.0], np.linspace(100, 200, 21)).stable


def test_piecewise_schedules_are_minimax():
    for segments in (1, 3, 6):
        pw = piecewise_schedules(CORRECTED, segments)
        for name in ("current_elec_12", "speed_ext_1"):
            s = pw[name]
            assert not s.interpolate and len(s.theta_rad) <= segments
            w = dense(CORRECTED, name)
            phase = resonator_phases(CORRECTED, name, w)
            margin = phase_margin_deg(phase, s.theta(w))
            # a single piece: theta = -(max + min)/2, margin 90 - spread/2
            if segments == 1:
                assert margin.min() == pytest.approx(90 - np.degrees(np.ptp(phase)) / 2, abs=0.5)
            assert margin.min() > 0
        assert pw["speed_mech_60"] == pw["speed_ext_1"]
    worst = [
        phase_margin_deg(
            resonator_phases(CORRECTED, "speed_ext_1", w := dense(CORRECTED, "speed_ext_1")),
            piecewise_schedules(CORRECTED, n)["speed_ext_1"].theta(w),
        ).min()
        for n in (1, 3, 6)
    ]
    assert worst[0] < worst[1] < worst[2]
    # three pieces beat the paper's three levels on the discrete loop
    paper = phase_margin_deg(
        resonator_phases(CORRECTED, "speed_ext_1", w), paper_schedules(CORRECTED)["speed_ext_1"].theta(w)
    )
    assert worst[1] > paper.min() + 15


def test_continuous_model_schedules_on_request():
    s = auto_schedules(PAPER, model="continuous")
    for name in RESONATORS:
        w = dense(PAPER, name)
        margin = phase_margin_deg(resonator_phases(PAPER, name, w, "continuous"), s[name].theta(w))
        assert margin.min() >= 60.0
    # its rotor phase at 10000 rpm is 20 degrees off the discrete loop's
    d = math.degrees(resonator_phases(PAPER, "speed_ext_1", W10000) + s["speed_ext_1"].theta(W10000))
    assert abs(d) > 15


# --- stability over the envelope and gain limits -------------------------------------------------


def test_envelope_stable_with_the_auto_schedules_and_the_corrected_preset(auto):
    scan = stability_scan(CORRECTED, auto, *ENVELOPE)
    assert scan.omegas_rad_s[0] == 0.1 and scan.omegas_rad_s[-1] == 2.0
    assert scan.rotor_speeds_rad_s[0] == 0.0 and scan.rotor_speeds_rad_s[-1] == 1100.0
    assert scan.stable and scan.spectral_radius.max() < 1
    # the slowest mode: the two speed resonators near one frequency (Omega next to 6p omega)
    assert scan.worst["mode"] in ("speed_ext_1", "speed_mech_60")
    assert abs(scan.worst["Omega_rad_s"] - 60 * scan.worst["omega_rad_s"]) < 30
    # away from it: the current resonator at the lowest speed (6 rad/s), tau about 1.4 s
    assert scan.worst_apart["mode"] == "current_elec_6" and scan.worst_apart["omega_rad_s"] == 0.1
    assert scan.worst_apart["time_constant_s"] == pytest.approx(1.4, rel=0.1)


def test_papers_schedule_with_its_eps_omega_is_unstable_just_above_910_rad_s(auto_paper):
    """The model's finding (docs/model.md expects divergence at 628 and 1047 rad/s instead): with the
    paper's eps_Omega = 0.6 the loop is stable at 628 and 1047 rad/s but not at Omega = 925-950
    rad/s for omega >= 1.3 rad/s, where theta_Omega has just switched to +pi/2; the automatic
    schedule is stable there."""
    scan = stability_scan(PAPER, paper_schedules(PAPER), *ENVELOPE)
    assert not scan.stable
    bad_rotor = scan.rotor_speeds_rad_s[(scan.spectral_radius >= 1).any(axis=0)]
    assert bad_rotor.min() > 910 and bad_rotor.max() < 960
    # the rotor resonator alone beside PI at 6000 and 10000 rpm: spectral radius 0.88 and 0.93
    theta = paper_schedules(PAPER)["speed_ext_1"].theta
    rotor = [
        ResonatorLoop(PAPER, "speed_ext_1", w).spectral_radius(4800.0, theta(w)) for w in (W6000, W10000)
    ]
    assert rotor == pytest.approx([0.880, 0.932], abs=0.002)
    assert stability_scan(PAPER, auto_paper, *ENVELOPE).stable


def test_largest_stable_eps_omega_at_10000_rpm_brackets_the_simulator():
    """tests/test_mprc.py: in the simulator 0.6 converges at 10000 rpm and 1.2 diverges."""
    limit = largest_stable_eps(PAPER, "speed_ext_1", [W10000], paper_schedules(PAPER))[0]
    assert 0.6 < limit < 1.2
    # the paper's middle segment (theta_Omega = 0) with position differencing: emergence fails
    posdiff = PAPER.replace({"sensors.speed_chain": "position_difference"})
    assert largest_stable_eps(posdiff, "speed_ext_1", [880.0], paper_schedules(posdiff))[0] == 0.0


# --- harmonic prediction against the C simulator -------------------------------------------------


def simulated(cfg, rotor, schedules, mprc_on, duration=2.0):
    on = 0.0 if mprc_on else math.inf
    run = mprc.simulate(
        cfg,
        Scenario(
            duration_s=duration,
            rotor_speed=Profile.constant(rotor),
            speed_compensation_on_s=on,
            current_compensation_on_s=on,
            steady_from_s=duration - 1.0,
        ),
        schedules=schedules,
    )
    m = run.t_s >= duration - 1.0
    return run, m


def fitted(run, m, signal, freqs):
    x = run["i_q_ref_A"] - run["i_q_A"] if signal == "i_q_error_A" else run[signal]
    return {f: h.amplitude for f, h in zip(freqs, fit_harmonics(run.t_s[m], x[m], freqs))}


# Under PI every prediction below is within PI_REL of the simulator (measured: at most 2.9 %, i_q_ref -
# i_q at 120 rad/s in case 1). Under MPRC+PI the targeted components are removed from the sampled
# errors; the true speed keeps the 1 kHz staircase's folded images (about 40 dB down), which the
# model predicts within MPRC_REL (measured 0.3-10.2 %, the worst at 1047 rad/s, 10000 rpm). The current
# harmonics the resonators act on vanish in the model (1e-15 of PI); in the simulator they fall
# to a floor of -38 dB (i_q_ref - i_q at 120 rad/s, 1 s fit) to -90 dB (i_d): not the
# resonators' residue (it is steady from 1 s to 4 s) but small mixing products at
# k 6283 +- 60 n rad/s (the 1 kHz staircase's images beating with the 60 omega harmonics, each
# about 4e-6 A), which lie 7-43 rad/s from the fitted harmonics and leak into a 1 s fit (a 2 s
# fit gives -48 dB). Those are held to a floor of 3% (-30 dB) of the PI amplitude.
PI_REL, MPRC_REL = 0.045, 0.15
CASES = {
    "case 1, rotor at rest": (
        0.0,
        [
            ("omega_rad_s", 60.0),
            ("omega_rad_s", 120.0),
            ("i_d_A", 60.0),
            ("i_d_A", 120.0),
            ("i_q_error_A", 60.0),
            ("i_q_error_A", 120.0),
        ],
    ),
    "case 2, 6000 rpm": (W6000, [("omega_rad_s", 60.0), ("omega_rad_s", W6000), ("i_d_A", W6000)]),
    "case 2, 10000 rpm": (W10000, [("omega_rad_s", 60.0), ("omega_rad_s", W10000), ("i_d_A", W10000)]),
}


@pytest.mark.parametrize("case", CASES)
def test_predicted_harmonics_match_the_simulator(case, auto):
    rotor, checks = CASES[case]
    pred = predict_harmonics(CORRECTED, 1.0, rotor, auto)
    assert pred.mprc_stable
    freqs = sorted({row["frequency_rad_s"] for row in pred.rows})
    runs = {ctl: simulated(CORRECTED, rotor, auto, ctl == "mprc") for ctl in ("pi", "mprc")}
    for signal, f in checks:
        sim = {ctl: fitted(*runs[ctl], signal, freqs)[f] for ctl in runs}
        p_pi, p_mp = pred.amplitude(signal, f, "pi"), pred.amplitude(signal, f, "mprc")
        assert p_pi == pytest.approx(sim["pi"], rel=PI_REL), (signal, f, p_pi, sim)
        if signal == "omega_rad_s" or p_mp > 0.03 * p_pi:
            assert p_mp == pytest.approx(sim["mprc"], rel=MPRC_REL), (signal, f, p_mp, sim)
        else:
            assert p_mp < 0.03 * p_pi and sim["mprc"] < 0.03 * sim["pi"], (signal, f, p_mp, sim)


def test_predicted_time_constant_matches_the_simulated_decay(auto):
    """The d-axis 60 rad/s current falls as exp(-t/tau) after the resonators switch on."""
    tau = time_constants(CORRECTED, 1.0, W10000, auto)["current_elec_6"]
    assert tau["tau_s"] == pytest.approx(tau["tau_first_order_s"], rel=0.1)
    on = 0.2
    run = mprc.simulate(
        CORRECTED,
        Scenario(
            duration_s=1.0,
            rotor_speed=Profile.constant(W10000),
            current_compensation_on_s=on,
            speed_compensation_on_s=on,
        ),
        schedules=auto,
    )
    freqs, window = [60.0, 120.0, 180.0, 240.0, W10000], 1.2 * 2 * math.pi / 60
    starts = on + np.arange(0.0, 0.35, 0.05)
    amps = []
    for t0 in starts:
        m = (run.t_s >= t0) & (run.t_s < t0 + window)
        amps.append(fit_harmonics(run.t_s[m], run["i_d_A"][m], freqs)[0].amplitude)
    slope = np.polyfit(starts, np.log(amps), 1)[0]
    assert -1 / slope == pytest.approx(tau["tau_s"], rel=0.15)


@pytest.mark.parametrize("rpm", [6000, 10000])
def test_simulator_running_the_auto_schedules_suppresses_case_2_by_30_dB(rpm, auto):
    w = rpm * RPM
    base = dict(duration_s=1.5, rotor_speed=Profile.constant(w), steady_from_s=1.0)
    pi = mprc.simulate(CORRECTED, Scenario(**base))
    mp = mprc.simulate(
        CORRECTED,
        Scenario(**base, speed_compensation_on_s=0.25, current_compensation_on_s=0.25),
        schedules=auto,
    )
    freqs = [60.0, 120.0, 180.0, 240.0, w]
    before = [h.amplitude for h in pi.harmonics("omega_rad_s", freqs)]
    after = [h.amplitude for h in mp.harmonics("omega_rad_s", freqs)]
    for k in (0, 4):
        assert 20 * math.log10(after[k] / before[k]) < -30, (before, after)


# --- the command line -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("design")
    saved = out / "auto.toml"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(
            ["design", "--preset", "corrected", "--out", str(out), "--json", "--save-schedules", str(saved)]
        )
    return code, json.loads(buf.getvalue()), out, saved


def test_cli_writes_figures_and_the_json_keys(cli_run):
    code, summary, out, _ = cli_run
    assert code == 0
    for name in ("fig8_bode", "schedules", "stability_map", "root_locus"):
        path = out / f"{name}.png"
        assert path.stat().st_size > 20000
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out / "summary.json").read_text())["stable"] == summary["stable"]
    assert summary["stable"] is True
    # the default envelope, recorded and stable; 2 of its 120 saturation points saturate, at Omega 1100 rad/s and
    # the two largest gimbal speeds (1.43 and 2 rad/s: README, 17.7 V needed of 16.2 V at 2 rad/s) (a wider
    # envelope: tests/test_design_guard.py)
    assert summary["envelope"] == {
        "omega_range_rad_s": [0.1, 2.0],
        "rotor_range_rad_s": [0.0, 1100.0],
        "stable": True,
        "worst_spectral_radius": summary["worst"]["spectral_radius"],
        "saturates": True,
    }
    sat = summary["saturation"]
    at = np.array(sat["saturates_at"])
    assert summary["saturates"] is True and sat["points"] == at.size == 120 and sat["points_saturating"] == 2
    assert np.array_equal(np.argwhere(at), [[8, 11], [9, 11]]) and sat["Omega_rad_s"][11] == 1100.0
    assert {"omega_rad_s", "Omega_rad_s", "spectral_radius", "margin", "mode"} <= set(summary["worst"])
    keys = {
        "frequency_rad_s",
        "plant_phase_deg",
        "theta_paper_deg",
        "theta_auto_deg",
        "margin_paper_deg",
        "margin_auto_deg",
    }
    assert list(summary["resonators"]) == list(RESONATORS)
    assert any("speed_mech_60 and speed_ext_1 meet at one frequency" in w for w in summary["warnings"])
    for name in RESONATORS:
        r = summary["resonators"][name]
        assert keys <= set(r) and r["loop"] == name.split("_")[0] and r["order"] == int(name.split("_")[-1])
        n = len(r["frequency_rad_s"])
        assert n > 2 and all(len(r[k]) == n for k in keys)
        assert min(r["margin_auto_deg"]) >= 60
        assert r["largest_stable_eps"] == r["stable_eps"]["auto_min"]["value"]
        assert r["largest_stable_eps"] > r["stable_eps"]["configured"]
    assert set(summary["chains"]) == {"sample", "position_difference", "tracking_observer"}
    assert summary["chains"]["sample"]["speed_pi"]["phase_margin_deg"] == pytest.approx(29.8, abs=0.3)
    assert summary["timing_s"]["total"] > 0


def test_cli_saved_schedules_load_and_run_in_mprc_simulate(cli_run, auto, tmp_path, capsys):
    _, _, _, saved = cli_run
    loaded = load_schedules(saved, preset("corrected"))
    assert loaded == auto  # auto_schedules(CORRECTED)
    code = main(
        [
            "simulate",
            "--preset",
            "corrected",
            "--controller",
            "mprc",
            "--rotor-rpm",
            "10000",
            "--duration",
            "1.5",
            "--schedule",
            str(saved),
            "--out",
            str(tmp_path),
            "--json",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    harmonics = {round(h["frequency_rad_s"]): h["amplitude_rad_s"] for h in summary["speed_harmonics"]}
    assert harmonics[60] < 2e-4 and harmonics[1047] < 5e-4  # PI: 7.1e-3 and 1.3e-2


def test_cli_rejects_bad_segments(capsys):
    assert main(["design", "--segments", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--segments" in err[0]
