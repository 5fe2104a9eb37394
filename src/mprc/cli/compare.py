"""``mprc compare``: PI, MPRC, repetitive control and the disturbance observer on the same plant, in one table."""

from __future__ import annotations

import json

from mprc.cli._common import add_config_args, config_from_args
from mprc.controllers.methods import help_text, names
from mprc.outputs import Staging


def register(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="run PI, MPRC, repetitive control and the disturbance observer on the same scenarios",
        description=f"Run each method ({', '.join(names('compare'))}) on case 2 at 6000 and 10000 rpm, case 4, a slow "
        "reversal, a rotor speed step and a plant mismatch, and write the tables (comparison.json, "
        "comparison.md, comparison.html with the figure comparison.png) to --out: a headline table, "
        "each method in each scenario over its own steady window (measured from its run) and the "
        "methods' details. Every number comes from the runs of this call. Exit code 2 on bad input "
        "(an unknown method, a repetitive controller that its stability condition finds unstable, "
        "--robustness out of its range), "
        "before any run.",
    )
    add_config_args(p)
    p.add_argument(
        "--methods",
        default=",".join(names("compare")),
        metavar="M1,M2,...",
        help=f"the methods (default all; pi always runs: the reference): {help_text('compare')}",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="shorter runs (a smoke test: 1.5 s instead of 4, the reversal 6 s instead of 20; a constant-speed "
        "run lasts twice as long where that is too short for a steady window, and is run again twice "
        "as long while it has none, up to 4 times)",
    )
    p.add_argument(
        "--robustness",
        type=int,
        default=None,
        metavar="N",
        help="Sobol points of the robustness study per method (default 64, 16 with --quick; 0: none)",
    )
    p.add_argument(
        "--no-cost",
        action="store_true",
        help="leave out the instructions per 20 kHz tick of each method's exported C controller, which "
        "are counted under callgrind (without valgrind or a C compiler the columns are n/a)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="processes: the robustness study and the instruction counts run in N worker processes "
        "meanwhile (default: all cores; 1: all in this process; the table is the same)",
    )
    p.add_argument(
        "--out", default="mprc-out/compare", metavar="DIR", help="output folder (default mprc-out/compare)"
    )
    p.add_argument("--json", action="store_true", help="print the JSON table to stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.studies.comparison.compare import check_methods, compare, write_comparison
    from mprc.workers import workers_count

    cfg = config_from_args(args)
    methods = check_methods([m.strip() for m in args.methods.split(",") if m.strip()])  # before the folder
    workers = workers_count(args.workers)
    names = ["comparison.json", "comparison.md", "comparison.png", "comparison.html"]
    with Staging(args.out, names) as stage:
        comp = compare(
            cfg,
            methods,
            quick=args.quick,
            robustness_points=args.robustness,
            cost=not args.no_cost,
            workers=workers,
        )
        staged = write_comparison(comp, stage.path)
        stage.commit()
    if args.json:
        print(json.dumps(comp.to_json(), indent=1))
    else:
        print(comp.to_markdown())
        print("wrote " + ", ".join(str(stage.out_dir / p.name) for p in staged.values()))
    return 0
