"""What `mprc analyze` reads: a log through `mprc.logs.read_log` with the command's input options, the
signal's column, the angle its orders refer to, the speeds its peaks are attributed at, and the
configured frequencies of its plain fixed-frequency fit."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from mprc.analysis.log_analysis import AngleTrack
from mprc.analysis.order_tracking import angle_from_speed, unwrapped_angle
from mprc.cli._common import config_from_args, config_given, config_origin
from mprc.config import Config, ConfigError
from mprc.errors import InputError
from mprc.harmonics import left_out_note, summary_harmonics
from mprc.logs import Log, log_channels, read_log

__all__ = [
    "SPEED_COLUMNS",
    "Input",
    "read_input",
    "numbers",
    "angle_track",
    "speeds",
    "configured_frequencies",
    "run_config",
    "window_of",
    "rate_of",
    "units_of",
    "warnings_of",
]

#: the columns of mprc's time series that give the run's speeds [rad/s]: gimbal reference, rotor
SPEED_COLUMNS = ("omega_ref_rad_s", "rotor_speed_rad_s")


@dataclass(frozen=True)
class Input:
    """A log read for `mprc analyze`: the `Log`, the signal's column, and the angle or speed column."""

    log: Log
    column: str
    angle_column: str | None


def read_input(args: argparse.Namespace, path, *, speeds_wanted: bool) -> Input:
    """Read ``path`` with ``args``' input options (--format, --rate, --time-column, --unit,
    --drop-nonfinite): the signal's column (--column, or the file's only channel besides the angle or
    speed column), the --angle-column or --speed-column, and the `SPEED_COLUMNS` where the file has
    them and ``speeds_wanted``. InputError (listing the channels present) where one is missing."""
    present = log_channels(path, args.format)
    angle_column = args.angle_column or args.speed_column
    column = args.column
    if column is None:
        signals = [name for name in present if name != angle_column]
        if len(signals) != 1:
            raise InputError(
                f"{path} has {len(signals)} channels ({', '.join(signals)}): give the one to analyze, --column NAME"
            )
        column = signals[0]
    wanted = [column] + ([angle_column] if angle_column else [])
    if speeds_wanted:
        wanted += [name for name in SPEED_COLUMNS if name in present]
    log = read_log(
        path,
        list(dict.fromkeys(wanted)),
        format=args.format,
        time_column=args.time_column,
        rate_hz=args.rate_hz,
        units=args.units,
        drop_nonfinite=args.drop_nonfinite,
    )  # (the readers show a progress bar on a large file when stderr is a terminal)
    return Input(log, column, angle_column)


def warnings_of(log: Log) -> list[str]:
    """The readers' notes worth a line on stderr: all but the description of the time base (which the
    JSON and Markdown outputs keep): gaps, unit conversions, channels resampled, samples dropped."""
    return [n for n in log.notes if not n.startswith("time base:")]


def numbers(option: str, text: str, count: int | None = None) -> list[float]:
    """Parse a comma-separated list of numbers given to ``option``."""
    try:
        values = [float(item) for item in text.split(",")]
    except ValueError:
        raise InputError(f"{option} {text!r} is not a comma-separated list of numbers") from None
    if count is not None and len(values) != count:
        raise InputError(f"{option} {text!r} needs {count} comma-separated number(s), got {len(values)}")
    return values


def angle_track(args: argparse.Namespace, given: Input) -> AngleTrack | None:
    """The angle of --angle-column (unwrapped) or integrated from --speed-column, of kind --angle; None
    without either. InputError for a column whose unit is not an angle's (or a speed's)."""
    name = given.angle_column
    if name is None:
        return None
    values, unit = given.log.channels[name], given.log.units[name]
    if args.speed_column:
        if unit not in ("rad_s", ""):
            raise InputError(f"--speed-column {name!r} is in {unit}: expected a speed (rad/s, rev/s, rpm)")
        return AngleTrack(name, args.angle, "speed column", angle_from_speed(given.log.t_s, values))
    if unit not in ("rad", ""):
        raise InputError(f"--angle-column {name!r} is in {unit}: expected an angle (rad, deg, rev)")
    return AngleTrack(name, args.angle, "angle column", unwrapped_angle(values))


