"""``mprc analyze``: amplitude and phase of given harmonics in one column of a CSV file."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from mprc.cli._common import add_config_args, config_from_args, config_given, config_origin
from mprc.config import Config, ConfigError
from mprc.errors import InputError
from mprc.harmonics import fit_harmonics, left_out_note, summary_harmonics
from mprc.logs import column_names, read_columns, read_metadata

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
        help="fit harmonics to a column of a CSV file (or an .npz or .parquet time series)",
        description="Fit a constant plus one sinusoid A sin(w t + phase) per given frequency, "
        "jointly by least squares, to one column of a CSV file with a header row. The fit is "
        "joint: an amplitude depends on the other frequencies fitted with it; by default they are "
        "those of mprc simulate's summary, so that both give the same amplitudes.",
    )
    parser.add_argument(
        "file",
        type=Path,
        metavar="FILE",
        help="CSV file with a header row, or the .npz or .parquet time series of `mprc simulate --format`",
    )
    parser.add_argument("--column", required=True, metavar="NAME", help="column to analyze")
    parser.add_argument(
        "--time-column",
        metavar="NAME",
        help="column of sample times [s], any spacing (or give --rate; default t_s when the "
        "file has it, as mprc's own time series do)",
    )
    parser.add_argument(
        "--rate",
        metavar="HZ",
        help="sample rate [Hz] of equally spaced rows, the first at t = 0 (or give --time-column)",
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
        "--window",
        metavar="T0,T1",
        help="fit only samples with T0 <= t <= T1 [s] "
        "(default: the second half of the record, the steady state)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help='print a JSON list of {"frequency_rad_s", "amplitude[_UNIT]", "phase_rad"}, as the '
        "simulation summary (UNIT from the column name, e.g. omega_rad_s -> amplitude_rad_s)",
    )
    add_config_args(
        parser, default="the run's, from the metadata of an .npz or .parquet file, else the default preset"
    )
    parser.set_defaults(func=run)


#: units that a column name may end in (mprc's own time series name every column so)
UNITS = ("rad_s", "rad", "A", "V", "Nm", "s")


def unit_of(column: str) -> str:
    """The unit suffix of a column name (``omega_rad_s`` -> ``rad_s``), or "" when it has none."""
    return next((u for u in UNITS if column.endswith("_" + u)), "")


def run(args: argparse.Namespace) -> int:
    """Fit the harmonics and print a table, or JSON with ``--json``.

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
        For an unreadable file, unknown column, non-numeric cell, bad option value, or any
        input ``fit_harmonics`` rejects.
    """
    if args.time_column is not None and args.rate is not None:
        raise InputError("give one of --time-column NAME and --rate HZ, not both")
    if args.time_column is None and args.rate is None:
        if "t_s" not in column_names(args.file):
            raise InputError(f"{args.file} has no t_s column: give --time-column NAME or --rate HZ")
        args.time_column = "t_s"  # mprc's own time series
    freqs_rad_s = _numbers("--harmonics", args.harmonics) if args.harmonics is not None else None
    speeds = [] if freqs_rad_s is not None else list(SPEED_COLUMNS)
    if speeds and not set(speeds) <= set(column_names(args.file)):
        raise InputError(
            f"{args.file} has no {' and '.join(SPEED_COLUMNS)} columns to take the configured "
            f"orders' frequencies from: give --harmonics F1,F2,..."
        )
    names = list(dict.fromkeys([args.column] + ([args.time_column] if args.time_column else []) + speeds))
    columns = read_columns(args.file, names)
    x = columns[args.column]
    if args.time_column:
        t_s = columns[args.time_column]
    else:
        (rate_hz,) = _numbers("--rate", args.rate, count=1)
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise InputError(f"--rate must be a positive number of Hz, got {args.rate!r}")
        t_s = np.arange(x.size) / rate_hz
    if args.window:
        window = tuple(_numbers("--window", args.window, count=2))
    else:
        window = (0.5 * (t_s.min() + t_s.max()), t_s.max())
    chosen, note = "", ""
    if freqs_rad_s is None:
        freqs_rad_s, chosen, note = _configured_orders(args, t_s, columns, window)

    fit = fit_harmonics(t_s, x, freqs_rad_s, window=window)
    if note:  # after every refusal
        print(note, file=sys.stderr)
    if args.json:
        print(json.dumps([h.as_dict(unit_of(args.column)) for h in fit], indent=2))
        return 0
    print(
        f"column {args.column!r}, window {window[0]:g} s to {window[1]:g} s, fitted together at "
        f"{len(fit)} frequenc{'y' if len(fit) == 1 else 'ies'}{chosen}"
    )
    print(f"{'frequency_rad_s':>16} {'amplitude':>14} {'phase_deg':>10}")
    for h in fit:
        print(f"{h.frequency_rad_s:>16.6g} {h.amplitude:>14.6g} {math.degrees(h.phase_rad):>10.2f}")
    return 0


#: the columns of mprc's time series that give the run's speeds [rad/s]: gimbal reference, rotor
SPEED_COLUMNS = ("omega_ref_rad_s", "rotor_speed_rad_s")


def _configured_orders(
    args: argparse.Namespace, t_s: np.ndarray, columns: dict, window
) -> tuple[list[float], str, str]:
    """The frequencies `mprc simulate`'s summary fits (`summary_harmonics`) at the speeds of the
    ``SPEED_COLUMNS`` over ``window`` (those whose period fits in the span of its samples), on
    `_run_config`'s configuration; the words that say so; and the note on those left out
    (`left_out_note`, "" for none). InputError where the speeds vary there."""
    inside = (t_s >= window[0]) & (t_s <= window[1])
    if not inside.any():
        raise InputError(f"--window {window[0]:g},{window[1]:g} holds no sample of {args.file}")
    speeds = []
    for name in SPEED_COLUMNS:
        values = columns[name][inside]
        if np.ptp(values) > 1e-9 * max(1.0, float(np.max(np.abs(values)))):
            raise InputError(
                f"{name} varies from {values.min():g} to {values.max():g} rad/s over the window: "
                f"the orders' frequencies move, give --harmonics F1,F2,..."
            )
        speeds.append(float(values[0]))
    cfg, origin = _run_config(args)
    span_s = float(np.ptp(t_s[inside]))  # what `fit_harmonics` resolves
    freqs, left_out = summary_harmonics(cfg, *speeds, span_s)
    if not freqs:
        raise InputError(
            f"no configured order has a period within the {span_s:g} s window "
            f"at omega_ref {speeds[0]:g} rad/s, Omega {speeds[1]:g} rad/s: give --harmonics F1,F2,..."
        )
    return (
        freqs,
        f" (the configured orders of {origin}, at omega_ref {speeds[0]:g} rad/s, Omega {speeds[1]:g} rad/s)",
        left_out_note(left_out, span_s, "the fit", "window"),
    )


def _run_config(args: argparse.Namespace) -> tuple[Config, str]:
    """The configuration whose orders are fitted, and its name: the run's, from the metadata of
    an .npz or .parquet time series (`read_metadata`), unless --preset, --config or --set is
    given or the file carries none (a CSV file), then `config_from_args`'."""
    metadata = None if config_given(args) else read_metadata(args.file)
    if metadata is None or "config" not in metadata:
        return config_from_args(args), config_origin(args)
    try:
        return Config(metadata["config"]), "the run's configuration in the file's metadata"
    except ConfigError as exc:
        raise InputError(
            f"{args.file}'s metadata holds a configuration that is refused ({exc}): give the "
            f"run's with --config FILE"
        ) from None


def _numbers(option: str, text: str, count: int | None = None) -> list[float]:
    """Parse a comma-separated list of numbers given to ``option``."""
    try:
        values = [float(item) for item in text.split(",")]
    except ValueError:
        raise InputError(f"{option} {text!r} is not a comma-separated list of numbers") from None
    if count is not None and len(values) != count:
        raise InputError(f"{option} {text!r} needs {count} comma-separated number(s), got {len(values)}")
    return values
