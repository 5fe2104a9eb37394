"""`mprc reproduce`: the paper's section 4 on the built-in configuration, and its report in a real browser."""

import json
import math

import pytest

from mprc.studies.reproduction.cases import DURATIONS
from mprc.cli import main
from mprc.studies.reproduction.paper import TABLE3
from mprc.studies.reproduction.reproduce import PAPER_SIM

pytestmark = pytest.mark.slow  # one full `mprc reproduce` (about 30 s) feeds every test here


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["reproduce", "--out", str(out), "--json"]) == 0
    return out, json.loads(buf.getvalue())


def rows(summary, table, method):
    return {r["rotor_rpm"]: list(r["harmonics"].values()) for r in summary[table] if r["method"] == method}


def test_pi_values_that_the_calibration_targets_come_out_within_10_percent(reproduction):
    _, s = reproduction
    pi = rows(s, "table3", "PI")
    for rpm in (6000, 10000):
        # calibrated to these: 0.07 % (60 rad/s), 0.4 % (628) and 1.3 % (1047) apart
        assert pi[rpm][0] == pytest.approx(PAPER_SIM[("case2", 60.0)], rel=0.02)
        assert pi[rpm][1] == pytest.approx(PAPER_SIM[("case2", rpm)], rel=0.02)
    real = rows(s, "table3_realistic", "PI")
    exp = {rpm: list(a.values()) for m, rpm, a in TABLE3 if m == "PI"}
    for rpm in (6000, 10000):
        assert real[rpm] == pytest.approx(exp[rpm], rel=0.06)  # 0.3-0.8 %, 1047 rad/s 4.3 %


def test_untargeted_values_are_predictions_close_to_the_paper(reproduction):
    _, s = reproduction
    pi3 = rows(s, "table4", "PI")
    # Table 4's 0.6 rad/s harmonic (0.0001 in the paper) follows from the 60 omega torque alone
    for rpm in (6000, 10000):
        assert pi3[rpm][0] == pytest.approx(7.04e-5, rel=0.03)  # measured 7.02e-5 and 7.06e-5
        assert pi3[rpm][1] == pytest.approx(
            PAPER_SIM[("case3", rpm)], rel=0.04
        )  # 1.1 and 2.2 %: independent of omega


def test_mprc_lowers_every_targeted_harmonic_30_dB_in_the_ideal_run(reproduction):
    _, s = reproduction
    for table, targeted in (("table3", (0, 1)), ("table4", (1,))):
        pi, mp = rows(s, table, "PI"), rows(s, table, "MPRC+PI")
        for rpm in (6000, 10000):
            for i in targeted:
                assert mp[rpm][i] < pi[rpm][i] / 10**1.5, (table, rpm, i, pi[rpm][i], mp[rpm][i])


def test_case_1_and_case_4(reproduction):
    _, s = reproduction
    c1 = s["case1"]
    for key in ("id_A", "iq_error_A"):
        for before, after in zip(c1["PI"][key], c1["MPRC+PI"][key]):
            assert after < before / 10**1.5
    assert s["case4"]["mprc_max_error_rad_s"] < 0.007
    assert s["case4"]["pi_max_error_rad_s"] > 2 * s["case4"]["mprc_max_error_rad_s"]
    g = s[
        "paper_gains"
    ]  # the paper's eps_Omega = 0.6 diverges somewhere in the envelope; the corrected one does not
    assert not g["stable"] and g["config_stable"] and g["simulated_pp_rad_s"] > 10 * g["config_pp_rad_s"]
    # the paper's eps_Omega = 0.6 at 10000 rpm under each PI form: stable under backward Euler only
    forms = s["pi_forms"]["forms"]
    assert [p["stable"] for p in forms["backward"]["points"]] == [True, True]
    assert not forms["tustin"]["points"][1]["stable"] and not forms["forward"]["points"][1]["stable"]


def rendered_text(path) -> str:
    """The report's text as a browser shows it, without a browser: tags stripped, entities decoded."""
    import html
    import re

    return html.unescape(
        re.sub(r"<[^>]+>", " ", re.sub(r"<(style|title)>.*?</\1>", " ", path.read_text(), flags=re.S))
    )


