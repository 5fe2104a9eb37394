"""`mprc compare`: its table is computed from its own runs, and each number equals the individual
run's (the methods on the same plant and scenarios); its robustness column, its instruction counts,
its files and its report in a browser."""

import dataclasses
import json
import math
import re

import pytest

import mprc
from mprc.cli import main as cli
from mprc.studies.comparison.compare import COMPARED, _scenario, compare, method_config
from mprc.config import preset
from mprc.harmonics import default_harmonics
from mprc.units import RPM
from mprc.controllers.methods import CONTROLLERS, REGISTRY
from systools import need


@pytest.fixture(scope="module")
def counted():
    """The quick comparison of every method but ff, and each call compare made of
    mprc.deploy.cost.instructions_per_tick: (its keyword arguments, what it returned)."""
    import mprc.deploy.cost as cost

    need("valgrind", "valgrind")  # the instructions per tick (and cc, which the suite's build has)
    calls, count = [], cost.instructions_per_tick

    def recorded(**kw):
        calls.append((kw, count(**kw)))
        return calls[-1][1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cost, "instructions_per_tick", recorded)
        comp = compare(preset("corrected"), ("mprc", "rc", "eso", "eso+res"), quick=True)
    return comp, calls


@pytest.fixture(scope="module")
def comparison(counted):
    return counted[0]


def _run_of(comparison, cfg, m, name="case2_10000"):
    """The single run of ``m`` in ``name`` as long as compare's (it lengthens a run until it settles)."""
    end = comparison.windows[(m, name)][1]
    duration = next(d for d in (1.5, 3.0, 6.0) if d >= end)
    return mprc.simulate(
        method_config(cfg, m), dataclasses.replace(_scenario(name, m, True), duration_s=duration)
    )


def test_the_table_equals_the_individual_runs(comparison):
    cfg = preset("corrected")
    rows = {r["method"]: r for r in comparison.rows}
    assert list(rows) == ["pi", "mprc", "rc", "eso", "eso+res"]
    freqs = default_harmonics(cfg, 1.0, 10000 * RPM)
    runs = {m: _run_of(comparison, cfg, m) for m in rows}
    window = {m: comparison.windows[(m, "case2_10000")] for m in rows}
    pi = runs["pi"].harmonics("omega_rad_s", freqs, window["pi"])
    for m in ("mprc", "rc", "eso", "eso+res"):
        own = runs[m].harmonics("omega_rad_s", freqs, window[m])
        assert rows[m]["10000rpm_cogging_dB"] == pytest.approx(
            20 * math.log10(own[0].amplitude / pi[0].amplitude), abs=1e-9
        )
        assert rows[m]["10000rpm_rotor_dB"] == pytest.approx(
            20 * math.log10(own[-1].amplitude / pi[-1].amplitude), abs=1e-9
        )
    for m, r in runs.items():  # every method's error, PI's too, is its own run's in its own window
        inside = (r.t_s >= window[m][0]) & (r.t_s <= window[m][1])
        error = r["omega_rad_s"][inside] - r["omega_ref_rad_s"][inside]
        assert rows[m]["10000rpm_error_rms_rad_s"] == pytest.approx(
            math.sqrt(float((error**2).mean())), rel=1e-12
        )
    # MPRC and RC take the 60 omega ripple down; the ESO loop (ADRC at 30 degrees of margin) about
    # as much as PI (-0.4 dB in a 4 s run) and a little of the rotor's (-2.1 dB), RC far more
    assert rows["mprc"]["10000rpm_cogging_dB"] < -30 and rows["rc"]["10000rpm_cogging_dB"] < -10
    assert rows["mprc"]["10000rpm_cogging_dB"] < rows["eso"]["10000rpm_cogging_dB"] < 1.0
    assert rows["eso"]["10000rpm_rotor_dB"] > -6 > rows["rc"]["10000rpm_rotor_dB"]
    # the resonant terms take the ESO to MPRC's class at the rotor frequency (-34.8 dB in the 4 s runs,
    # -34.7 in these 1.5 s ones) and far below the plain ESO at 60 omega (-31.5 / -31.6 dB): measured;
    # the bounds leave 4 dB. Their suppression settles (the plain ESO's has no settling: < 6 dB off)
    assert rows["eso+res"]["10000rpm_rotor_dB"] < -30 and rows["eso+res"]["10000rpm_cogging_dB"] < -27
    assert math.isfinite(rows["eso+res"]["settling_cogging_s"]) and not math.isfinite(
        rows["eso"]["settling_cogging_s"]
    )
    assert (
        rows["rc"]["state_bytes"]
        == 2
        * (
            mprc.sim.binding.core().layout["mprc_rc"][None][1]
            + mprc.sim.binding.core().layout["mprc_rc_def"][None][1]
        )
        + (64 + 8) * 8
    )


