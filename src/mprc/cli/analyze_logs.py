"""`mprc analyze`'s modes beyond the plain fixed-frequency fit: order tracking (--angle-column,
--speed-column), before and after (--against), the peaks' causes (--config) and the output folder
(--out); every log is read and analysed before anything is written."""

from __future__ import annotations

import argparse
import json
import sys

from mprc.analysis.log_analysis import LogAnalysis, analyze_signal
from mprc.analysis.log_comparison import suppressions
from mprc.analysis.log_figure import write_log_figure
from mprc.analysis.log_report import report_json, report_markdown
from mprc.analysis.order_tracking import configured_orders
from mprc.cli.analyze_input import (
    angle_track,
    configured_frequencies,
    read_input,
    run_config,
    speeds,
    warnings_of,
    window_of,
)
from mprc.errors import InputError
from mprc.outputs import Staging

__all__ = ["OUTPUTS", "analyze_logs"]

#: the files of --out
OUTPUTS = ("analysis.json", "analysis.md", "analysis.png")


def analyze_logs(
    args: argparse.Namespace, freqs_rad_s: list[float] | None, orders: list[float] | None
) -> int:
    """Analyse FILE (and --against's log) and print the tables, or the JSON object with --json;
    with --out, write `OUTPUTS` (all or none). Returns exit code 0; InputError on bad input."""
    given = read_input(args, args.file, speeds_wanted=True)
    cfg, _ = run_config(args, given.log)
    window = window_of(args, given.log.t_s)
    angle = angle_track(args, given)
    note = ""
    if angle is not None:
        orders = orders or configured_orders(cfg, args.angle)
    elif freqs_rad_s is None:
        freqs_rad_s, _, note = configured_frequencies(args, given, window)
    attributed = cfg if args.config else None
    log = _analysis(args, given, window, angle, freqs_rad_s, orders, cfg, attributed)
    against, rows, notes = None, [], [f"{args.file}: {n}" for n in given.log.notes]
    if args.against is not None:
        after = read_input(args, args.against, speeds_wanted=True)
        if after.log.units[after.column] != given.log.units[given.column]:
            raise InputError(
                f"{args.against} column {after.column!r} is in {after.log.units[after.column] or 'no unit'}, "
                f"{args.file}'s {given.column!r} in {given.log.units[given.column] or 'no unit'}: "
                f"expected the same quantity"
            )
        against = _analysis(
            args, after, window_of(args, after.log.t_s), angle_track(args, after), log.positions()
            if angle is None else None, orders, cfg, attributed
        )  # fmt: skip
        rows = suppressions(
            log.positions(), [c.amplitude for c in log.components], [c.amplitude for c in against.components]
        )
        notes += [f"{args.against}: {n}" for n in after.log.notes]
    if note:
        notes.append(note)
    if args.out:
        with Staging(args.out, OUTPUTS) as stage:
            _write(stage.path, log, against, rows, notes)
            written = stage.commit()
    warnings = [f"{args.file}: {n}" for n in warnings_of(given.log)]
    warnings += [f"{args.against}: {n}" for n in warnings_of(after.log)] if args.against is not None else []
    for line in warnings + ([note] if note else []):
        print(line if line.startswith("note: ") else f"note: {line}", file=sys.stderr)
    if args.json:
        print(json.dumps(report_json(log, against, rows, notes), indent=1))
    else:
        print(report_markdown(log, against, rows, notes))
        if args.out:
            print("wrote " + ", ".join(str(p) for p in written))
    return 0


def _analysis(args, given, window, angle, freqs_rad_s, orders, cfg, attributed) -> LogAnalysis:
    """`analyze_signal` of one log read (`read_input`)."""
    return analyze_signal(
        given.log.t_s,
        given.log.channels[given.column],
        window,
        file=str(given.log.path),
        column=given.column,
        unit=given.log.units[given.column],
        freqs_rad_s=freqs_rad_s or (),
        angle=angle,
        orders=orders or (),
        cfg=attributed,
        speeds_rad_s=speeds(given, angle, window, cfg),
    )


def _write(folder, log: LogAnalysis, against: LogAnalysis | None, rows, notes: list[str]) -> None:
    """analysis.json, analysis.md and analysis.png into ``folder``."""
    (folder / "analysis.json").write_text(json.dumps(report_json(log, against, rows, notes), indent=1))
    (folder / "analysis.md").write_text(report_markdown(log, against, rows, notes))
    write_log_figure(folder / "analysis.png", log, against, rows)