def test_report_opens_with_the_headline_beside_the_paper_in_one_format_per_quantity(reproduction):
    """The first paragraph and table give MPRC+PI against PI on case 2 beside Table 3; dB to 0.1 and amplitudes in
    engineering notation with units throughout; no backtick (code is set as <code>)."""
    import re

    out, s = reproduction
    page = (out / "report.html").read_text()
    body = page[page.index("</h1>") :]
    assert body.startswith("</h1><p>On the paper&#x27;s case 2") and body.index("<table>") < body.index(
        "<h2>"
    )
    first_table = body[body.index("<table>") : body.index("</table>")]
    real, ideal = rows(s, "table3_realistic", "PI"), rows(s, "table3", "PI")
    real_mp, ideal_mp = rows(s, "table3_realistic", "MPRC+PI"), rows(s, "table3", "MPRC+PI")
    for rpm in (6000, 10000):
        for i in (0, 1):
            for pi, mp in ((ideal, ideal_mp), (real, real_mp)):
                assert f"<td>{20 * math.log10(mp[rpm][i] / pi[rpm][i]):+.1f} dB</td>" in first_table
    assert "<td>-16.3 dB</td>" in first_table and "<td>-13.5 dB</td>" in first_table  # Table 3's own changes
    text = rendered_text(out / "report.html")
    assert "`" not in text and "<code>mprc reproduce</code>" in page
    assert all(int(e) % 3 == 0 for e in re.findall(r"\de([-+]?\d+)", text))  # engineering notation only
    assert not re.search(r"\d dB", re.sub(r"[-+]?\d+\.\d dB", "", text))  # every dB to 0.1
    amounts = re.findall(r"([\d.]+) [µm](?:rad/s|A)\b", text)  # every small amplitude: 3 significant digits
    assert len(amounts) > 100 and all(len(a.replace(".", "").lstrip("0")) == 3 for a in amounts), amounts


def test_the_gap_to_the_paper_s_experiment_is_measured_per_candidate(reproduction):
    """Case 2 with the paper's sensors, once per candidate imperfection: the unchanged candidate is the realistic
    Table 3's run, coarser sensors or delays reach the paper's level only with a speed error far above the paper's,
    and the report's table and verdict carry those numbers."""
    out, s = reproduction
    gap = s["suppression_gap"]
    modelled = gap["candidates"][0]["by_rpm"]
    real_pi, real_mp = rows(s, "table3_realistic", "PI"), rows(s, "table3_realistic", "MPRC+PI")
    for rpm in (6000, 10000):
        assert (
            modelled[str(rpm)]["pi_rad_s"] == real_pi[rpm]
            and modelled[str(rpm)]["mprc_rad_s"] == real_mp[rpm]
        )
    by_name = {c["name"]: c["by_rpm"] for c in gap["candidates"]}
    coarse = by_name["resolver of 18 bits"]
    for rpm in ("6000", "10000"):
        assert (
            max(coarse[rpm]["change_dB"]) > max(modelled[rpm]["change_dB"]) + 10
        )  # measured: 17-26 dB shallower
        assert coarse[rpm]["mprc_max_error_rad_s"] > 10 * 0.004  # measured 0.17 rad/s, 43 times the paper's
    detuned = {d["error"]: d["by_rpm"]["10000"]["change_dB"][1] for d in gap["detuning"]}
    assert detuned[0.001] < detuned[0.01] < detuned[0.03]  # measured -48.8, -21.5, -12.5 dB
    page = (out / "report.html").read_text()
    assert "<td>resolver of 18 bits</td>" in page and "<td>yes</td>" in page
    text = rendered_text(out / "report.html")
    assert "the reason cannot be known from the paper, and the candidates stay candidates" in text
    assert f"{coarse['10000']['change_dB'][1]:+.1f} dB" in text


