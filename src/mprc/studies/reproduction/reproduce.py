"""``mprc reproduce``: the paper's section 4 (cases 1-4, Figures 8-12, Tables 3-4) beside its numbers."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mprc.studies.reproduction import figures
from mprc.studies.reproduction.figures import PlottedFigure
from mprc.analysis.envelope import default_grid, stability_scan
from mprc.analysis.schedule_resolution import choose_schedules
from mprc.analysis.pi_forms import pi_form_table
from mprc.studies.reproduction.disturbance_calibration import (
    ROTOR_RPMS,
    DisturbanceCalibration,
    calibrate_disturbances,
)
from mprc.studies.reproduction.cases import (
    FLOOR_DURATIONS,
    CaseRun,
    run_case1,
    run_case4,
    run_floor_check,
    run_steady_case,
)
from mprc.config import Config, preset
from mprc.controllers.schedule_choice import paper_schedules
from mprc.studies.reproduction.paper import SIMULATION, TABLE3, TABLE4
from mprc.studies.reproduction.suppression_gap import suppression_gap
from mprc.sim.scenario import Profile, Scenario
from mprc.sim.run import run_scenario
from mprc.workers import background, workers_count

__all__ = ["Reproduction", "reproduce", "PAPER_SIM"]

#: Section 4.2's simulated PI amplitudes (half its peak-to-peak values), in the tables' layout
PAPER_SIM = {
    ("case2", 60.0): SIMULATION["pp_60_at_1"] / 2,
    ("case3", 0.6): SIMULATION["pp_60_at_0.01"] / 2,
    **{(case, rpm): SIMULATION["pp_rotor"][rpm] / 2 for case in ("case2", "case3") for rpm in ROTOR_RPMS},
}


@dataclass
class Reproduction:
    """Every run of the reproduction and what they give."""

    config: Config
    realistic_config: Config
    quick: bool
    calibrations: dict[str, DisturbanceCalibration]
    case1: CaseRun
    case2: dict[int, CaseRun]
    case3: dict[int, CaseRun]
    case4: CaseRun
    realistic: dict[str, dict[int, CaseRun]]  # "case2"/"case3" -> rpm -> run
    design: dict = field(default_factory=dict)
    paper_gains: dict = field(default_factory=dict)
    floor: dict[int, dict] = field(default_factory=dict)  # rpm -> run_floor_check of the realistic case 3
    figures: dict[str, Path] = field(default_factory=dict)
    spectra: dict[str, PlottedFigure] = field(default_factory=dict)  # what Figures 9-11 plot
    seconds: float = 0.0
    pi_forms: dict = field(default_factory=dict)  # mprc.analysis.pi_forms.pi_form_table of the paper preset
    suppression_gap: dict = field(
        default_factory=dict
    )  # mprc.studies.reproduction.suppression_gap.suppression_gap

    def table(self, number: int, runs: dict[int, CaseRun] | None = None) -> list[dict]:
        """Table 3 (case 2) or 4 (case 3) in the paper's layout, from ``runs`` (default: ideal)."""
        case, paper_rows = ("case2", TABLE3) if number == 3 else ("case3", TABLE4)
        runs = runs or (self.case2 if number == 3 else self.case3)
        rows = []
        for method, rpm, _ in paper_rows:
            run = runs[rpm]
            rows.append(
                {
                    "method": method,
                    "rotor_rpm": rpm,
                    "gimbal_speed_rad_s": run.extra["omega_rad_s"],
                    "harmonics": {f"{w:.4g}": a for w, a in zip(run.freqs_rad_s, run.harmonics[method])},
                }
            )
        return rows

    def summary(self, report_path: Path | None = None) -> dict:
        """The JSON summary of ``mprc reproduce --json``; with ``report_path``, the figures' paths
        are those beside the report (where the command's staged files end up)."""
        c1 = self.case1.extra

        def figure(f) -> dict:
            return f.as_dict() | (
                {"path": str(Path(report_path).parent / Path(f.path).name)} if report_path else {}
            )

        return {
            "table3": self.table(3),
            "table4": self.table(4),
            "table3_realistic": self.table(3, self.realistic["case2"]),
            "table4_realistic": self.table(4, self.realistic["case3"]),
            "table4_realistic_floor": {str(rpm): check for rpm, check in self.floor.items()},
            "figures": {name: figure(f) for name, f in self.spectra.items()},
            "case1": {
                label: {
                    "frequency_rad_s": self.case1.freqs_rad_s,
                    "id_A": c1[label]["id_A"],
                    "iq_A": c1[label]["iq_A"],
                    "iq_error_A": c1[label]["iq_error_A"],
                }
                for label in ("PI", "MPRC+PI")
            },
            "case4": {
                "pi_max_error_rad_s": self.case4.extra["PI"]["max_error_rad_s"],
                "mprc_max_error_rad_s": self.case4.extra["MPRC+PI"]["max_error_rad_s"],
            },
            "calibration": {k: v.as_dict() for k, v in self.calibrations.items()},
            "design": self.design,
            "paper_gains": self.paper_gains,
            "pi_forms": self.pi_forms,
            "suppression_gap": self.suppression_gap,
            "quick": self.quick,
            "seconds": round(self.seconds, 2),
            "report": str(report_path) if report_path else None,
        }