def test_the_robustness_fraction_is_the_sweeps_over_the_robustness_study(comparison, tmp_path):
    # 16 Sobol points of `mprc sweep --study robustness` per method, each designed on the nominal plant;
    # compare runs them without the PI references (plan.reference = false), the sweep here with them
    from mprc.studies.comparison.compare import ROBUSTNESS_POINTS_QUICK, robustness_spec
    from mprc.config import save_config
    from mprc.studies.sweeps.sampling import plan_points, run_count
    from mprc.studies.sweeps.spec import parse_spec

    rows = {r["method"]: r for r in comparison.rows}
    path = tmp_path / "nominal.toml"
    save_config(preset("corrected"), path)
    sweep = mprc.sweep(robustness_spec(path, "eso", ROBUSTNESS_POINTS_QUICK, reference=True), workers=1)
    assert sweep.summary["points"] == ROBUSTNESS_POINTS_QUICK
    assert rows["eso"]["robust_settled_fraction"] == sweep.summary["fraction_settled"]
    assert rows["mprc"]["robust_settled_fraction"] == 1.0 and rows["pi"]["robust_settled_fraction"] == 1.0
    # the ESO's suppression in the sweep is against the paper's PI (pi_scenario), as in the table: small
    assert abs(sweep.summary["suppression_dB"]["60rad_s"]["median"]) < 6
    # without the references: half the runs, the same points' runs to the bit, no pi_ or suppression columns
    alone = robustness_spec(path, "eso", ROBUSTNESS_POINTS_QUICK)
    spec = parse_spec(alone)
    assert run_count(spec, plan_points(spec)) == ROBUSTNESS_POINTS_QUICK
    assert (
        run_count(parse_spec(robustness_spec(path, "eso", ROBUSTNESS_POINTS_QUICK, True)), plan_points(spec))
        == 2 * ROBUSTNESS_POINTS_QUICK
    )
    bare = mprc.sweep(alone, workers=1)
    assert (
        not [c for c in bare.table if c.startswith(("pi_", "suppression_dB_"))]
        and not bare.summary["suppression_dB"]
    )
    own = [c for c in bare.table if c not in ("chunk",)]
    assert (
        own == [c for c in sweep.table if c in own] and "verdict" in own and "amplitude_rad_s_60rad_s" in own
    )
    assert bare.table[own].equals(sweep.table[own])


