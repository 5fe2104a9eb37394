"""``mprc analyze``: the ripple of a log's signal at given frequencies or by order of an angle, its
spectra and their peaks' likely causes, and the suppression between two logs."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from mprc.analysis.order_tracking import ANGLE_KINDS
from mprc.cli._common import add_config_args
from mprc.cli.analyze_input import (
    configured_frequencies,
    numbers,
    rate_of,
    read_input,
    units_of,
    warnings_of,
    window_of,
)
from mprc.errors import InputError
from mprc.harmonics import fit_harmonics
from mprc.logs import FORMATS

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` parser to the CLI's subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.
    """
    parser = subparsers.add_parser(
        "analyze",
        help="ripple of a rig's or a run's log: at given frequencies, by order of an angle, its peaks' "
        "causes, before against after",
        description="Fit a constant plus one sinusoid A sin(w t + phase) per given frequency, "
        "jointly by least squares, to one channel of a log (CSV, moteus tview CSV or JSON lines, "
        "ODrive oscilloscope dump, MF4, or mprc's .npz and .parquet time series). The fit is "
        "joint: an amplitude depends on the other frequencies fitted with it; by default they are "
        "those of mprc simulate's summary, so that both give the same amplitudes. "
        "With --angle-column or --speed-column the ripple is tracked by order of that angle instead, "
        "A sin(order angle + phase), right while the speed varies, and the order spectrum is drawn "
        "(resampled uniformly in the angle). --against AFTER gives the suppression per order or "
        "frequency, 20 log10(A_after / A_before) [dB]; --config labels each significant peak of the "
        "spectra with its likely cause (cogging, flux, sensor, rotor, a load row) or as unexplained. "
        "Times, and the phases at fixed frequencies, are counted from the log's first sample. "
        "Output: the table on stdout; --json prints JSON; --out DIR writes analysis.json, "
        "analysis.md and analysis.png. Exit code 2 on bad input (a missing channel, an angle that "
        "reverses, a log shorter than one period of the lowest order, a file of none of the formats, "
        "non-finite samples, an unknown unit), nothing written.",
    )
    parser.add_argument(
        "file",
        type=Path,
        metavar="FILE",
        help=f"the log ({', '.join(FORMATS)}; told from the file, or give --format)",
    )
    parser.add_argument(
        "--column",
        metavar="NAME",
        help="channel to analyze (needed only when the file has more than one besides the angle)",
    )
    parser.add_argument(
        "--time-column",
        metavar="NAME",
        help="column of sample times [s], any spacing, epoch or relative (or give --rate; default the "
        "format's own: t_s in mprc's time series, a first column named time, t, t_s, timestamp or time_s)",
    )
    parser.add_argument(
        "--rate",
        metavar="HZ",
        help="sample rate [Hz] of equally spaced rows, the first at t = 0 (or give --time-column)",
    )
    parser.add_argument("--format", choices=FORMATS, help="the log's format (default: told from the file)")
    parser.add_argument(
        "--unit",
        action="append",
        metavar="NAME=UNIT",
        help="a channel's unit where the file gives none (repeatable): rpm, rev/s, deg/s, deg, rev, mA, "
        "mNm, ... (converted to SI)",
    )
    parser.add_argument(
        "--drop-nonfinite",
        action="store_true",
        help="drop the samples where a channel is not finite (default: refuse them)",
    )
    parser.add_argument(
        "--harmonics",
        metavar="F1,F2,...",
        help="angular frequencies to fit [rad/s], comma-separated (default, for mprc's own time "
        "series at constant speeds: the configured orders at the speeds of its "
        "omega_ref_rad_s and rotor_speed_rad_s columns, as mprc simulate's summary fits, "
        "those longer in period than the window left out with a note; the configuration "
        "is the run's, which .npz and .parquet files carry, unless --preset, --config or "
        "--set is given; a CSV file carries none: give the run's)",
    )
    parser.add_argument(
        "--angle-column",
        metavar="NAME",
        help="track the ripple by order of this angle column [rad, or its --unit] (wrapped angles "
        "are unwrapped; it must turn one way: a step back of more than 0.05 rad of the highest "
        "order's angle is refused, naming where)",
    )
    parser.add_argument(
        "--speed-column",
        metavar="NAME",
        help="track by order of the angle integrated from this speed column [rad/s, or its --unit]",
    )
    parser.add_argument(
        "--angle",
        choices=ANGLE_KINDS,
        default="mechanical",
        help="what the angle is the angle of (default mechanical): the gimbal's, its electrical angle "
        "(pole pairs times it), or an external one's such as the high-speed rotor",
    )
    parser.add_argument(
        "--orders",
        metavar="K1,K2,...",
        help="orders of the angle to track (default: the configuration's: 6p, 12p, the cogging's "
        "multiples of Nco and the disturbance rows', of the mechanical angle; divided by p for the "
        "electrical one; 1 and the rotor rows' for an external one)",
    )
    parser.add_argument(
        "--against", type=Path, metavar="AFTER", help="a second log: the suppression of FILE's ripple in it"
    )
    parser.add_argument(
        "--window",
        metavar="T0,T1",
        help="analyze only samples with T0 <= t <= T1 [s] "
        "(default: the second half of the record, the steady state)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help='print JSON: for the plain fixed-frequency fit a list of {"frequency_rad_s", '
        '"amplitude[_UNIT]", "phase_rad"}, as the simulation summary (UNIT from the column name, e.g. '
        "omega_rad_s -> amplitude_rad_s); with --angle-column, --speed-column, --against, --config or "
        '--out an object: "log" (its "file", "column", "unit", "window_s", "angle" {"column", "kind", '
        '"from"} or null, "speeds_rad_s" {"gimbal", "rotor"}, "components" [{"order", "amplitude_UNIT", '
        '"phase_rad", "mean_frequency_rad_s"} or the fixed-frequency list], "peaks" and "order_peaks" '
        '[{"frequency_rad_s" or "order", "amplitude_UNIT", "prominence_dB", "cause" {"kind", "label", '
        '"row", "configured"} or null}]), "against" (the same for AFTER, or null), "suppression" '
        '[{"order" or "frequency_rad_s", "amplitude_before_UNIT", "amplitude_after_UNIT", '
        '"suppression_dB"}], "unexplained" (the peaks no configured row explains) and "notes" '
        "(the readers' notes); analysis.json holds the same object",
    )
    parser.add_argument(
        "--out", metavar="DIR", help="write analysis.json, analysis.md and analysis.png to DIR"
    )
    add_config_args(
        parser, default="the run's, from the metadata of an .npz or .parquet file, else the default preset"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Analyze the log and print a table, or JSON with ``--json``; with ``--out``, write the files.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``analyze`` arguments.

    Returns
    -------
    int
        Exit code 0.

    Raises
    ------
    InputError
        For an unreadable file, a missing channel, a bad option value, an angle that reverses, a log
        too short for its orders, or any input the fits reject; before anything is written.
    """
    if args.time_column is not None and args.rate is not None:
        raise InputError("give one of --time-column NAME and --rate HZ, not both")
    if args.angle_column and args.speed_column:
        raise InputError("give one of --angle-column NAME and --speed-column NAME, not both")
    tracked = bool(args.angle_column or args.speed_column)
    if args.orders is not None and not tracked:
        raise InputError("--orders needs the angle they are orders of: give --angle-column or --speed-column")
    args.rate_hz, args.units = rate_of(args.rate), units_of(args.unit)
    freqs_rad_s = numbers("--harmonics", args.harmonics) if args.harmonics is not None else None
    orders = numbers("--orders", args.orders) if args.orders is not None else None
    if orders is not None and not all(math.isfinite(k) and k > 0 for k in orders):
        raise InputError(f"--orders {args.orders!r} is invalid: expected positive orders")
    plain = not (tracked or args.against or args.out or args.config)
    if plain:
        return _plain(args, freqs_rad_s)
    from mprc.cli.analyze_logs import analyze_logs

    return analyze_logs(args, freqs_rad_s, orders)


def _plain(args: argparse.Namespace, freqs_rad_s: list[float] | None) -> int:
    """The fixed-frequency fit of one channel: a table, or with --json a list of harmonics."""
    given = read_input(args, args.file, speeds_wanted=freqs_rad_s is None)
    t_s, x = given.log.t_s, given.log.channels[given.column]
    window = window_of(args, t_s)
    chosen, note = "", ""
    if freqs_rad_s is None:
        freqs_rad_s, chosen, note = configured_frequencies(args, given, window)
    fit = fit_harmonics(t_s, x, freqs_rad_s, window=window)
    for line in warnings_of(given.log):  # after every refusal
        print(f"note: {args.file}: {line}", file=sys.stderr)
    if note:
        print(note, file=sys.stderr)
    if args.json:
        print(json.dumps([h.as_dict(given.log.units[given.column]) for h in fit], indent=2))
        return 0
    print(
        f"column {given.column!r}, window {window[0]:g} s to {window[1]:g} s, fitted together at "
        f"{len(fit)} frequenc{'y' if len(fit) == 1 else 'ies'}{chosen}"
    )
    print(f"{'frequency_rad_s':>16} {'amplitude':>14} {'phase_deg':>10}")
    for h in fit:
        print(f"{h.frequency_rad_s:>16.6g} {h.amplitude:>14.6g} {math.degrees(h.phase_rad):>10.2f}")
    return 0