def test_report_files(reproduction):
    out, s = reproduction
    for name in (
        "report.html",
        "summary.md",
        "summary.json",
        "fig9_case1.png",
        "fig10_case2.png",
        "fig11_case3.png",
        "fig12_case4.png",
        "realistic_case2.png",
        "fig8_bode.png",
    ):
        assert (out / name).stat().st_size > 1000, name
    assert s["report"].endswith("report.html")
    for name, figure in s["figures"].items():  # where the files are once the command has finished
        assert figure["path"] == str(out.resolve() / f"{name}.png"), (name, figure["path"])
    md = (out / "summary.md").read_text()
    assert "Table 3" in md and "Table 4" in md and "Case 4" in md
    assert "The PI discretization decides the verdict on the paper's eps_Omega = 0.6" in md


def test_report_loads_in_a_real_browser_and_shows_every_figure_and_table(reproduction, chromium):
    out, s = reproduction
    chromium.get((out / "report.html").resolve().as_uri())
    images = chromium.execute_script(
        "return [...document.images].map(i => [i.alt, i.complete, i.naturalWidth, i.getBoundingClientRect().height])"
    )
    names = {alt for alt, *_ in images}
    assert {"fig8_bode", "fig9_case1", "fig10_case2", "fig11_case3", "fig12_case4", "realistic"} <= names
    for alt, complete, width, height in images:
        assert complete and width > 300 and height > 100, alt
    assert "`" not in chromium.execute_script("return document.body.innerText")
    tables = chromium.execute_script("return [...document.querySelectorAll('table')].map(t => t.rows.length)")
    assert len(tables) >= 7 and all(n >= 2 for n in tables)
    errors = [e for e in chromium.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


def test_figures_9_to_11_plot_what_the_tables_measure(reproduction):
    """The spectra the figures draw, taken at the tables' frequencies over the tables' windows, give the
    tables' PI amplitudes and their suppression (Figure 9: at least the table's, whose rectangular fit
    reads the 1 kHz staircase's leakage under MPRC+PI)."""
    _, s = reproduction
    methods = ("PI", "MPRC+PI")
    c1, freqs1 = s["case1"], [f"{w:.4g}" for w in s["case1"]["PI"]["frequency_rad_s"]]
    tables = {
        "fig9_case1": {
            "i_d": {m: dict(zip(freqs1, c1[m]["id_A"])) for m in methods},
            "i_q_ref - i_q": {m: dict(zip(freqs1, c1[m]["iq_error_A"])) for m in methods},
        }
    }
    for fig, table in (("fig10_case2", "table3"), ("fig11_case3", "table4")):
        tables[fig] = {f"true speed, rotor {r['rotor_rpm']} rpm": {} for r in s[table]}
        for r in s[table]:
            tables[fig][f"true speed, rotor {r['rotor_rpm']} rpm"][r["method"]] = r["harmonics"]
    checked = 0
    for fig, case in (("fig9_case1", "case1"), ("fig10_case2", "case2"), ("fig11_case3", "case3")):
        duration, steady = DURATIONS[False][case]
        drawn = {p["label"]: p for p in s["figures"][fig]["panels"]}
        assert set(drawn) == set(tables[fig]), fig
        for label, table in tables[fig].items():
            p = drawn[label]
            assert p["window_s"] == pytest.approx([steady, duration], abs=1e-3), (fig, label)
            for i, w in enumerate(p["frequency_rad_s"]):
                pi, mp = table["PI"][f"{w:.4g}"], table["MPRC+PI"][f"{w:.4g}"]
                assert p["table"]["PI"][i] == pi and p["table"]["MPRC+PI"][i] == mp, (fig, label, w)
                assert p["plotted"]["PI"][i] == pytest.approx(pi, rel=0.06), (fig, label, w)
                by_table = 20 * math.log10(mp / pi)
                by_figure = 20 * math.log10(p["plotted"]["MPRC+PI"][i] / p["plotted"]["PI"][i])
                if fig == "fig9_case1":
                    assert by_figure < by_table + 1.5, (fig, label, w, by_figure, by_table)
                else:
                    assert by_figure == pytest.approx(by_table, abs=1.5), (fig, label, w, by_figure, by_table)
                checked += 1
    assert checked == 10


def test_realistic_table_4_change_at_60_omega_is_fit_noise_from_the_resolver(reproduction):
    """The realistic case 3's 0.6 rad/s change comes from the resolver quantization's low-frequency speed
    error, not from the rotor resonator: without the quantization PI and MPRC+PI agree and the fit is
    steady; with it one window's fit scatters by a quarter or more of the component."""
    _, s = reproduction
    real = {m: rows(s, "table4_realistic", m) for m in ("PI", "MPRC+PI")}
    for rpm in (6000, 10000):
        check = s["table4_realistic_floor"][str(rpm)]["resolver_quantization"]
        on, off = check["on"], check["off"]
        for m in ("PI", "MPRC+PI"):
            assert on[m]["table_window"] == pytest.approx(real[m][rpm][0], rel=1e-9)  # the table's own window
            assert on[m]["sd"] > 0.25 * on[m]["mean"] and off[m]["sd"] < 0.01 * off[m]["mean"]
            assert on[m]["lf_sensor_error_rms"] > 50 * off[m]["lf_sensor_error_rms"]
            assert on[m]["lf_correlation"] < -0.9
            assert on[m]["lf_true_rms"] > on[m]["whole"]  # the wander exceeds the component's amplitude
        assert abs(20 * math.log10(off["MPRC+PI"]["mean"] / off["PI"]["mean"])) < 0.5


def test_the_gap_verdict_judges_a_candidate_s_error_against_the_as_modelled_run_s():
    """The verdict measures a candidate's speed error against the as-modelled run's own (23.5 mrad/s, itself
    5.9 times the paper's +-4 mrad/s), not against the paper's alone: a candidate at 1.3 times the as-modelled
    error is consistent, one at 6.2 times is not; and each number of the detuning sentence is attributed to
    what computed it, mprc's linear model or the paper's Table 3. (Before: against 2 times the paper's, which
    the as-modelled run already exceeds, and the model's -12.8 dB called "the paper's level".)"""
    from types import SimpleNamespace

    from mprc.studies.reproduction.report import _gap, _paper_changes

    def candidate(name, change_dB, error_rad_s):
        return {
            "name": name,
            "by_rpm": {
                rpm: {"change_dB": [change_dB, change_dB], "mprc_max_error_rad_s": error_rad_s}
                for rpm in ("6000", "10000")
            },
        }

    detuning = [
        {"error": e, "by_rpm": {rpm: {"change_dB": [-20.0, x]} for rpm in ("6000", "10000")}}
        for e, x in ((0.001, -48.8), (0.03, -12.5))
    ]
    rep = SimpleNamespace(
        case2={rpm: SimpleNamespace(freqs_rad_s=[60.0, rpm * math.pi / 30]) for rpm in (6000, 10000)},
        suppression_gap={
            "candidates": [
                candidate("as modelled", -30.0, 0.0235),
                candidate("mild", -14.0, 0.030),
                candidate("coarse", -11.0, 0.146),
            ],
            "detuning": detuning,
        },
    )
    _, text = _gap(rep)
    assert (
        "Of them, these keep the speed error within 2 times the as-modelled run's largest speed error, "
        "23.5 mrad/s (itself 5.9 times the paper's +-4.00 mrad/s): mild."
    ) in text
    assert (
        "coarse (mean shift +19.0 dB, largest error 146 mrad/s: 6.2 times the as-modelled run's, 36 times the "
        "paper's)" in text
    )
    paper = _paper_changes()
    assert (
        f"in mprc's linear model, -48.8 dB at 0.1 %, -12.5 dB at 3 % of the 10000 rpm rotor harmonic, and at 3 % "
        f"-12.5 dB, -12.5 dB of the rotor harmonics at 6000 and 10000 rpm, against the paper's experiment's "
        f"{paper[(6000, 1)]:+.1f} dB, {paper[(10000, 1)]:+.1f} dB (Table 3)"
    ) in text
