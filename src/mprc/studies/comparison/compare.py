"""``mprc compare``: PI, MPRC, angle-domain repetitive control and the disturbance observer on the
same plant, sensors and scenarios, in one table.

Every number of the table comes from the runs of one call (`compare`): each method on each scenario
is one `mprc.simulate` run, and its suppression is its harmonic against PI's in the same scenario.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mprc.config import Config
from mprc.errors import InputError, optional_import
from mprc.plotting import save_png, subplots
from mprc.workers import background, workers_count
from mprc.analysis.schedule_resolution import choose_schedules
from mprc.sim.result import Result
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.controllers.methods import REGISTRY, names
from mprc.controllers.methods import method as registered
from mprc.sim.run import run_scenario
from mprc.studies.comparison.steady import (
    SETTLED_DB,
    STEADY_MIN_S,
    STEADY_PARTS,
    STEADY_STEP_S,
    error_stats,
    largest_other_peak,
    nearest,
    resolvable,
    steady_from,
    thinned,
)
from mprc.harmonics import fit_harmonics

__all__ = [
    "COMPARED",
    "SCENARIOS",
    "Comparison",
    "check_methods",
    "method_config",
    "compare",
    "cost_controller",
    "instructions",
    "compare_frame",
    "write_comparison",
    "not_settled",
    "robustness_points_max",
]

#: the methods compared, in the table's order: (name, what it is), from the registry (`mprc.controllers.methods`)
COMPARED = {name: REGISTRY[name].description for name in names("compare")}
#: the scenarios: name -> what it is
SCENARIOS = {
    "case2_6000": "case 2: omega_ref 1 rad/s, rotor 6000 rpm",
    "case2_10000": "case 2: omega_ref 1 rad/s, rotor 10000 rpm",
    "case4": "case 4: omega_ref = sin(2 pi 3 t) rad/s, rotor 10000 rpm",
    "reversal": "slow reversal: omega_ref from -2 to +2 rad/s (over 20 s; 6 s with --quick), rotor 10000 rpm",
    "rotor_step": "rotor speed step 6000 -> 10000 rpm at 2 s (1 s with --quick), omega_ref 1 rad/s",
    "mismatch": "case 2 at 10000 rpm on a plant with J +10 % and K_T -5 % (the controller designed on the nominal)",
}
#: when the compensation switches on [s]
ON_S = 0.25
#: |omega_ref| below which a reversal's error counts as the reversal's [rad/s]
REVERSAL_BAND_RAD_S = 0.2


def _scenario(name: str, method: str, quick: bool) -> Scenario:
    """The Scenario of ``name`` for ``method`` (the simulator's method of its record, which switches on the loops it
    compensates). Constant-speed runs
    last 4 s (1.5 s with ``quick``; `_settled_run` runs them longer where too short for a steady window, and
    again longer while not settled), case 4 and the reversal are summarised over their second half."""
    rotor, speed, on, steady = Profile.constant(10000 * RPM), Profile.constant(1.0), ON_S, None
    duration = 1.5 if quick else 4.0
    if name == "case2_6000":
        rotor = Profile.constant(6000 * RPM)
    elif name == "case4":
        speed, on = Profile.sinusoid(1.0, 3.0), 0.5
    elif name == "reversal":
        duration = 6.0 if quick else 20.0
        speed = Profile.ramps([(0.0, -2.0), (duration, 2.0)])
    elif name == "rotor_step":
        step = 1.0 if quick else 2.0
        rotor, duration, steady = (
            Profile.steps([(0.0, 6000 * RPM), (step, 10000 * RPM)]),
            2 * step,
            1.5 * step,
        )
    return Scenario(
        duration_s=duration,
        speed_ref=speed,
        rotor_speed=rotor,
        current_compensation_on_s=on,
        speed_compensation_on_s=on,
        method=registered(method).simulated,
        record_every=1 if duration <= 5.0 else 20,
        steady_from_s=steady,
    )


#: the float build's run: case 2 at 10000 rpm in float32
FLOAT_RUN = "case2_10000_float"
#: the runs whose steady window is measured (`_settled_run`): the constant-speed ones
CONSTANT_SPEED = ("case2_6000", "case2_10000", "mismatch", "rotor_step", FLOAT_RUN)
#: the longest run of a constant-speed scenario that has not settled, as a multiple of its duration
MAX_LENGTHENING = 4
#: the keys of a method's row measured over the steady windows of constant-speed runs: (those scenarios,
#: whether against PI's runs of them)
MEASURED_IN = {
    **dict.fromkeys(("6000rpm_cogging_dB", "6000rpm_rotor_dB"), (("case2_6000",), True)),
    **dict.fromkeys(
        ("10000rpm_cogging_dB", "10000rpm_rotor_dB", "10000rpm_other_peak_vs_pi_dB"), (("case2_10000",), True)
    ),
    "10000rpm_error_rms_rad_s": (("case2_10000",), False),
    "float_minus_double_cogging_dB": (("case2_10000", FLOAT_RUN), False),
}


def not_settled(scenario_rows) -> set[tuple[str, str]]:
    """The (method, key) of the cells of the methods' rows (`MEASURED_IN`) whose run, or PI's run it is
    measured against, did not settle (``settled`` false in ``scenario_rows``): no number, "not settled"."""
    unsettled = {(s["method"], s["scenario"]) for s in scenario_rows if s["settled"] is False}
    return {
        (m, key)
        for m in dict.fromkeys(s["method"] for s in scenario_rows)
        for key, (names, against_pi) in MEASURED_IN.items()
        if any((m, n) in unsettled or (against_pi and ("pi", n) in unsettled) for n in names)
    }


def _search_from(name: str, quick: bool) -> float:
    """Where the search of a constant-speed run's steady window starts: the switch-on, or the rotor step [s]."""
    return (1.0 if quick else 2.0) if name == "rotor_step" else ON_S


