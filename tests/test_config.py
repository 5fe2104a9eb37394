"""Configuration: schema, presets, TOML round trip, and one-line errors before any simulation."""

import json
import math
import re

import pytest

from mprc.cli import main
from mprc.config import DEFAULT_PRESET, SCHEMA, Config, ConfigError, load_config, preset, save_config


def test_paper_preset_holds_tables_1_and_2():
    cfg = preset("paper")
    table = {
        "motor.pole_pairs": 10,
        "motor.slots": 60,
        "motor.K_T_Nm_per_A": 1.1,
        "motor.R_s_ohm": 7.4,
        "motor.L_d_H": 6e-3,
        "motor.L_q_H": 6e-3,
        "gimbal.J_kgm2": 0.024,
        "current.K_p_V_per_A": 38,
        "current.K_i_V_per_As": 42000,
        "speed.K_p_As_per_rad": 13,
        "speed.K_i_A_per_rad": 8900,
        "mprc.eps_i": 10000,
        "mprc.eps_v": 8000,
        "mprc.eps_Omega": 0.6,
        "sampling.f_current_Hz": 20000,
        "sampling.f_speed_Hz": 1000,
    }
    for key, value in table.items():
        assert cfg[key] == value, key
    assert cfg.n_cogging == 60 and cfg.psi_f_Wb == pytest.approx(0.0733, abs=1e-4)
    assert cfg.T_speed_s == pytest.approx(1e-3) and cfg.speed_divider == 20


#: unit suffix of a name -> the unit its doc must state in brackets (longest suffixes first)
UNIT_OF_SUFFIX = {
    "_Nms_per_rad": "N m s/rad",
    "_Nm_per_A": "N m/A",
    "_V_per_As": "V/(A s)",
    "_V_per_A": "V/A",
    "_As_per_rad": "A s/rad",
    "_A_per_rad": "A/rad",
    "_rad_s": "rad/s",
    "_kgm2": "kg m^2",
    "_ohm": "ohm",
    "_rad": "rad",
    "_Nm": "N m",
    "_Wb": "Wb",
    "_Hz": "Hz",
    "_H": "H",
    "_V": "V",
    "_A": "A",
    "_s": "s",
}


def _unit_in_doc(doc):
    m = re.search(r"\[([^\]]+)\]", doc)
    return m.group(1) if m else None


def test_every_field_has_unit_doc_and_a_valid_default():
    """Every number says its unit: a unit suffix in its name that its doc states in brackets, or,
    without one, the unit in brackets in its doc ([-] when it has none)."""
    numbers = [(f.name.split(".")[-1], f.doc) for f in SCHEMA if f.kind in ("float", "floats")]
    for f in SCHEMA:
        assert f.doc and f.name.count(".") == (0 if f.kind == "table" else 1)
        assert f.check(f.default) == f.default
        for col in f.columns:
            assert col.doc and col.name.count(".") == 0
            if col.kind == "float":
                numbers.append((col.name, col.doc))
    for name, doc in numbers:
        suffix = next((sfx for sfx in UNIT_OF_SUFFIX if name.endswith(sfx)), None)
        stated = _unit_in_doc(doc)
        assert stated is not None, f"{name}: no [unit] in its doc"
        if suffix is not None:
            assert stated == UNIT_OF_SUFFIX[suffix], (
                f"{name}: the name says {UNIT_OF_SUFFIX[suffix]}, the doc {stated}"
            )


@pytest.mark.parametrize(
    "values, words",
    [
        ({"nope.x": 1}, "unknown configuration key 'nope.x'"),
        ({"motor.L_d_H": -6e-3}, "motor.L_d_H = -0.006 is invalid: expected a number in (0, 10]"),
        ({"motor.R_s_ohm": math.nan}, "motor.R_s_ohm = nan is invalid"),
        ({"motor.pole_pairs": 2.5}, "expected an integer"),
        ({"sensors.speed_chain": "magic"}, "one of sample, position_difference, tracking_observer"),
        ({"sampling.f_speed_Hz": 3000}, "divides sampling.f_current_Hz"),
        ({"inverter.limit": "maybe"}, "true or false"),
        (
            {"cogging": [{"n": n, "T_Nm": 1.0} for n in range(1, 10)]},
            "cogging has 9 rows: expected at most 8",
        ),
        ({"mprc.fade_high_rad_s": 0.01}, "above mprc.fade_low_rad_s"),
        ({"sampling.f_current_Hz": 100, "sampling.f_speed_Hz": 100}, "electrical time constant"),
    ],
)
def test_invalid_values_name_field_value_and_range(values, words):
    with pytest.raises(ConfigError) as err:
        Config(values)
    assert words in str(err.value)