def test_the_instructions_per_tick_are_the_cost_functions_and_follow_the_work(counted):
    """The column is mprc.deploy.cost.instructions_per_tick of each method's controller (cost_controller),
    computed in the same run (the MPRC servo's is benchmarks/controller_cost.py's: test_embedded_build);
    and the methods rank as the C's work does."""
    from mprc.studies.comparison.compare import cost_controller
    from mprc.deploy.cost import instructions_per_tick
    from mprc.analysis.schedule_resolution import choose_schedules

    comparison, calls = counted
    cfg = preset("corrected")
    rows = {r["method"]: r for r in comparison.rows}
    # every cell is what instructions_per_tick returned for that method's controller and precision, called
    # with cost_controller's arguments, the run's schedules and the controller compiled once per precision
    columns = {"double": "instructions_per_tick", "float": "instructions_per_tick_float"}
    assert len(calls) == 2 * len(rows)
    for m, row in rows.items():
        for precision, column in columns.items():
            want = {"precision": precision, **cost_controller(cfg, m, True)}
            ((kw, n),) = [(kw, n) for kw, n in calls if all(kw[k] == v for k, v in want.items())]
            assert set(kw) == {*want, "schedules", "objects"} and row[column] == n
            bank = REGISTRY[m].uses_bank  # the bank's schedules to a method that runs it
            assert (kw["schedules"] == choose_schedules(cfg)) if bank else (kw["schedules"] is None)
            # the controller's objects of this precision, one list for every method
            assert all(o.name.endswith(f"_{precision}.o") for o in kw["objects"])
            assert all(c["objects"] is kw["objects"] for c, _ in calls if c["precision"] == precision)
    for m, precision, column in (
        ("mprc", "float", "instructions_per_tick_float"),
        ("eso+res", "double", "instructions_per_tick"),
    ):
        # and counted again here from the sources with the default schedules: the same count to a few
        # instructions: measured 215.25975 to 215.26325 for mprc double over processes (the program's
        # start, whose stack moves with the environment and argv, not the ticks)
        assert rows[m][column] == pytest.approx(
            instructions_per_tick(precision=precision, **cost_controller(cfg, m, True)), abs=0.01
        )
    for column in ("instructions_per_tick", "instructions_per_tick_float"):
        n = {m: rows[m][column] for m in rows}
        # measured (double / float): pi 102.2 / 105.2, eso 105.0 / 108.0, rc 113.4 / 116.2, eso+res 147.3 / 142.8,
        # mprc 216.3 / 210.4. PI alone is the least; the ESO adds its two-state step to the speed task (about 56
        # instructions a task, 2.8 per tick), the two RC tables their reads and updates (about 11 per tick), the
        # ESO's resonant terms their steps and retune (42 per tick); the bank's four current resonators every
        # tick and its retune every speed task cost the most
        assert n["pi"] < n["eso"] < n["rc"] < n["eso+res"] < n["mprc"], n
        assert 1 < n["eso"] - n["pi"] < 6 and 5 < n["rc"] - n["pi"] < 20 and n["mprc"] - n["pi"] > 90, n
    assert not any("instructions_per_tick: n/a" in note for note in comparison.notes)


def test_a_sweep_takes_every_controller_and_refuses_an_unknown_one():
    from mprc.studies.sweeps.spec import parse_spec

    vary = {"gimbal.J_kgm2": {"uniform_pct": 10}}
    assert parse_spec({"scenario": {"controller": "ff+pi"}, "vary": vary}).scenario["controller"] == "ff"
    with pytest.raises(
        mprc.errors.InputError,
        match=r"scenario.controller = 'ilc' is invalid: expected one of " + re.escape(", ".join(CONTROLLERS)),
    ):
        parse_spec({"scenario": {"controller": "ilc"}, "vary": vary})
    # plan.reference (compare's robustness runs leave the PI references out) is true or false
    assert (
        parse_spec({"vary": vary}).with_reference
        and not parse_spec({"vary": vary, "plan": {"reference": False}}).with_reference
    )
    assert not parse_spec({"scenario": {"controller": "pi"}, "vary": vary}).with_reference
    with pytest.raises(
        mprc.errors.InputError, match=r"plan.reference = 'no' is invalid: expected true or false"
    ):
        parse_spec({"vary": vary, "plan": {"reference": "no"}})
    # a sweep folder of the one is not resumed as the other (its fingerprint, which --resume compares)
    assert (
        parse_spec({"vary": vary}).fingerprint()
        != parse_spec({"vary": vary, "plan": {"reference": False}}).fingerprint()
    )


def test_the_frame_has_an_html_repr_and_the_notes(comparison):
    df = comparison.to_pandas()
    assert "<table" in df._repr_html_() and df.index.name == "method"
    assert df.attrs["notes"] and "case2_10000" in df.attrs["scenarios"]