def _settled_run(
    plant: Config,
    scenario: Scenario,
    schedules,
    controller,
    precision: str,
    progress,
    freqs,
    targets,
    search_from_s: float,
) -> tuple[Result, tuple[float, float], bool]:
    """(the run, its steady window [s], whether it settled): ``scenario`` run, and run again twice as long
    (up to `MAX_LENGTHENING` times its duration) while no window of it is steady at ``targets``
    (`mprc.studies.comparison.steady.steady_from` from ``search_from_s``, fitting ``freqs``; a duration too short
    for a window of `STEADY_MIN_S` after ``search_from_s`` is not run); one that never is gets its last
    `STEADY_MIN_S`."""
    duration = scenario.duration_s
    while duration - search_from_s < STEADY_MIN_S and 2 * duration <= MAX_LENGTHENING * scenario.duration_s:
        duration *= 2
    while True:
        r = run_scenario(
            plant,
            dataclasses.replace(scenario, duration_s=duration),
            schedules,
            precision=precision,
            controller=controller,
            progress=progress,
        )
        end = float(r.t_s[-1])
        start = steady_from(r, freqs, targets, search_from_s)
        if start is not None:
            return r, (start, end), True
        if 2 * duration > MAX_LENGTHENING * scenario.duration_s:
            return r, (end - STEADY_MIN_S, end), False
        duration *= 2


def _top_rad_s(cfg: Config) -> float:
    """The speed loop's Nyquist frequency [rad/s]: the top of the spectra searched for other peaks."""
    return math.pi / cfg.T_speed_s


def method_config(cfg: Config, method: str) -> Config:
    """The configuration ``method`` runs on: its record's observer terms (`Method.eso_harmonics`: ``eso``
    without resonant terms, ``eso+res`` with the configured ones or, when none, the bank's); else ``cfg``."""
    terms, configured = registered(method).eso_harmonics, cfg["eso.harmonics"]
    if terms == "none" and configured != "none":
        return cfg.replace({"eso.harmonics": "none"})
    if terms == "bank" and configured == "none":
        return cfg.replace({"eso.harmonics": "bank"})
    return cfg


def _plant(cfg: Config, name: str) -> Config:
    if name == "mismatch":
        return cfg.replace(
            {
                "gimbal.J_kgm2": cfg["gimbal.J_kgm2"] * 1.10,
                "motor.K_T_Nm_per_A": cfg["motor.K_T_Nm_per_A"] * 0.95,
            }
        )
    return cfg


def _freqs(cfg: Config, name: str) -> list[float]:
    """The targeted harmonics of a constant-speed scenario: the cogging's Nco omega (60 omega for the
    paper's motor: the cogging and the 6th electrical) and the rotor frequency [rad/s]."""
    rotor = 6000 * RPM if name == "case2_6000" else 10000 * RPM
    return [float(cfg.n_cogging) * 1.0, rotor]


def _fitted(cfg: Config, name: str) -> tuple[list[float], list[float]]:
    """(the harmonics fitted in a constant-speed scenario, `mprc.harmonics.default_harmonics` at its
    speeds; those left out, too long in period for the steady windows: `steady.resolvable`) [rad/s]."""
    from mprc.harmonics import default_harmonics

    return resolvable(default_harmonics(cfg, 1.0, _freqs(cfg, name)[1]))


#: the window of the settling time's fits [s] (longer where a fitted harmonic's period is)
SETTLING_WINDOW_S = 0.15
#: why a settling time is n/a (`_settling_s`)
NO_DROP, NOT_WITHIN, TOO_SHORT = (
    "less than 6 dB taken off",
    "not within 10 % of its drop by the run's end",
    "the run too short for four fits",
)