def paper_gains(cfg: Config) -> dict:
    """The paper's own gains and schedules (the ``paper`` preset) over the envelope: the frozen
    eigenvalue scan, and the simulator at its worst point beside ``cfg`` there."""
    paper = preset("paper")
    scan = stability_scan(paper, paper_schedules(paper))
    worst = scan.worst
    scenario = Scenario(
        duration_s=3.0,
        speed_ref=Profile.constant(worst["omega_rad_s"]),
        rotor_speed=Profile.constant(worst["Omega_rad_s"]),
        speed_compensation_on_s=0.25,
        current_compensation_on_s=0.25,
    )

    def ripple(c: Config) -> float:
        r = run_scenario(c, scenario, choose_schedules(c))
        return float(np.ptp(r["omega_rad_s"][r.t_s >= 2.0]))

    return {
        "stable": scan.stable,
        "worst": worst,
        "simulated_pp_rad_s": ripple(paper),
        "config_stable": stability_scan(cfg, paper_schedules(cfg)).stable,
        "config_pp_rad_s": ripple(cfg),
    }


def _progress(step: int, total: int, text: str) -> None:
    print(f"[{step}/{total}] {text}", file=sys.stderr, flush=True)


def reproduce(
    out_dir: str | Path = "mprc-out/reproduce",
    config: Config | None = None,
    realistic_config: Config | None = None,
    quick: bool = False,
    progress=_progress,
    workers: int = 1,
) -> Reproduction:
    """Run the whole of section 4 and write its figures into ``out_dir``.

    ``config`` (default: the ``corrected`` preset, the paper's parameters with eps_Omega made
    safe for the 1 kHz loop) runs with ideal sensors and the disturbances calibrated to the
    paper's simulation section; ``realistic_config`` (default: ``realistic``) with the paper's
    sensors and the disturbances calibrated to its experiment, and reruns case 2 on it once per
    candidate imperfection (`mprc.studies.reproduction.suppression_gap`). ``workers``: with more than one
    (``mprc reproduce``'s default: all cores), the floor checks (`run_floor_check`, over half of
    the work) run in ``workers - 1`` worker processes (one per rotor speed at most) while this
    process runs the rest; a script that does this calls `reproduce` under
    ``if __name__ == "__main__":``, as any use of multiprocessing's workers needs. 1: all in this
    process. The results are the same either way.
    """
    workers = workers_count(workers)
    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cfg = config or preset("corrected")
    real = realistic_config or preset("realistic")
    total = 9
    progress(1, total, "calibrating the disturbances to the paper's PI results")
    cal = {
        "simulation": calibrate_disturbances(cfg, "simulation"),
        "experiment": calibrate_disturbances(real, "experiment"),
    }
    # this process works too: the floor checks take the other workers, one per rotor speed at most
    with background(min(workers - 1, len(ROTOR_RPMS)), ["mprc.studies.reproduction.cases"]) as submit:
        # the longest runs first, in the workers; the rest runs here meanwhile
        floor = {
            rpm: submit(run_floor_check, cal["experiment"].config(real, rpm), 0.01, rpm, None, quick)
            for rpm in ROTOR_RPMS
        }
        rep, result = _cases_and_analysis(cfg, real, cal, quick, progress, total)
        _figures(rep, result, out, progress, total)
        progress(
            9,
            total,
            "the noise under case 3's 60 omega fit: realistic case 3 rerun for "
            f"{FLOOR_DURATIONS[quick][0]:g} s" + (" (in the workers)" if workers > 1 else ""),
        )
        rep.floor = {rpm: f.result() for rpm, f in floor.items()}
    rep.seconds = time.perf_counter() - start
    return rep