def test_cli_writes_json_markdown_html_and_refuses_bad_input(tmp_path, capsys):
    # two robustness points (the column's own test is the module's comparison's): --robustness reaches compare;
    # here the study runs in two worker processes (the module's comparison runs the same calls in this one)
    argv = ["compare", "--quick", "--methods", "eso", "--no-cost", "--robustness", "2", "--workers", "2"]
    assert cli([*argv, "--out", str(tmp_path)]) == 0
    written = json.loads((tmp_path / "comparison.json").read_text())
    table = written["table"]
    assert [r["method"] for r in table] == ["pi", "eso"]
    assert any(n.startswith("Robust share settled: the share of 2 Sobol points") for n in written["notes"])
    # both points settle under PI and under the ESO (as in this process: mprc.studies.comparison.compare.robustness)
    assert [r["robust_settled_fraction"] for r in table] == [1.0, 1.0]
    assert all(r["instructions_per_tick"] is None and r["instructions_per_tick_float"] is None for r in table)
    assert "instructions_per_tick: not counted (--no-cost)." in written["notes"]
    assert "<img" in (tmp_path / "comparison.html").read_text()
    assert "| eso |" in (tmp_path / "comparison.md").read_text()
    capsys.readouterr()
    for argv, message in (
        (["--methods", "pi,ilc"], f"--methods = 'ilc' is invalid: expected one of {', '.join(COMPARED)}"),
        (["--set", "rc.gain=1.5"], "makes the mechanical and external-angle tables unstable at omega"),
        (["--set", "rc.bins=100"], "rc.bins = 100 is invalid: expected a power of two"),
        (["--robustness", "-1"], "--robustness = -1 is invalid: expected an integer from 0 (none) to 10000"),
        (
            ["--robustness", "1000000000"],
            "--robustness = 1000000000 is invalid: expected an integer from 0 (none) to 10000",
        ),
        (["--workers", "0"], "--workers = 0 is invalid: expected an integer >= 1"),
    ):
        assert cli(["compare", "--quick", "--out", str(tmp_path / "x"), *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
        assert not (tmp_path / "x").exists()  # nothing written


def test_settling_time_fits_windows_long_enough_for_the_lowest_harmonic():
    """gimbal-12s10p fits a 30 rad/s harmonic (a 0.209 s period, longer than the 0.15 s window): the
    settling time is still measured. A synthetic run: every fitted harmonic at 1e-3 rad/s, the one
    measured from 1e-2 down to 1e-4 with a 0.1 s time constant from the switch-on at 0.25 s."""
    import numpy as np

    from mprc.studies.comparison.compare import SETTLING_WINDOW_S, _settling_s

    cfg = preset("gimbal-12s10p")
    rotor = 10000 * RPM
    freqs = default_harmonics(cfg, 1.0, rotor)
    assert 2 * math.pi / min(freqs) > SETTLING_WINDOW_S  # the case this test is for
    target, tau, on = freqs[0], 0.1, 0.25
    t = np.arange(0.0, 3.0, 1e-3)
    amp = np.where(t < on, 1e-2, 1e-4 + (1e-2 - 1e-4) * np.exp(-(t - on) / tau))
    x = amp * np.sin(target * t) + sum(1e-3 * np.sin(w * t + 0.3) for w in freqs[1:])

    class Run:
        t_s = t

        def __getitem__(self, name):
            return x

    settling, why = _settling_s(Run(), freqs, target, on, 1e-2)
    assert why == ""
    # the ripple is within 10 % of its drop after tau ln 10 = 0.23 s; a window's fit is its average
    # amplitude, which the window's start leads by up to the window (0.21 s): measured 0.15 s, to one
    # 25 ms step of the window's start
    assert tau * math.log(10) - 2 * math.pi / min(freqs) < settling
    assert settling == pytest.approx(0.15, abs=0.025), settling


def test_the_tick_driver_links_statically_and_dynamically_where_there_is_no_static_c_library(
    counted, tmp_path
):
    """callgrind starts a static driver 6 times cheaper (mprc.deploy.cost's docstring): the comparison's
    drivers were linked so; a compiler whose static link fails (no libc.a) gets the dynamic one, and
    is remembered."""
    import shutil
    import subprocess

    import mprc.deploy.cost as cost
    from mprc.deploy.c_sources import c_compiler

    need("readelf", "binutils")
    assert cost.LINK_STATIC[tuple(c_compiler())] is True
    cc = shutil.which(c_compiler()[0])
    wrapper = tmp_path / "cc-without-libc-a"
    wrapper.write_text(f'#!/bin/sh\nfor a in "$@"; do [ "$a" = -static ] && exit 1; done\nexec {cc} "$@"\n')
    wrapper.chmod(0o755)
    exe = cost.build_ticks(preset("corrected"), tmp_path, cc=str(wrapper))
    headers = subprocess.run(["readelf", "-l", str(exe)], capture_output=True, text=True, check=True).stdout
    assert "INTERP" in headers and cost.LINK_STATIC[(str(wrapper),)] is False  # dynamic, and remembered
    run = subprocess.run([str(exe), "100"], capture_output=True, text=True, check=True).stdout
    assert " saturated 0 0" in run  # it runs its ticks


def test_each_methods_number_is_that_of_a_run_twice_as_long_and_settled(comparison):
    """Each method's suppression in case 2 at 10000 rpm is measured over its own steady window: a run of 8 s
    fitted over its last 2 s gives the same to within 1 dB (the rc row read -15.7 dB at 60 omega over the
    quick runs' second half, where its ripple still falls; settled, about -41.5 dB)."""
    cfg = preset("corrected")
    freqs = default_harmonics(cfg, 1.0, 10000 * RPM)
    long = {
        m: mprc.simulate(
            method_config(cfg, m), dataclasses.replace(_scenario("case2_10000", m, True), duration_s=8.0)
        ).harmonics("omega_rad_s", freqs, (6.0, 8.0))
        for m in ("pi", "mprc", "rc", "eso", "eso+res")
    }
    rows = {r["method"]: r for r in comparison.rows}
    for m in ("mprc", "rc", "eso", "eso+res"):
        for key, k in (("10000rpm_cogging_dB", 0), ("10000rpm_rotor_dB", -1)):
            settled = 20 * math.log10(long[m][k].amplitude / long["pi"][k].amplitude)
            assert rows[m][key] == pytest.approx(settled, abs=1.0), (m, key, settled)
    starts = {m: comparison.windows[(m, "case2_10000")][0] for m in rows}
    # measured: the resonators' steady from 0.5 s, the repetitive controller's after 2 s of learning
    assert starts["mprc"] < 1.0 < 2.0 < starts["rc"], starts
    scenario = {(r["method"], r["scenario"]): r for r in comparison.scenario_rows}
    assert all(scenario[(m, "case2_10000")]["steady_from_s"] == starts[m] for m in rows)


def test_a_method_that_moves_ripple_elsewhere_shows_in_the_table(comparison):
    """eso+res takes its targets down as MPRC does but leaves the largest speed error (its RMS) and a
    spectral peak far above PI's largest outside the targets (measured +21.6 dB, at 180 rad/s in the
    quick runs); MPRC's largest other peak is within a few dB of PI's."""
    rows = {r["method"]: r for r in comparison.rows}
    rms = {m: r["10000rpm_error_rms_rad_s"] for m, r in rows.items()}
    assert max(rms, key=rms.get) == "eso+res" and rms["mprc"] < 0.2 * rms["pi"], rms
    assert (
        rows["eso+res"]["10000rpm_other_peak_vs_pi_dB"]
        > 15
        > 3
        > rows["mprc"]["10000rpm_other_peak_vs_pi_dB"]
    )
    for r in comparison.scenario_rows:
        assert r["error_rms_rad_s"] > 0 and r["error_peak_to_peak_rad_s"] > 2 * r["error_rms_rad_s"]
        if r["scenario"] not in ("case4", "reversal"):
            w = r["other_peak_rad_s"]
            assert all(
                abs(w - f) > 1.0 for f in (60.0, 10000 * RPM if r["scenario"] != "case2_6000" else 6000 * RPM)
            )


def test_the_tables_read_in_words_with_units(comparison):
    import re

    headline, scenarios, details = comparison.tables()
    assert len(headline.rows) == 5 and len(headline.header) <= 12
    for table in (headline, scenarios, details):
        assert not [h for h in table.header if "_" in h], table.header
        for name, column in zip(table.header, zip(*table.rows)):
            if "[dB]" in name or "[%]" in name:  # every dB and percent to 0.1, the float's difference too
                assert all(re.fullmatch(r"-?\d+\.\d|n/a|not settled", c) and c != "-0.0" for c in column), (
                    name,
                    column,
                )
            if "speed error" in name or name == "its amplitude":
                assert all(re.fullmatch(r"\d+(\.\d+)? [µm]?rad/s|n/a", c) for c in column), (name, column)
    assert "60 ω at 10000 rpm [dB]" in headline.header
    assert (
        "robust share settled [%]" in headline.header
        and "100.0" in dict(zip(headline.header, headline.rows[1])).values()
    )
    # a run settled over its steady window has the verdict settled there: the two columns agree
    cols = {name: k for k, name in enumerate(scenarios.header)}
    for row in scenarios.rows:
        if row[cols["settled (ripple steady, verdict settled)"]] == "yes":
            assert row[cols["verdict over the window"]] == "settled", row
    from mprc.studies.comparison.compare_table import cell

    assert (
        cell(-0.005, "dB") == "0.0"
        and cell(0.0218, "rad/s") == "21.8 mrad/s"
        and cell(math.nan, "dB") == "n/a"
    )


def test_the_page_fits_a_1400_px_window(comparison, chromium, tmp_path):
    from mprc.studies.comparison.compare import write_comparison

    write_comparison(comparison, tmp_path)
    chromium.set_window_size(1400, 1000)
    chromium.get((tmp_path / "comparison.html").resolve().as_uri())
    inner, scroll = chromium.execute_script(
        "return [document.documentElement.clientWidth, document.documentElement.scrollWidth]"
    )
    assert inner <= 1400 and scroll <= inner, (inner, scroll)
    tables = chromium.execute_script("return [...document.querySelectorAll('table')].map(t => t.rows.length)")
    assert tables == [6, 1 + 7 * 5, 6]
    image = chromium.execute_script(
        "const i = document.images[0]; return [i.complete, i.naturalWidth, i.getBoundingClientRect().right]"
    )
    assert image[0] and image[1] > 1000 and image[2] <= inner


def test_a_low_order_load_is_left_out_of_the_fits_with_a_note():
    """The README's [[load]] order = 2 row (2 rad/s at omega 1 rad/s: a 3.1 s period) ran every method and
    then stopped on the fit of the 0.75 s window; simulate leaves it out of its summary, as compare now does."""
    cfg = preset("corrected").replace({"load": [{"order": 2, "T_Nm": 0.05}]})
    comp = compare(cfg, ("mprc",), quick=True, robustness_points=0, cost=False)
    assert (
        "Harmonics 2 rad/s left out of every fit: longer in period than a part of the shortest steady window (0.5 s)."
        in comp.notes
    )
    assert comp.rows[1]["10000rpm_cogging_dB"] < -30


def test_bad_input_is_refused_before_any_run(monkeypatch):
    """An unstable repetitive controller beside the feedforward (whose calibration is a run) stops before it."""
    import mprc.analysis.feedforward_calibration as feedforward_calibration
    import mprc.studies.comparison.compare as compare_module

    def no_run(*a, **k):
        raise AssertionError("a run before the input was checked")

    monkeypatch.setattr(compare_module, "run_scenario", no_run)
    monkeypatch.setattr(feedforward_calibration, "calibrate", no_run)
    cfg = preset("corrected")
    for kw, message in (
        ({"methods": ("ff", "rc"), "cfg": cfg.replace({"rc.gain": 1.5})}, "makes the mechanical"),
        ({"methods": ("ff", "ilc")}, "--methods = 'ilc' is invalid"),
        ({"methods": ("ff",), "robustness_points": -1}, "--robustness = -1 is invalid"),
        (
            {"methods": ("ff",), "robustness_points": 10001},
            r"--robustness = 10001 is invalid: "
            r"expected an integer from 0 \(none\) to 10000",
        ),
        ({"methods": ("ff",), "workers": 0}, "--workers = 0 is invalid"),
    ):
        kw = {"cfg": cfg, "quick": True, **kw}
        with pytest.raises(mprc.errors.InputError, match=message):
            compare(**kw)


def _four_pole_pairs():
    """A 9-slot motor of 4 pole pairs: cogging at 72 omega (two rows), flux harmonics at the 6th and 12th
    electrical (24 rad/s at omega 1 rad/s, a 0.262 s period: longer than the 0.25 s before the switch-on),
    a load at the rotor's order 1 and a bank at the 6th electrical, 72 omega and the rotor frequency."""
    return preset("corrected").replace(
        {
            "motor.pole_pairs": 4,
            "motor.slots": 9,
            "cogging": [{"n": 1, "T_Nm": 0.3, "phase_rad": 0.5}, {"n": 2, "T_Nm": 0.12, "phase_rad": -1.0}],
            "flux": [
                {"order": 6, "psi_d_Wb": 8e-4, "psi_q_Wb": 6e-4},
                {"order": 12, "psi_d_Wb": 2e-4, "psi_q_Wb": 2e-4},
            ],
            "load": [{"order": 1, "T_Nm": 0.08, "phase_rad": 0.3}],
            "resonator": [
                {"loop": "current", "angle": "electrical", "order": 6},
                {"loop": "speed", "angle": "mechanical", "order": 72},
                {"loop": "speed", "angle": "external", "order": 1},
            ],
        }
    )


@pytest.fixture(scope="module")
def four_pole_pairs():
    return compare(_four_pole_pairs(), ("mprc", "eso+res"), quick=True, robustness_points=0, cost=False)


def test_a_method_whose_ripple_beats_is_not_settled_and_a_settled_ones_number_is_a_long_runs(four_pole_pairs):
    """eso+res on this motor: its 72 omega ripple wanders (2 s windows of a 12 s run: -22.4 to -32.9 dB
    against PI) and the run's verdict is a limit cycle; the halves of a 1-6 s window agreed to 1 dB, and
    the table read -40.0 dB. Now its row reads "not settled" where those numbers were; MPRC's numbers are
    those of a 12 s run over its last 6 s to 1 dB."""
    comp = four_pole_pairs
    cfg = _four_pole_pairs()
    scenario = {(r["method"], r["scenario"]): r for r in comp.scenario_rows}
    rows = {r["method"]: r for r in comp.rows}
    assert scenario[("eso+res", "case2_10000")]["settled"] is False
    assert all(scenario[(m, "case2_10000")]["settled"] for m in ("pi", "mprc"))
    headline = dict(zip(comp.tables()[0].header, comp.tables()[0].rows[2]))
    assert headline["method"] == "eso+res" and headline["72 ω at 10000 rpm [dB]"] == "not settled"
    assert (
        math.isnan(rows["eso+res"]["10000rpm_cogging_dB"])
        and comp.to_json()["table"][2]["10000rpm_cogging_dB"] is None
    )
    assert any(
        n.startswith("Not settled in 4 times the duration") and "eso+res in case2_10000" in n
        for n in comp.notes
    )
    freqs = _fitted_harmonics(cfg)
    long = {
        m: mprc.simulate(
            method_config(cfg, m), dataclasses.replace(_scenario("case2_10000", m, True), duration_s=12.0)
        )
        for m in ("pi", "mprc", "eso+res")
    }
    fits = {m: r.harmonics("omega_rad_s", freqs, (6.0, 12.0)) for m, r in long.items()}
    assert long["eso+res"].verdict == "limit_cycle"
    for key, w in (("10000rpm_cogging_dB", 72.0), ("10000rpm_rotor_dB", 10000 * RPM)):
        amp = {m: min(f, key=lambda h: abs(h.frequency_rad_s - w)).amplitude for m, f in fits.items()}
        assert rows["mprc"][key] == pytest.approx(20 * math.log10(amp["mprc"] / amp["pi"]), abs=1.0), key


def _fitted_harmonics(cfg):
    from mprc.studies.comparison.steady import resolvable

    return resolvable(default_harmonics(cfg, 1.0, 10000 * RPM))[0]


def test_settling_is_measured_where_the_lowest_harmonic_outlasts_the_pi_stretch(four_pole_pairs, comparison):
    """The 24 rad/s harmonic's period (0.262 s) is longer than the 0.25 s of PI before the switch-on: the
    settling times were n/a for every method, the note saying less than 6 dB was taken off. They start
    from PI's own run now; where one is n/a, the note says why, method by method."""
    rows = {r["method"]: r for r in four_pole_pairs.rows}
    assert 2 * math.pi / 24.0 > 0.25 and min(_fitted_harmonics(_four_pole_pairs())) == 24.0
    for m in ("mprc", "eso+res"):
        assert math.isfinite(rows[m]["settling_cogging_s"]) and math.isfinite(rows[m]["settling_rotor_s"]), (
            rows[m]
        )
    # the corrected preset's plain ESO takes less than 6 dB off at either target
    assert any(
        "n/a for eso at 60 ω, eso at the rotor frequency: less than 6 dB taken off." in n
        for n in comparison.notes
    )