def _settling_s(r: Result, freqs, freq: float, start_s: float, before: float) -> tuple[float, str]:
    """(the time from ``start_s`` until the ripple at ``freq`` stays within 10 % of its transient [s], or
    NaN; why it is NaN: `NO_DROP`, `NOT_WITHIN`, `TOO_SHORT`, else ''): its amplitude, fitted with
    ``freqs`` (on the `steady.thinned` samples) over windows of 0.15 s (or one period of the lowest fitted
    harmonic, if longer) every 0.025 s (a window's start), below A_final + 0.1 (``before`` - A_final) from
    then on, ``before`` the level it starts from (PI's amplitude in the same scenario) and A_final the
    median of the last fifth."""
    t, x = thinned(r, freqs)
    width = max(SETTLING_WINDOW_S, 2 * math.pi / min(freqs) + 2 * float(t[1] - t[0]))  # its samples span it
    starts = np.arange(start_s, float(r.t_s[-1]) - width, 0.025)
    if starts.size < 4:
        return math.nan, TOO_SHORT
    amps = np.array([nearest(fit_harmonics(t, x, freqs, window=(t0, t0 + width)), freq) for t0 in starts])
    final = float(np.median(amps[-max(2, amps.size // 5) :]))
    if final > 0.5 * before:  # no transient worth a settling time
        return math.nan, NO_DROP
    limit = final + 0.1 * (before - final)
    above = np.nonzero(amps > limit)[0]
    if not above.size:
        return 0.0, ""
    if above[-1] == amps.size - 1:
        return math.nan, NOT_WITHIN
    return float(starts[above[-1] + 1] - start_s), ""


def _analysis(cfg: Config, method: str) -> tuple[float, float]:
    """(phase margin of the speed loop at omega 1 rad/s [deg]: PI alone for pi and mprc, the ESO loop's for
    eso; the repetitive controllers' plug-in condition, its largest value over the frequencies at 1 rad/s
    and rotor 6000 and 10000 rpm), on the lifted discrete loop; NaN where it does not apply."""
    import control as ct

    from mprc.analysis.discrete import DiscreteLoop
    from mprc.analysis.alternatives import eso_loops_at_case_2, rc_check

    checks = registered(method).checks
    if "eso_loop" in checks:  # the resonant terms at the case 2 rotor speeds: the smaller margin
        return min(e.phase_margin_deg for e in eso_loops_at_case_2(cfg)), math.nan
    if "rc_condition" in checks:
        return math.nan, max(rc_check(cfg, 1.0, rpm * RPM).worst[1] for rpm in (6000, 10000))
    # the rest (the bank, the feedforward, none): the PI loop's margin (the feedforward is open loop; the bank's
    # is mprc design's)
    return float(ct.margin(DiscreteLoop(cfg, 1.0).speed_open_loop_ss())[1]), math.nan


def _db(after: float, before: float) -> float:
    return 20.0 * math.log10(after / before) if after > 0 and before > 0 else math.nan


@dataclass
class Comparison:
    """The tables of `compare` (``rows``: one dict per method, its keys `mprc.studies.comparison.compare_table.COLUMNS`;
    ``scenario_rows``: one per method and scenario, `compare_table.SCENARIO_COLUMNS`), the runs they were
    computed from (``runs[(method, scenario)]``) and each run's steady window [s] (``windows``)."""

    rows: list[dict[str, Any]]
    scenario_rows: list[dict[str, Any]]
    runs: dict[tuple[str, str], Result] = field(repr=False)
    windows: dict[tuple[str, str], tuple[float, float]]
    notes: list[str]
    quick: bool
    n_cogging: int

    @property
    def columns(self) -> list[str]:
        return list(self.rows[0]) if self.rows else []

    def to_pandas(self):
        """The table as a DataFrame (index: method; ``attrs``: the notes, the scenarios and the scenario table)."""
        pd = optional_import("pandas", "notebook", "Comparison.to_pandas")
        df = pd.DataFrame(self.rows).set_index("method")
        df.attrs["notes"] = list(self.notes)
        df.attrs["scenarios"] = dict(SCENARIOS)
        df.attrs["scenario_table"] = pd.DataFrame(self.scenario_rows)
        return df

    def to_json(self) -> dict[str, Any]:
        from mprc.studies.comparison.compare_table import COLUMNS, SCENARIO_COLUMNS

        def plain(rows):
            return [
                {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}
                for row in rows
            ]

        w = f"{self.n_cogging} omega"
        return {
            "quick": self.quick,
            "scenarios": SCENARIOS,
            "methods": {m: COMPARED[m] for m in (r["method"] for r in self.rows)},
            "columns": {k: name.format(w=w) for k, (name, _) in COLUMNS.items()},
            "scenario_columns": {k: name.format(w=w) for k, (name, _) in SCENARIO_COLUMNS.items()},
            "table": plain(self.rows),
            "scenario_table": plain(self.scenario_rows),
            "notes": self.notes,
        }

    def tables(self):
        """The headline table, the scenarios' and the methods' details, as `mprc.tables.Table`s."""
        from mprc.studies.comparison.compare_table import tables

        return tables(self.rows, self.scenario_rows, f"{self.n_cogging} ω", not_settled(self.scenario_rows))

    def to_markdown(self) -> str:
        return "\n".join(t.markdown() for t in self.tables())


def check_methods(methods) -> list[str]:
    """``pi`` and ``methods`` without repeats, in order (an alias, `mprc.controllers.methods.ALIASES`, as
    the method it names); InputError naming the first unknown one."""
    methods = [registered(m, "--methods", tuple(COMPARED)).name for m in methods]
    return list(dict.fromkeys(("pi", *methods)))


#: Sobol points of the robustness study per method in `compare` (and with ``quick``)
ROBUSTNESS_POINTS, ROBUSTNESS_POINTS_QUICK = 64, 16


def robustness_points_max() -> int:
    """The most Sobol points `compare` runs per method: the robustness study's ``plan.max_runs``
    (`robustness` runs one simulation a point)."""
    from mprc.studies.sweeps.spec import PLAN_DEFAULTS
    from mprc.studies.sweeps.studies import STUDIES

    return int(STUDIES["robustness"]["plan"].get("max_runs", PLAN_DEFAULTS["max_runs"]))


def robustness_spec(cfg_file: Path, method: str, points: int, reference: bool = False) -> dict:
    """The tables of `mprc sweep --study robustness` (`mprc.studies.sweeps.studies.STUDIES`) for ``method``
    over the configuration in ``cfg_file`` (the base every varied field's percentages refer to), with
    ``points`` Sobol points; without ``reference`` no PI reference runs (``plan.reference = false``:
    `robustness` reads the verdicts only, and a point's run is the same without them)."""
    import copy

    from mprc.studies.sweeps.studies import STUDIES

    spec = copy.deepcopy(STUDIES["robustness"])
    spec["base"] = {"config": str(cfg_file)}
    spec["scenario"]["controller"] = method
    spec["plan"]["n"] = points
    spec["plan"]["reference"] = reference
    return spec


def robustness(cfg: Config, methods, points: int, progress: bool | None = None) -> dict[str, float]:
    """The fraction of the robustness study's ``points`` (`robustness_spec`, without PI references) that
    settled, per method (pi: its PI runs; every method's controller designed on ``cfg``'s nominal plant),
    run in this process (``progress``: the sweeps' bars, as `mprc.studies.sweeps.sweep`'s)."""
    import tempfile

    from mprc.config import save_config
    from mprc.studies.sweeps import sweep

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, m in enumerate(methods):  # eso+res: the ESO on its configuration (method_config)
            path = Path(tmp) / f"nominal_{i}.toml"
            save_config(method_config(cfg, m), path)
            out[m] = float(
                sweep(
                    robustness_spec(path, registered(m).simulated, points), workers=1, progress=progress
                ).summary["fraction_settled"]
            )
    return out


def cost_controller(cfg: Config, method: str, quick: bool = False) -> dict[str, Any]:
    """The controller whose instructions per tick `compare` counts for ``method``: the keyword arguments
    of `mprc.deploy.cost.instructions_per_tick` (the method's configuration, `method_config`; the
    simulator's method and which loops' compensation is on, as in the method's case 2 run, `_scenario`)."""
    sc = _scenario("case2_10000", method, quick)
    return {
        "cfg": method_config(cfg, method),
        "method": sc.method,
        "current_on": math.isfinite(sc.current_compensation_on_s),
        "speed_on": math.isfinite(sc.speed_compensation_on_s),
    }


#: the precisions the instructions per tick are counted in
_PRECISIONS = ("double", "float")


def _uncounted(methods) -> dict[str, dict[str, float]]:
    """The instructions-per-tick table with nothing counted: NaN for each method and precision."""
    return {m: dict.fromkeys(_PRECISIONS, math.nan) for m in methods}


def instructions(
    cfg: Config, methods, schedules=None, quick: bool = False, precisions=_PRECISIONS
) -> tuple[dict[str, dict[str, float]], list[str]]:
    """Instructions per 20 kHz tick of each method's exported C controller (`cost_controller`,
    `mprc.deploy.cost.instructions_per_tick`) in ``precisions`` (default double and float):
    ``{method: {"double": x, "float": y}}`` (NaN where not counted) and the notes on what was not:
    one line when valgrind or the C compiler is missing, one per method whose count failed."""
    import tempfile

    from mprc.deploy.cost import compile_controller, instructions_per_tick, missing_tools

    out = _uncounted(methods)
    missing = missing_tools()
    if missing:
        return out, [f"instructions_per_tick: n/a: {missing} (needs valgrind and a C compiler)."]
    notes = []

    def failed(what: str, e: Exception) -> str:
        detail = (e.stderr or "").strip().splitlines() if isinstance(e, subprocess.CalledProcessError) else []
        return f"instructions_per_tick: n/a for {what}: {detail[0] if detail else (str(e).splitlines() or [repr(e)])[0]}"

    with tempfile.TemporaryDirectory(prefix="mprc-compare-cost-") as tmp:
        for p in precisions:
            try:  # the controller's sources once per precision, linked into every method's driver
                objects = compile_controller(Path(tmp), p)
            except (OSError, subprocess.CalledProcessError) as e:
                notes.append(failed(f"the {p} build", e))
                continue
            for m in methods:
                try:
                    bank_schedules = schedules if registered(m).uses_bank else None
                    out[m][p] = instructions_per_tick(
                        precision=p,
                        schedules=bank_schedules,
                        objects=objects,
                        **cost_controller(cfg, m, quick),
                    )
                except (RuntimeError, OSError, subprocess.CalledProcessError, InputError) as e:
                    notes.append(failed(f"{m} ({p})", e))
    return out, notes


def compare(
    cfg: Config,
    methods=tuple(COMPARED),
    quick: bool = False,
    progress=None,
    robustness_points: int | None = None,
    cost: bool = True,
    workers: int = 1,
) -> Comparison:
    """Run every method of ``methods`` on every scenario of `SCENARIOS` and tabulate them.

    Parameters
    ----------
    cfg : Config
        The plant, sensors and every method's parameters (``resonator`` rows, ``rc.*``, ``eso.*``).
    methods : sequence of str
        Among `COMPARED`; PI is always run (the reference).
    quick : bool
        Shorter runs (a smoke test: 1.5 s instead of 4; a constant-speed run lasts longer where too short
        for a steady window, and is run again longer while it has none, as without ``quick``).
    robustness_points : int, optional
        Sobol points of the robustness study per method, 0 (not run) to `robustness_points_max` (default
        `ROBUSTNESS_POINTS`, with ``quick`` `ROBUSTNESS_POINTS_QUICK`).
    cost : bool
        Count each method's instructions per 20 kHz tick under callgrind (`instructions`); False: the columns
        are n/a.
    workers : int
        With more than one (``mprc compare``'s default: all cores), the robustness study (one call per
        method) and the instruction counts (one per precision) run in ``workers`` worker processes while
        this process runs the scenarios; a script that does this calls `compare` under
        ``if __name__ == "__main__":``.
        1: all in this process. The table is the same either way.

    Returns
    -------
    Comparison
        ``rows``, one per method: the suppression [dB] against PI of the cogging's Nco omega (60 omega
        for the paper's motor; the ``*_cogging_*`` keys) and of the rotor frequency in case 2 at 6000 and
        10000 rpm; the speed error's RMS and the largest spectral peak outside the targets against PI's in
        case 2 at 10000 rpm; the worst verdict over the runs; case 4's largest |omega - omega_ref| and the
        slow reversal's (|omega_ref| < 0.2 rad/s); the settling time of the suppression at Nco omega and
        at the rotor frequency in case 2 at 10000 rpm; the largest saturated fractions; the bytes of the
        method's own state; the float32 build's suppression at Nco omega minus the double's; the
        fraction of the robustness study's points that settled (`robustness`); the instructions per
        20 kHz tick of the method's exported C controller, double and float (`instructions`).
        ``scenario_rows``, one per method and scenario: the steady window (measured from the run,
        `mprc.studies.comparison.steady.steady_from`), the suppressions there, the speed error's RMS and
        peak-to-peak, the largest spectral peak outside the targets and the verdict.
    """
    methods = check_methods(methods)
    workers = workers_count(workers)
    if robustness_points is None:
        robustness_points = ROBUSTNESS_POINTS_QUICK if quick else ROBUSTNESS_POINTS
    top = robustness_points_max()
    if (
        isinstance(robustness_points, bool)
        or not isinstance(robustness_points, int)
        or not 0 <= robustness_points <= top
    ):
        raise InputError(
            f"--robustness = {robustness_points!r} is invalid: expected an integer from 0 (none) to {top}"
        )
    from mprc.analysis.scenario_checks import check_before_run

    for m in methods:  # before any run (the feedforward's calibration is one)
        for name in ("case2_10000", "case2_6000"):
            check_before_run(cfg, _scenario(name, m, quick))
    if any("ff" in registered(m).parts for m in methods) and not cfg["ff.table_A"]:
        from mprc.analysis.feedforward_calibration import calibrate

        cfg = calibrate(cfg).config(cfg)  # the default calibration move, on this plant
    # the bank's schedules once for every run (an auto row is a design): the controller is always cfg's
    schedules = choose_schedules(cfg)
    runs: dict[tuple[str, str], Result] = {}
    windows: dict[tuple[str, str], tuple[float, float]] = {}
    settled: dict[tuple[str, str], bool | None] = {}
    # the robustness study (a call per method) and the counts (a call per precision) in the workers,
    # without bars there, the scenarios here meanwhile: 2-3 times this process's share, hence as many
    # workers as cores beside it
    with background(workers if workers > 1 else 0, ["mprc.studies.comparison.compare"]) as submit:
        bars = False if workers > 1 else None
        robust_of = (
            {m: submit(robustness, cfg, (m,), robustness_points, bars) for m in methods}
            if robustness_points
            else {}
        )
        counted = (
            [submit(instructions, cfg, methods, schedules, quick, (p,)) for p in _PRECISIONS] if cost else []
        )
        for m in methods:
            mcfg = method_config(cfg, m)
            for name in (*SCENARIOS, FLOAT_RUN):
                plant = _plant(mcfg, name)
                scenario = _scenario("case2_10000" if name == FLOAT_RUN else name, m, quick)
                precision = "float" if name == FLOAT_RUN else "double"
                controller = mcfg if plant is not mcfg else None
                if name in CONSTANT_SPEED:
                    runs[(m, name)], windows[(m, name)], settled[(m, name)] = _settled_run(
                        plant,
                        scenario,
                        schedules,
                        controller,
                        precision,
                        progress,
                        _fitted(cfg, name)[0],
                        _freqs(cfg, name),
                        _search_from(name, quick),
                    )
                else:
                    runs[(m, name)] = run_scenario(
                        plant, scenario, schedules, controller=controller, progress=progress
                    )
                    windows[(m, name)], settled[(m, name)] = scenario.steady_window_s, None
        robust = {m: f.result()[m] for m, f in robust_of.items()}
        ticks, cost_notes = _uncounted(methods), []
        for p, f in zip(_PRECISIONS, counted):
            counts, notes = f.result()
            for m in methods:
                ticks[m][p] = counts[m][p]
            cost_notes += [n for n in notes if n not in cost_notes]  # (a missing tool: the same line twice)
    if not cost:
        cost_notes = ["instructions_per_tick: not counted (--no-cost)."]
    from mprc.deploy.cost import N1, N2

    cost_ticks = (N1, N2)
    w_cogging = float(cfg.n_cogging)
    fits = {
        key: r.harmonics("omega_rad_s", _fitted(cfg, key[1])[0], windows[key])
        for key, r in runs.items()
        if key[1] in CONSTANT_SPEED
    }
    peaks = {
        key: largest_other_peak(
            r, windows[key], _fitted(cfg, key[1])[0], _freqs(cfg, key[1]), _top_rad_s(cfg)
        )
        for key, r in runs.items()
        if key[1] in CONSTANT_SPEED
    }

    def amp(m, name, w):
        return nearest(fits[(m, name)], w)

    scenario_rows = []
    for (m, name), r in runs.items():
        rms, ptp = error_stats(r, windows[(m, name)])
        row = {
            "method": m,
            "scenario": name,
            "steady_from_s": windows[(m, name)][0],
            "steady_to_s": windows[(m, name)][1],
            "settled": settled[(m, name)],
            "cogging_dB": math.nan,
            "rotor_dB": math.nan,
            "error_rms_rad_s": rms,
            "error_peak_to_peak_rad_s": ptp,
            "other_peak_rad_s": math.nan,
            "other_peak_amplitude_rad_s": math.nan,
            "other_peak_vs_pi_dB": math.nan,
            "verdict": r.assessment_from(windows[(m, name)][0]).verdict,
        }
        if name in CONSTANT_SPEED:
            rotor = _freqs(cfg, name)[1]
            peak, pi_peak = peaks[(m, name)], peaks[("pi", name)]
            row.update(
                cogging_dB=_db(amp(m, name, w_cogging), amp("pi", name, w_cogging)),
                rotor_dB=_db(amp(m, name, rotor), amp("pi", name, rotor)),
                other_peak_rad_s=peak.frequency_rad_s,
                other_peak_amplitude_rad_s=peak.amplitude_rad_s,
                other_peak_vs_pi_dB=_db(peak.amplitude_rad_s, pi_peak.amplitude_rad_s),
            )
        scenario_rows.append(row)
    of = {(s["method"], s["scenario"]): s for s in scenario_rows}
    rows, settling_na = [], {}
    for m in methods:
        row: dict[str, Any] = {"method": m}
        for name, label in (("case2_6000", "6000rpm"), ("case2_10000", "10000rpm")):
            row[f"{label}_cogging_dB"] = of[(m, name)]["cogging_dB"]
            row[f"{label}_rotor_dB"] = of[(m, name)]["rotor_dB"]
        row["10000rpm_error_rms_rad_s"] = of[(m, "case2_10000")]["error_rms_rad_s"]
        row["10000rpm_other_peak_vs_pi_dB"] = of[(m, "case2_10000")]["other_peak_vs_pi_dB"]
        verdicts = [of[(m, name)]["verdict"] for name in SCENARIOS]
        row["verdict"] = next(
            (v for v in ("diverged", "diverging", "limit_cycle") if v in verdicts), "settled"
        )
        r4 = runs[(m, "case4")]
        w4 = r4.t_s >= windows[(m, "case4")][0]
        row["case4_max_error_rad_s"] = float(
            np.max(np.abs(r4["omega_rad_s"][w4] - r4["omega_ref_rad_s"][w4]))
        )
        rr = runs[(m, "reversal")]
        band = (np.abs(rr["omega_ref_rad_s"]) < REVERSAL_BAND_RAD_S) & (rr.t_s > 1.0)
        row["reversal_max_error_rad_s"] = float(
            np.max(np.abs(rr["omega_rad_s"][band] - rr["omega_ref_rad_s"][band]))
        )
        r2, fitted = runs[(m, "case2_10000")], _fitted(cfg, "case2_10000")[0]
        for key, w, what in (
            ("settling_cogging_s", w_cogging, f"{cfg.n_cogging} ω"),
            ("settling_rotor_s", 10000 * RPM, "the rotor frequency"),
        ):
            row[key], why = (
                _settling_s(r2, fitted, w, ON_S, amp("pi", "case2_10000", w))
                if registered(m).loops
                else (math.nan, "")
            )  # nothing switches on
            if why:
                settling_na.setdefault(why, []).append(f"{m} at {what}")
        sat = [runs[(m, name)].saturated_fraction for name in SCENARIOS]
        row["voltage_saturated"] = max(s["voltage"] for s in sat)
        row["current_saturated"] = max(s["current"] for s in sat)
        row["phase_margin_deg"], row["rc_worst_factor"] = _analysis(method_config(cfg, m), m)
        row["state_bytes"] = registered(m).state_bytes(cfg)
        row["float_minus_double_cogging_dB"] = _db(
            amp(m, FLOAT_RUN, w_cogging), amp(m, "case2_10000", w_cogging)
        )
        row["robust_settled_fraction"] = robust.get(m, math.nan)
        row["instructions_per_tick"] = ticks[m]["double"]
        row["instructions_per_tick_float"] = ticks[m]["float"]
        rows.append(row)
    for m, key in not_settled(scenario_rows):  # no number from a run that never settled
        next(row for row in rows if row["method"] == m)[key] = math.nan
    left_out = sorted({f for name in CONSTANT_SPEED for f in _fitted(cfg, name)[1]})
    unsettled = [f"{m} in {name}" for (m, name), s in settled.items() if s is False]
    part_s = STEADY_MIN_S / STEADY_PARTS
    notes = [
        "Steady windows: each method's own in each constant-speed scenario (case 2, the mismatch, the rotor step "
        "and the float build), measured from its run: the first start, from the switch-on (the rotor step: the "
        f"step) in steps of {STEADY_STEP_S:g} s, whose window to the run's end (at least {STEADY_MIN_S:g} s) has "
        f"each target's amplitude fitted over each of its {STEADY_PARTS} equal parts within {SETTLED_DB:g} dB of "
        "the others and the run's verdict over it settled (the scenarios' settled column: both hold; their verdict "
        "column: the verdict over the window); a run too short for such a window lasts twice as long, and one "
        f"with none is run again twice as long, up to {MAX_LENGTHENING} times its duration (4 s; 1.5 s with --quick). Case 4 and the reversal: "
        "the second half of the run.",
        *(
            [
                f"Not settled in {MAX_LENGTHENING} times the duration (the scenarios' table shows its last "
                f'{STEADY_MIN_S:g} s; a method\'s row reads "not settled" where a number would come from such a run, '
                "its own or PI's it is measured against): " + ", ".join(unsettled) + "."
            ]
            if unsettled
            else []
        ),
        *(
            [
                f"Harmonics {', '.join(f'{f:g}' for f in left_out)} rad/s left out of every fit: longer in period "
                f"than a part of the shortest steady window ({part_s:g} s)."
            ]
            if left_out
            else []
        ),
        "Suppression: the true speed's harmonic fitted over the steady window, against PI's in the same scenario "
        "(over PI's own window) [dB]; negative is better.",
        "Speed error: omega - omega_ref over the steady window, its RMS and peak-to-peak. Largest other peak: the "
        "largest line of the speed's Hann-windowed spectrum over the steady window outside the two targets "
        f"(three lines either side), from 5 rad/s to the speed loop's Nyquist frequency ({_top_rad_s(cfg):.0f} "
        "rad/s), its amplitude fitted with the run's harmonics, against PI's largest such peak in the same scenario "
        "[dB]: positive is ripple PI does not have.",
        "Settling: from the switch-on at 0.25 s (before it every method runs the PI cascade) until the ripple "
        "(fitted over 0.15 s windows every 25 ms, by the window's start; one period of the lowest fitted harmonic "
        "where that is longer) stays within 10 % of its transient from PI's level (PI's amplitude over its steady "
        "window) to its final one (the median of the last fifth of the fits); pi: nothing switches on."
        + "".join(f" n/a for {', '.join(cells)}: {why}." for why, cells in settling_na.items()),
        "State bytes: the method's own state, tables and parameters beyond the PI cascade's, from the C sizes (double).",
        "Phase margin: the speed loop's at omega 1 rad/s on the lifted discrete loop (PI alone for pi and mprc, "
        "whose resonators are judged by their spectral radius in mprc design; for eso the ESO loop with its own "
        "controller, eso.controller_bandwidth_rad_s; for eso+res with the resonant terms at 6000 and 10000 rpm, "
        "the smaller); RC factor: the repetitive controllers' plug-in "
        "condition (|q (1 - k_r a T e^(j w m Ts))|, or with both tables the spectral radius of the loop of their "
        "delays) at its largest over the frequencies to Nyquist (below 1: stable).",
        f"Robust share settled: the share of {robustness_points} Sobol points of the robustness study "
        "(mprc sweep --study robustness: J +-10 %, K_T +-5 %, L and R_s +-20 %, the disturbances +-50 %, a tick "
        "of extra speed delay or none, the rotor at 6000-10000 rpm; each method designed on the nominal plant) "
        "whose run settled (n/a: not run).",
        "Instructions per tick (double; and the float build): the mean instructions per 20 kHz tick of the method's "
        "controller exported as C (mprc.deploy.cost, the driver of benchmarks/controller_cost.py: callgrind, "
        f"cc -O2 -ffp-contract=off, (Ir(N2) - Ir(N1)) / (N2 - N1) with N1, N2 = {cost_ticks[0]}, {cost_ticks[1]}), the speed task every "
        f"{cfg.speed_divider}th tick included, at omega 1 rad/s and rotor 10000 rpm with the compensation on as in "
        "these runs; pi: the PI cascade without the bank.",
        *cost_notes,
        "ff: calibrated in this run by mprc calibrate's default move (2 turns each way at 0.5 rad/s, 256 entries, "
        "4 harmonic pairs of Nco theta, rotor at rest) unless the configuration has a table.",
    ]
    from mprc.analysis.method_scan import method_scan, scan_line

    notes += [
        f"{m}: the bank with theta = 0 at every speed (its phase margin: the PI loop's); its loop by the "
        f"frozen-frequency scan (mprc design --controller {m}): {scan_line(method_scan(cfg, m))}."
        for m in methods
        if registered(m).phase == "zero"
    ]
    return Comparison(rows, scenario_rows, runs, windows, notes, quick, int(cfg.n_cogging))


def compare_frame(
    cfg: Config | str = "corrected",
    methods=tuple(COMPARED),
    quick: bool = False,
    cost: bool = True,
    robustness_points: int | None = None,
):
    """`compare` as a pandas DataFrame (one row per method; its HTML repr shows in a notebook)."""
    from mprc.config import preset

    return compare(
        preset(cfg) if isinstance(cfg, str) else cfg,
        methods,
        quick,
        robustness_points=robustness_points,
        cost=cost,
    ).to_pandas()


def _figure(comp: Comparison, path: Path) -> None:
    """Spectra of the speed in case 2 at 10000 rpm and time traces, side by side, one line per method."""
    fig, (ax1, ax2) = subplots(1, 2, figsize=(13, 4.5))
    for k, row in enumerate(comp.rows):
        m = row["method"]
        r = comp.runs[(m, "case2_10000")]
        t0, t1 = comp.windows[(m, "case2_10000")]
        keep = (r.t_s >= t0) & (r.t_s <= t1)
        x = r["omega_rad_s"][keep] - np.mean(r["omega_rad_s"][keep])
        dt = float(r.t_s[1] - r.t_s[0])
        spec = np.abs(np.fft.rfft(x * np.hanning(x.size))) * 2 / (0.5 * x.size)
        w = 2 * np.pi * np.fft.rfftfreq(x.size, dt)
        sel = (w > 5) & (w < 2500)
        ax1.semilogy(w[sel], spec[sel], label=m, lw=0.9)
        ax2.plot(
            r.t_s,
            r["omega_rad_s"] - r["omega_ref_rad_s"] - 0.05 * k,
            label=f"{m} (offset -{0.05 * k:.2f})",
            lw=0.6,
        )
    ax1.set(
        xlabel="frequency [rad/s]",
        ylabel="speed amplitude [rad/s]",
        title="case 2, 10000 rpm: spectrum (each steady window)",
    )
    ax2.set(
        xlabel="t [s]",
        ylabel="omega - omega_ref [rad/s]",
        title="case 2, 10000 rpm: speed error (switch-on at 0.25 s)",
    )
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    save_png(fig, path, 110)


#: the widest the HTML page's body gets [px]: it fits a 1400 px window
HTML_WIDTH_PX = 1300


def write_comparison(comp: Comparison, out_dir: str | Path) -> dict[str, Path]:
    """comparison.json, comparison.md, comparison.png and a self-contained comparison.html in ``out_dir``."""
    out = Path(out_dir)
    paths = {
        "json": out / "comparison.json",
        "markdown": out / "comparison.md",
        "figure": out / "comparison.png",
        "html": out / "comparison.html",
    }
    paths["json"].write_text(json.dumps(comp.to_json(), indent=1))
    md = [
        "# mprc compare: the alternatives on the same plant",
        "",
        *[f"- **{m}**: {COMPARED[m]}" for m in (r["method"] for r in comp.rows)],
        "",
        "Scenarios: " + "; ".join(f"`{k}` {v}" for k, v in SCENARIOS.items()) + ".",
        "",
        comp.to_markdown(),
        "",
        *[f"- {n}" for n in comp.notes],
        "",
    ]
    paths["markdown"].write_text("\n".join(md))
    _figure(comp, paths["figure"])
    img = base64.b64encode(paths["figure"].read_bytes()).decode()
    from mprc.tables import CSS

    headline, *details = comp.tables()
    paths["html"].write_text(
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>mprc compare</title><style>{CSS}"
        f"body{{max-width:{HTML_WIDTH_PX}px}}table{{font-size:12px}}td{{text-align:right}}</style></head><body>"
        "<h1>The alternatives to MPRC on the same plant</h1><ul>"
        + "".join(
            f"<li><b>{m}</b>: {html.escape(COMPARED[m])}</li>" for m in (r["method"] for r in comp.rows)
        )
        + "</ul><p>"
        + html.escape("; ".join(f"{k}: {v}" for k, v in SCENARIOS.items()))
        + "</p>"
        + headline.html()
        + f"<figure><img alt='spectra and time traces' src='data:image/png;base64,{img}'>"
        "<figcaption>Left: the speed's spectrum over each method's steady window of case 2 at 10000 rpm; right: "
        "the speed error over the run, one method under the other.</figcaption></figure>"
        + "".join(t.html() for t in details)
        + "<ul>"
        + "".join(f"<li>{html.escape(n)}</li>" for n in comp.notes)
        + "</ul></body></html>"
    )
    return paths
