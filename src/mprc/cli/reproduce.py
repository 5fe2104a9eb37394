"""``mprc reproduce``: cases 1-4, Figures 8-12 and Tables 3-4 beside the paper's numbers, in one report."""

from __future__ import annotations

import json

from mprc.outputs import Staging


def register(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's section 4 and write the report (the main job)",
        description="Run the paper's four cases on the built-in configuration (the paper's parameters, "
        "eps_Omega made safe for the 1 kHz loop, disturbances calibrated to the paper's PI "
        "results), the design analysis, and write report.html, summary.md and the figures.",
    )
    p.add_argument(
        "--out",
        default="mprc-out/reproduce",
        metavar="DIR",
        help="output folder (default mprc-out/reproduce)",
    )
    p.add_argument(
        "--quick", action="store_true", help="shorter runs (a smoke test; the tables are less settled)"
    )
    p.add_argument("--json", action="store_true", help="print the JSON summary to stdout")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="processes: the two longest checks run in worker processes meanwhile (default: all "
        "cores; 1: all in this process; the results are the same)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.studies.reproduction.report import write_report
    from mprc.studies.reproduction.reproduce import reproduce

    from mprc.workers import workers_count

    workers = workers_count(args.workers)  # before the folder
    with Staging(args.out) as stage:  # the folder is checked (and made) before the work
        rep = reproduce(stage.path, quick=args.quick, workers=workers)
        staged = write_report(rep, stage.path)
        paths = {key: stage.out_dir / p.name for key, p in staged.items()}
        summary = rep.summary(paths["html"].resolve())
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=1))
        stage.commit()
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        for row in summary["table3"]:
            amps = ", ".join(f"{w} rad/s: {a:.2e}" for w, a in row["harmonics"].items())
            print(f"case 2  {row['method']:8s} {row['rotor_rpm']:5d} rpm  {amps}")
        c4 = summary["case4"]
        print(
            f"case 4  max tracking error: PI {c4['pi_max_error_rad_s']:.4f}, "
            f"MPRC+PI {c4['mprc_max_error_rad_s']:.4f} rad/s (paper's experiment: 0.036, 0.007)"
        )
        print(
            f"report: {paths['html'].resolve()}  (and {paths['markdown']}, figures, summary.json) "
            f"in {rep.seconds:.1f} s"
        )
    return 0