def test_toml_round_trip(tmp_path):
    cfg = preset("paper").replace(
        {
            "mprc.eps_Omega": 0.05,
            "sensors.speed_chain": "tracking_observer",
            "cogging": [{"n": 1, "T_Nm": 1.0}, {"n": 2, "T_Nm": 0.2, "phase_rad": 0.5}],
            "load": [{"order": 2, "T_Nm": 0.1}],
            "rotor_torque": [{"order": 2, "T_Nm": 0.01, "phase_rad": 1.0}],
        }
    )
    assert cfg["cogging"] == (
        {"n": 1, "T_Nm": 1.0, "phase_rad": 0.0},
        {"n": 2, "T_Nm": 0.2, "phase_rad": 0.5},
    )
    save_config(cfg, tmp_path / "c.toml")
    text = (tmp_path / "c.toml").read_text()
    assert "[[cogging]]" in text and "[[flux]]" in text and "[[load]]" in text
    assert load_config(tmp_path / "c.toml") == cfg
    (tmp_path / "bad.toml").write_text("[motor]\nR_s_ohm = -1\n")
    with pytest.raises(ConfigError, match="motor.R_s_ohm = -1"):
        load_config(tmp_path / "bad.toml")


@pytest.mark.parametrize(
    "argv, words",
    [
        (["simulate", "--set", "motor.L_q_H=-1"], "motor.L_q_H"),
        (["simulate", "--set", "gimbal.J_kgm2"], "expected KEY=VALUE"),
        (["simulate", "--config", "/no/such.toml"], "does not exist"),
        (["simulate", "--harmonics", "60,abc"], "--harmonics"),
        (["simulate", "--duration", "-1"], "duration"),
        (["simulate", "--speed", "nan"], "--speed"),
        (["params", "--preset", "none"], "preset"),
        (["simulate", "--duration", "1e5"], "GiB"),
        (["simulate", "--duration", "0.2", "--harmonics", "60"], "steady window"),
        (["simulate", "--speed", "1e300"], "--speed"),
        (["simulate", "--config", "/"], "cannot be read"),
        (["params", "--save", "/", "--force"], "is a directory"),
        (["params", "--save", "/no/such/folder/p.toml"], "No such file or directory"),
    ],
)
def test_cli_errors_are_one_line_with_exit_code_2(argv, words, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path)] if argv[0] == "simulate" else argv) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err and "Traceback" not in err