def speeds(given: Input, angle: AngleTrack | None, window, cfg) -> tuple[float | None, float | None]:
    """The mean gimbal and rotor speeds [rad/s] over ``window``: from the `SPEED_COLUMNS` where the log
    has them, else the gimbal's from a mechanical or electrical angle (divided by the pole pairs) and
    the rotor's from an external angle; None where none tells."""
    t = given.log.t_s
    inside = (t >= window[0]) & (t <= window[1])
    found: list[float | None] = [None, None]
    if angle is not None and inside.sum() > 1:
        a, span = angle.angle_rad[inside], float(np.ptp(t[inside]))
        rate = abs(float(a[-1] - a[0])) / span
        if angle.kind == "external":
            found[1] = rate
        else:
            found[0] = rate / cfg["motor.pole_pairs"] if angle.kind == "electrical" else rate
    for i, name in enumerate(SPEED_COLUMNS):
        if name in given.log.channels and inside.any():
            found[i] = float(np.mean(np.abs(given.log.channels[name][inside])))
    return found[0], found[1]


def configured_frequencies(args: argparse.Namespace, given: Input, window) -> tuple[list[float], str, str]:
    """The frequencies `mprc simulate`'s summary fits (`summary_harmonics`) at the speeds of the
    ``SPEED_COLUMNS`` over ``window`` (those whose period fits in the span of its samples), on
    `run_config`'s configuration; the words that say so; and the note on those left out
    (`left_out_note`, "" for none). InputError where the columns are missing or the speeds vary."""
    t_s, columns, path = given.log.t_s, given.log.channels, given.log.path
    if not set(SPEED_COLUMNS) <= set(columns):
        raise InputError(
            f"{path} has no {' and '.join(SPEED_COLUMNS)} columns to take the configured "
            f"orders' frequencies from: give --harmonics F1,F2,..."
        )
    inside = (t_s >= window[0]) & (t_s <= window[1])
    if not inside.any():
        raise InputError(f"--window {window[0]:g},{window[1]:g} holds no sample of {path}")
    found = []
    for name in SPEED_COLUMNS:
        values = columns[name][inside]
        if np.ptp(values) > 1e-9 * max(1.0, float(np.max(np.abs(values)))):
            raise InputError(
                f"{name} varies from {values.min():g} to {values.max():g} rad/s over the window: "
                f"the orders' frequencies move, give --harmonics F1,F2,... (or track them by order: "
                f"--angle-column NAME)"
            )
        found.append(float(values[0]))
    cfg, origin = run_config(args, given.log)
    span_s = float(np.ptp(t_s[inside]))  # what `fit_harmonics` resolves
    freqs, left_out = summary_harmonics(cfg, *found, span_s)
    if not freqs:
        raise InputError(
            f"no configured order has a period within the {span_s:g} s window "
            f"at omega_ref {found[0]:g} rad/s, Omega {found[1]:g} rad/s: give --harmonics F1,F2,..."
        )
    return (
        freqs,
        f" (the configured orders of {origin}, at omega_ref {found[0]:g} rad/s, Omega {found[1]:g} rad/s)",
        left_out_note(left_out, span_s, "the fit", "window"),
    )


def run_config(args: argparse.Namespace, log: Log) -> tuple[Config, str]:
    """The configuration whose orders are analysed, and its name: the run's, from the metadata of
    an .npz or .parquet time series, unless --preset, --config or --set is given or the file carries
    none (a CSV file), then `config_from_args`'."""
    metadata = None if config_given(args) else log.metadata
    if metadata is None or "config" not in metadata:
        return config_from_args(args), config_origin(args)
    try:
        return Config(metadata["config"]), "the run's configuration in the file's metadata"
    except ConfigError as exc:
        raise InputError(
            f"{log.path}'s metadata holds a configuration that is refused ({exc}): give the "
            f"run's with --config FILE"
        ) from None


def window_of(args: argparse.Namespace, t_s: np.ndarray) -> tuple[float, float]:
    """--window, or the second half of the record."""
    if args.window:
        return tuple(numbers("--window", args.window, count=2))
    return (0.5 * (t_s.min() + t_s.max()), t_s.max())


def rate_of(text: str | None) -> float | None:
    """--rate as a positive number of Hz (None when not given)."""
    if text is None:
        return None
    (rate_hz,) = numbers("--rate", text, count=1)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"--rate must be a positive number of Hz, got {text!r}")
    return rate_hz


def units_of(items: list[str] | None) -> dict[str, str]:
    """--unit NAME=UNIT options as a dict."""
    out = {}
    for item in items or []:
        name, sep, unit = item.partition("=")
        if not sep or not name:
            raise InputError(f"--unit {item!r} is invalid: expected NAME=UNIT, e.g. speed=rpm")
        out[name] = unit
    return out