def _cases_and_analysis(
    cfg: Config, real: Config, cal: dict[str, DisturbanceCalibration], quick: bool, progress, total: int
):
    """Cases 1-4, the realistic cases 2 and 3, the design analysis and the PI forms (`reproduce`'s
    steps 2-7; the floor checks are `reproduce`'s own): the `Reproduction` and the design's result."""
    from mprc.analysis.design import design

    sim = cal["simulation"]
    progress(2, total, "case 1: current MPRC, rotor at rest")
    case1 = run_case1(sim.config(cfg, 0), quick=quick)
    progress(3, total, "case 2: 1 rad/s at 6000 and 10000 rpm")
    case2 = {rpm: run_steady_case("case2", sim.config(cfg, rpm), 1.0, rpm, quick=quick) for rpm in ROTOR_RPMS}
    progress(4, total, "case 3: 0.01 rad/s at 6000 and 10000 rpm")
    case3 = {
        rpm: run_steady_case("case3", sim.config(cfg, rpm), 0.01, rpm, quick=quick) for rpm in ROTOR_RPMS
    }
    progress(5, total, "case 4: 3 Hz, 1 rad/s reference at 10000 rpm")
    case4 = run_case4(sim.config(cfg, 10000), quick=quick)
    progress(6, total, "cases 2 and 3 with realistic sensors, case 2 with each candidate imperfection")
    exp = cal["experiment"]
    realistic = {
        case: {
            rpm: run_steady_case(case, exp.config(real, rpm), speed, rpm, quick=quick) for rpm in ROTOR_RPMS
        }
        for case, speed in (("case2", 1.0), ("case3", 0.01))
    }
    gap = suppression_gap(real, exp, quick)
    progress(7, total, "design and stability analysis (Figure 8, schedules, stability map, PI forms)")
    result = design(cfg, scan_grid=default_grid(5, 15) if quick else None)
    rep = Reproduction(
        cfg,
        real,
        quick,
        cal,
        case1,
        case2,
        case3,
        case4,
        realistic,
        result.summary(),
        paper_gains(cfg),
        {},
        suppression_gap=gap,
    )
    # the paper's gains under each PI discretization (the paper does not name its own)
    rep.pi_forms = pi_form_table(preset("paper"), scan_grid=default_grid(5, 15) if quick else None)
    return rep, result


def _figures(rep: Reproduction, result, out: Path, progress, total: int) -> None:
    """The design's figures (Figure 8, schedules, stability map, root loci: ``result``'s) and Figures 9-12."""
    case1, case2, case3, case4, realistic = rep.case1, rep.case2, rep.case3, rep.case4, rep.realistic
    rep.figures.update(result.figures(out))
    progress(8, total, "figures 9-12")
    rep.spectra["fig9_case1"] = figures.fig9_case1(case1, out / "fig9_case1.png")
    rep.spectra["fig10_case2"] = figures.fig_speed_cases(
        [case2[6000], case2[10000]],
        out / "fig10_case2.png",
        "Case 2: 1 rad/s, PI against MPRC+PI (Table 3)",
        10.0,
    )
    rep.spectra["fig11_case3"] = figures.fig_speed_cases(
        [case3[6000], case3[10000]],
        out / "fig11_case3.png",
        "Case 3: 0.01 rad/s, PI against MPRC+PI (Table 4)",
        5.0,
        zoom_rad_s=15.0,
    )
    rep.figures.update({name: f.path for name, f in rep.spectra.items()})
    rep.figures["fig12_case4"] = figures.fig12_case4(case4, out / "fig12_case4.png")
    rep.figures["realistic"] = figures.fig_realistic(
        case2[10000], realistic["case2"][10000], out / "realistic_case2.png"
    )
