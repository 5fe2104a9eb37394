"""``mprc sweep``: many runs over varied configuration and scenario fields, on all local cores or a Dask cluster."""

from __future__ import annotations

import json
import sys

from mprc.errors import InputError
from mprc.interrupts import deferred_interrupt


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="sweeps and Monte Carlo: many runs over varied fields, the verdict and suppression of each",
        description="Run the plan of SPEC.toml ([base], [scenario], [vary], [plan], [metrics]: README, "
        "'Sweeps and Monte Carlo') on all local cores or a Dask cluster. Each finished chunk of runs "
        "is written at once to --out/chunks/ (Parquet); at the end results.parquet, summary.json, "
        "the figures and report.html appear together. Ctrl-C lets the running chunks finish and "
        "stops (exit code 130); --resume runs what is missing. Exit code 0 when every run settled, "
        "1 otherwise, 2 bad input.",
    )
    p.add_argument("spec", nargs="?", metavar="SPEC.toml", help="the sweep's specification")
    p.add_argument(
        "--study",
        metavar="NAME",
        help="a built-in study instead of SPEC.toml: robustness (the "
        "default design against +-10 %% J, +-5 %% K_T, +-20 %% L and R_s, +-50 %% disturbances, a tick "
        "of speed delay, 6000-10000 rpm; 1000 Sobol points)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="processes (default: all cores; 1: in this process)",
    )
    p.add_argument(
        "--dask",
        metavar="local|tcp://HOST:PORT",
        help="run on a Dask cluster: local starts a "
        "LocalCluster of --workers processes (pip install 'mprc[dask]')",
    )
    p.add_argument(
        "--out", default="mprc-out/sweep", metavar="DIR", help="results folder (default mprc-out/sweep)"
    )
    p.add_argument(
        "--resume", action="store_true", help="continue the sweep in --out: run only what is missing"
    )
    p.add_argument(
        "--force", action="store_true", help="start again in an --out that holds a sweep's results"
    )
    p.add_argument("--yes", action="store_true", help="run a plan of more than plan.max_runs runs")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.studies.sweeps import load_spec, study, sweep

    if (args.spec is None) == (args.study is None):
        raise InputError("expected SPEC.toml or --study NAME (one of them)")
    spec = study(args.study) if args.study else load_spec(args.spec)
    with deferred_interrupt() as interrupted:
        result = sweep(
            spec,
            workers=args.workers,
            dask=args.dask,
            out=args.out,
            resume=args.resume,
            force=args.force,
            yes=args.yes,
        )
    s = result.summary
    if args.json:
        print(json.dumps(s, indent=1, default=str))
    else:
        _print_summary(result)
    if interrupted:
        rest = (
            "(--resume runs the rest)" if s["ran"] < s["points"] else "(all of them: the sweep is complete)"
        )
        print(
            f"mprc sweep: interrupted after {s['ran']} of {s['points']} points; they are in {args.out} {rest}",
            file=sys.stderr,
        )
        return 130
    if not s["completed"]:
        print(
            f"mprc sweep: {s['points'] - s['ran']} points in {len(s['lost_chunks'])} chunks were lost with their "
            f"workers ({s['lost_chunks'][0] if s['lost_chunks'] else 'unknown'}); --resume runs them",
            file=sys.stderr,
        )
        return 1
    if s["fraction_settled"] < 1.0:
        failed = f" ({s['failed']} failed)" if s["failed"] else ""
        print(
            f"mprc sweep: {100 * (1 - s['fraction_settled']):.1f} % of the points did not settle"
            f"{failed}"
            f" (the worst points above)",
            file=sys.stderr,
        )
        return 1
    return 0


def _print_summary(result) -> None:
    from mprc.studies.sweeps.metrics import harmonic_label

    s, spec = result.summary, result.spec
    failed = f", {s['failed']} failed" if s["failed"] else ""
    print(
        f"{spec.sampling_method} plan, {s['ran']} of {s['points']} points: {100 * s['fraction_settled']:.1f} % settled"
        f" ({', '.join(f'{k} {v}' for k, v in s['verdicts'].items())}){failed}"
    )
    for name, q in s["suppression_dB"].items():
        print(
            f"  suppression at {harmonic_label(name)}: 5th percentile {q['p5']:.1f} dB, median {q['median']:.1f} dB, "
            f"worst {q['worst']:.1f} dB"
        )
    if spec.goal_dB is not None:
        met = s["fraction_settled"] == 1.0 and all(
            q["p5"] >= spec.goal_dB for q in s["suppression_dB"].values()
        )
        print(
            f"  goal (every run settled, at least {spec.goal_dB:g} dB at the 5th percentile): "
            f"{'met' if met else 'NOT met'}"
        )
    for p in s["worst_points"][:3]:
        what = p["verdict"] if p["status"] == "ok" else f"failed ({p['error']})"
        print(f"  worst: point {p['point']}, {what}: {p['command']}")
    if result.files:
        print(f"wrote {', '.join(str(p) for p in result.files.values())}")