def test_cli_simulate_writes_files_and_prints_summary(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--rotor-rpm",
                "6000",
                "--duration",
                "0.5",
                "--set",
                "mprc.eps_Omega=0.05",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert {
        "mean_speed_rad_s",
        "speed_range_rad_s",
        "speed_harmonics",
        "id_harmonics",
        "iq_harmonics",
    } <= set(summary)
    freqs = [h["frequency_rad_s"] for h in summary["speed_harmonics"]]
    assert freqs == pytest.approx([60.0, 120.0, 180.0, 240.0, 6000 * 2 * math.pi / 60])
    assert json.loads((out / "summary.json").read_text()) == summary
    assert (out / "timeseries.csv").stat().st_size > 1e5 and (out / "speed_currents.png").exists()


def test_cli_params_lists_and_saves(tmp_path, capsys):
    assert main(["params", "--set", "mprc.eps_v=100", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["mprc.eps_v"]["value"] == 100 and rows["mprc.eps_v"]["default"] == 8000
    assert main(["params", "--save", str(tmp_path / "p.toml")]) == 0
    assert load_config(tmp_path / "p.toml") == preset(DEFAULT_PRESET)
    assert main(["params", "--save", str(tmp_path / "p.toml")]) == 2  # no overwrite without --force
    assert main(["params", "--preset", "paper", "--save", str(tmp_path / "p.toml"), "--force"]) == 0
    assert load_config(tmp_path / "p.toml") == preset("paper")


@pytest.mark.parametrize(
    "table, words",
    [
        (
            '[schedules.speed_ext_1]\nfrequency_rad_s = [0, 382]\ntheta_rad = [0, 1]\ninterpolate = "no"\n',
            "true or false",
        ),
        ("[schedules.speed_ext_1]\nfrequency_rad_s = [0, 382]\ntheta = [0, 1]\n", "has keys"),
        ("[schedules.speed_ext_1]\nfrequency_rad_s = [382, 0]\ntheta_rad = [0, 1]\n", "strictly increasing"),
        (
            "[schedules.rotor]\nfrequency_rad_s = [0]\ntheta_rad = [0]\n",
            "[schedules.rotor] is for no resonator: expected one of current_elec_6",
        ),
        (
            "[schedules.speed_60]\nfrequency_rad_s = [0]\ntheta_rad = [0]\n",
            "[schedules.speed_60] is for no resonator: "
            "expected one of current_elec_6, current_elec_12, speed_mech_60, speed_ext_1",
        ),
    ],
)
def test_schedule_files_are_checked(table, words, tmp_path, capsys):
    (tmp_path / "s.toml").write_text(table)
    assert main(["simulate", "--schedule", str(tmp_path / "s.toml"), "--out", str(tmp_path)]) == 2
    assert words in capsys.readouterr().err


@pytest.mark.parametrize("fmt", ["csv", "npz", "parquet"])
def test_analyze_on_a_simulated_time_series_gives_the_summary_s_harmonics(tmp_path, capsys, fmt, no_figure):
    """The rig path: `mprc analyze` on mprc's own time series reproduces the simulation summary's list."""
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--rotor-rpm",
                "6000",
                "--duration",
                "0.5",
                "--harmonics",
                "60,628.3185307179587",
                "--format",
                fmt,
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    lo, hi = summary["window_s"]
    assert (
        main(
            [
                "analyze",
                str(out / f"timeseries.{fmt}"),
                "--column",
                "omega_rad_s",
                "--time-column",
                "t_s",
                "--harmonics",
                "60,628.3185307179587",
                "--window",
                f"{lo},{hi}",
                "--json",
            ]
        )
        == 0
    )
    measured = json.loads(capsys.readouterr().out)
    assert [set(h) for h in measured] == [set(h) for h in summary["speed_harmonics"]]
    for m, s in zip(measured, summary["speed_harmonics"]):
        assert m["amplitude_rad_s"] == pytest.approx(s["amplitude_rad_s"], rel=1e-9)


def test_cli_speed_profiles_track_the_ripple_by_angle(tmp_path, capsys, no_figure):
    """--speed and --rotor-rpm take profiles; the summary then tracks the ripple by angle (orders)."""
    assert (
        main(
            [
                "simulate",
                "--speed",
                "ramps:0=0.5,1=1.5",
                "--rotor-rpm",
                "steps:0=6000,0.5=10000",
                "--duration",
                "1",
                "--out",
                str(tmp_path),
                "--json",
            ]
        )
        == 0
    )
    s = json.loads(capsys.readouterr().out)
    assert s["speed_harmonics"] == []  # moving frequencies: no fixed-frequency fit by default
    orders = {o["order"]: o for o in s["speed_orders"]}
    assert orders["rotor angle"]["mean_frequency_rad_s"] == pytest.approx(10000 * 2 * math.pi / 60, rel=1e-6)
    # the 60 omega ripple tracks the speed: |Gcv0| x 1.11 N m at about 60 x 1.25 rad/s
    assert 4e-3 < orders["6p theta"]["amplitude_rad_s"] < 1e-2
    for bad, words in (
        ("sine:1", "sine:AMP,HZ"),
        ("steps:0=1,0.5", "steps:T=V"),
        ("ramps:0=150,1=0", "reaches 150"),
    ):
        assert main(["simulate", "--speed", bad, "--out", str(tmp_path)]) == 2
        assert words in capsys.readouterr().err


@pytest.mark.parametrize(
    "text, words",
    [
        (
            "[cogging]\nT_Nm = [1.13]\n",
            "unknown configuration key 'cogging.T_Nm': cogging is a list of [[cogging]] "
            "rows with keys n, T_Nm, phase_rad (one cell: cogging[1].T_Nm)",
        ),
        (
            "[flux]\npsi_d6_Wb = 7.3e-4\n",
            "unknown configuration key 'flux.psi_d6_Wb': flux is a list of [[flux]] rows "
            "with keys order, psi_d_Wb, psi_q_Wb (one cell: flux[1].order)",
        ),
        (
            "[mprc]\ncurrent_q = true\n",
            "unknown configuration key 'mprc.current_q': expected one of mprc.eps_i, "
            "mprc.eps_v, mprc.eps_Omega, mprc.fade_low_rad_s, mprc.fade_high_rad_s, "
            "mprc.hold_decay_s, mprc.marginal_time_constant_s",
        ),
        (
            "[gimbal]\nJ_kg = 0.02\n",
            "unknown configuration key 'gimbal.J_kg' (did you mean 'gimbal.J_kgm2'?): "
            "expected one of gimbal.J_kgm2,",
        ),
        (
            "[motr]\nR_s_ohm = 1\n",
            "unknown configuration key 'motr.R_s_ohm' (did you mean 'motor.R_s_ohm'?): "
            "expected section.key of a section motor, gimbal, rotor,",
        ),
    ],
)
def test_an_unknown_key_exits_2_naming_it_and_the_keys_allowed(text, words, tmp_path, capsys):
    """A disturbance table written as a [section] of scalar keys, a key of no field: one line naming
    the key and what may stand there, for a file and for --set alike, and nothing loads."""
    (tmp_path / "c.toml").write_text(text)
    assert main(["params", "--config", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err
    section, key = text.split("\n")[:2]
    assert main(["params", "--set", f"{section.strip('[]')}.{key.replace(' ', '')}"]) == 2
    assert words in capsys.readouterr().err


def test_new_tables_load_and_cells_set(tmp_path):
    (tmp_path / "new.toml").write_text(
        "[motor]\npole_pairs = 5\nslots = 12\n"
        "[[cogging]]\nn = 1\nT_Nm = 0.5\nphase_rad = 0.0\n[[cogging]]\nn = 2\nT_Nm = 0.1\n"
        "[[flux]]\norder = 6\npsi_d_Wb = 7.3e-4\npsi_q_Wb = 7.3e-4\n[[flux]]\norder = 2\npsi_q_Wb = 1e-4\n"
        "[[load]]\norder = 1\nT_Nm = 0.05\n[[rotor_torque]]\norder = 2\nJrAr_kgm2 = 1e-8\n"
    )
    cfg = load_config(tmp_path / "new.toml")
    assert cfg.n_cogging == 60 and [r["n"] for r in cfg["cogging"]] == [1, 2]
    assert cfg["flux"][1] == {"order": 2, "psi_d_Wb": 0.0, "psi_q_Wb": 1e-4}
    assert [r["order"] for r in cfg.rotor_torques] == [1, 2]
    assert cfg.replace({"disturbance.cogging_order": 72}).n_cogging == 72
    cfg2 = cfg.replace({"flux[2].psi_d_Wb": "2e-4", "load[2].order": 2, "load[2].T_Nm": 0.01})
    assert cfg2["flux"][1]["psi_d_Wb"] == 2e-4 and len(cfg2["load"]) == 2
    cfg3 = cfg.replace({"flux[4].order": 5, "flux[3].order": 4})  # new rows in any order, none left empty
    assert [r["order"] for r in cfg3["flux"]] == [6, 2, 4, 5]


@pytest.mark.parametrize(
    "cells, message",
    [
        (
            ["flux[5].order=6"],
            "flux[5].order = '6' is invalid: flux has 2 rows, expected a row from 1 to 3 (the "
            "existing rows 1 to 2, or 3 for a new row at the end; rows are counted from 1, at most 8: "
            "the C core's capacity)",
        ),
        (
            ["cogging[9].n=1"],
            "cogging[9].n = '1' is invalid: cogging has 1 row, expected a row from 1 to 2 (the "
            "existing row 1, or 2 for a new row at the end; rows are counted from 1, at most 8: the C "
            "core's capacity)",
        ),
        (
            ["cogging[0].n=1"],
            "cogging[0].n = '1' is invalid: cogging has 1 row, expected a row from 1 to 2 (the "
            "existing row 1, or 2 for a new row at the end; rows are counted from 1, at most 8: the C "
            "core's capacity)",
        ),
        (
            [f"load[{i}].order={i}" for i in range(1, 6)],
            "load[5].order = '5' is invalid: load has 4 rows, expected a row from 1 to 4 (the existing rows 1 to 4; rows "
            "are counted from 1, at most 4: the C core's capacity)",
        ),
    ],
)
def test_a_cell_past_the_next_new_row_is_refused_with_the_rows_there_are(capsys, cells, message):
    """Every table refuses a row index by one rule, in one message: how many rows it has and which
    indexes are allowed, the existing rows and the next new one within the C core's capacity (before,
    cogging[9] of 1 row said "from 1 to 8", the capacity, and flux[5] of 2 rows "from 1 to 3")."""
    assert main(["params", "--preset", "paper", *[a for cell in cells for a in ("--set", cell)]]) == 2
    assert capsys.readouterr().err == f"mprc params: error: {message}\n"


@pytest.mark.parametrize(
    "rows, words",
    [
        (
            "[[cogging]]\nn = 1.5\nT_Nm = 1\n",
            "cogging[1].n = 1.5 is invalid: expected an integer in [1, 1000]",
        ),
        ("[[cogging]]\nn = 0\nT_Nm = 1\n", "cogging[1].n = 0 is invalid: expected an integer in [1, 1000]"),
        (
            "[[flux]]\norder = 6\n[[flux]]\norder = 2.5\n",
            "flux[2].order = 2.5 is invalid: expected an integer",
        ),
        ("[[flux]]\norder = 6\n[[flux]]\norder = 6\n", "flux[2] repeats flux[1]: order = 6 is invalid"),
        (
            "[[flux]]\norder = 6\npsi_d = 1e-3\n",
            "flux[1].psi_d is unknown: expected keys order, psi_d_Wb, psi_q_Wb",
        ),
        (
            "[[load]]\norder = 1\nT_Nm = nan\n",
            "load[1].T_Nm = nan is invalid: expected a number in [-1000, 1000]",
        ),
        ("[[load]]\nT_Nm = 1\n", "load[1].order is missing: expected an integer"),
        (
            "".join(f"[[rotor_torque]]\norder = {m}\nT_Nm = 1\n" for m in range(2, 6)),
            "rotor_torque has 4 rows: expected at most 3",
        ),
        (
            "[flux]\npsi_d18_Wb = 1e-3\n",
            "unknown configuration key 'flux.psi_d18_Wb': flux is a list of [[flux]] rows "
            "with keys order, psi_d_Wb, psi_q_Wb (one cell: flux[1].order)",
        ),
        ("[disturbance]\ncogging_order = -60\n", "disturbance.cogging_order = -60 is invalid"),
        # the resonator bank
        (
            '[[resonator]]\nloop = "speed"\norder = 60\nangle = "mech"\n',
            "resonator[1].angle = 'mech' is invalid: expected one of electrical, mechanical, external",
        ),
        (
            '[[resonator]]\nloop = "position"\nangle = "mechanical"\norder = 60\n',
            "resonator[1].loop = 'position' is invalid: expected one of current, speed",
        ),
        (
            '[[resonator]]\nloop = "speed"\nangle = "mechanical"\norder = 0\n',
            "resonator[1].order = 0 is invalid: expected an integer",
        ),
        (
            '[[resonator]]\nloop = "speed"\nangle = "mechanical"\norder = 2.5\n',
            "resonator[1].order = 2.5 is invalid",
        ),
        (
            '[[resonator]]\nloop = "speed"\nangle = "mechanical"\norder = 60\n' * 2,
            "resonator[2] repeats resonator[1]: loop and angle and order = ('speed', 'mechanical', 60) is invalid",
        ),
        (
            "".join(
                f'[[resonator]]\nloop = "speed"\nangle = "mechanical"\norder = {k}\n' for k in range(1, 18)
            ),
            "resonator has 17 rows: expected at most 16 (the C core's capacity, core/control/include/mprc/servo.h)",
        ),
        (
            '[[resonator]]\nloop = "speed"\nangle = "mechanical"\norder = 60\nschedule = "mine"\n',
            "resonator[1].schedule = 'mine' is invalid: expected paper, auto or the name of a [schedules.<name>] table",
        ),
        (
            '[[resonator]]\nloop = "current"\nangle = "electrical"\norder = 6\naxes = "x"\n',
            "resonator[1].axes = 'x' is invalid: expected one of d, q, dq",
        ),
        (
            "[mprc]\nspeed_60 = true\n",
            "unknown configuration key 'mprc.speed_60': expected one of mprc.eps_i, "
            "mprc.eps_v, mprc.eps_Omega, mprc.fade_low_rad_s,",
        ),
    ],
)
def test_bad_rows_exit_2_with_one_line_naming_the_row(rows, words, tmp_path, capsys):
    (tmp_path / "bad.toml").write_text(rows)
    assert main(["simulate", "--config", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()  # nothing simulated


def test_params_lists_the_tables(capsys):
    assert main(["params", "--set", "flux[1].psi_d_Wb=1e-3", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["flux"]["value"][0] == {"order": 6, "psi_d_Wb": 1e-3, "psi_q_Wb": 7.3e-4}
    assert "at most 8 [[flux]] rows" in rows["flux"]["range"]
    assert main(["params"]) == 0
    text = capsys.readouterr().out
    assert "order=6 psi_d_Wb=0.00073 psi_q_Wb=0.00073" in text


def test_a_configuration_copies_and_pickles():
    """Rows are read-only, yet a Config (and a Result's metadata) can be copied and pickled, as
    pandas' attrs and a process pool need."""
    import copy
    import pickle

    cfg = preset("corrected")
    assert pickle.loads(pickle.dumps(cfg)) == cfg
    rows = cfg.as_dict()["cogging"]
    assert copy.deepcopy(rows) == rows and type(copy.deepcopy(rows)[0]) is type(rows[0])
