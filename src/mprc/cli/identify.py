"""``mprc identify``: the plant's frequency responses and parameters from a log of an excitation run."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mprc.cli._common import add_config_args, config_from_args, config_given
from mprc.config import Config, ConfigError
from mprc.errors import InputError
from mprc.outputs import Staging

#: --excitation-hold's choices
EXCITATION_HOLDS = ("current-tick", "log-sample")

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``identify`` parser to the CLI's subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.
    """
    parser = subparsers.add_parser(
        "identify",
        help="measure the plant's frequency responses and fit its parameters from an excitation log",
        description="From a log of a run with an excitation added to the current reference (any "
        "format mprc analyze reads; mprc simulate --excite KIND:at=current_ref,... records one, its "
        "definition in the .parquet and .npz metadata), estimate the speed loop's G' (current added to "
        "iq_ref -> measured speed, the speed loop closed) and the closed current loop iq/iq_ref, each "
        "with its coherence and 95 % interval, at the resonators' frequencies and over the band. Only "
        "the excitation's window is used (the metadata's, else where the excitation is not zero); a "
        "log faster than the speed loop is reduced to the speed instants (the excitation and the "
        "currents averaged over each period: record every tick, --record-every 1, for J and the "
        "current loop); the ripple periodic in the gimbal and rotor angles is tracked and taken out "
        "first. Fit J, the loop delay and the current loop's bandwidth with their uncertainty. B and "
        "the Coulomb friction are not identified from a dynamic excitation (B / J lies far below its "
        "band): they are fitted by the static balance K_T mean(iq) = B omega + T_c over the log's "
        "speed plateaus when it has two or more (mprc simulate --speed steps:...), else kept at the "
        "configuration's values and marked so. The speed's ripple at the configured orders and the "
        "rotor's orders 1 and 2 is converted into the disturbance torque (T_d = -omega K_T Gi / G') "
        "and the [[cogging]] rows are written with it. Writes identified.toml (each identified value "
        "with its 1 sigma in a comment), frf.csv, identify.json, identify.md and identify.png into "
        "--out.",
    )
    parser.add_argument("log", type=Path, metavar="LOG", help="the excitation run's log")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument(
        "--excitation-column",
        default="excitation",
        metavar="NAME",
        help="the excitation added to iq_ref [A] (default excitation, as mprc simulate --excite records it; "
        "its definition, window and band are read from the log's metadata where it has them)",
    )
    parser.add_argument(
        "--excitation-hold",
        choices=EXCITATION_HOLDS,
        default="current-tick",
        help="how the excitation was held between the log's samples: current-tick (default: generated every "
        "current tick, as mprc simulate --excite at=current_ref does; in a log sampled slower each sample is "
        "replaced by the excitation's mean over its ticks) or log-sample (held from each sample to the next)",
    )
    parser.add_argument(
        "--speed-column", default="omega_meas_rad_s", metavar="NAME", help="measured speed [rad/s]"
    )
    parser.add_argument("--current-column", default="i_q_A", metavar="NAME", help="measured q current [A]")
    parser.add_argument(
        "--current-ref-column", default="i_q_ref_A", metavar="NAME", help="q current reference in use [A]"
    )
    parser.add_argument(
        "--angle-column", default="theta_rad", metavar="NAME", help="mechanical angle [rad], for the ripple"
    )
    parser.add_argument(
        "--rotor-angle-column",
        default="rotor_angle_rad",
        metavar="NAME",
        help="the high-speed rotor's angle [rad], for its ripple (default rotor_angle_rad)",
    )
    parser.add_argument(
        "--min-coherence",
        type=float,
        default=0.9,
        metavar="G2",
        help="the least coherence allowed at a resonator frequency (default 0.9)",
    )
    parser.add_argument(
        "--max-saturated",
        type=float,
        default=0.01,
        metavar="SHARE",
        help="the largest share of the run with iq_ref at its limit allowed (default 0.01)",
    )
    parser.add_argument(
        "--phase-margin-deg",
        type=float,
        default=10.0,
        metavar="DEG",
        help="the phase interval at a resonator frequency above which the result is written with "
        "a warning and exit code 1 (default 10)",
    )
    parser.add_argument(
        "--segment-s", type=float, default=2.0, metavar="S", help="Welch segment length [s] (default 2)"
    )
    add_config_args(parser, default="the run's, from the log's metadata, else the default preset")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Identify and write the outputs; 0, or 1 when an interval is wider than the margin."""
    from mprc.analysis.excitation_log import excitation_of  # (the analysis only when the command runs)
    from mprc.analysis.identify import IDENTIFY_FILES, identify, write_outputs
    from mprc.logs import log_channels, read_log

    for name, value, lo, hi in (
        ("--min-coherence", args.min_coherence, 0.0, 1.0),
        ("--max-saturated", args.max_saturated, 0.0, 1.0),
        ("--phase-margin-deg", args.phase_margin_deg, 0.0, 180.0),
        ("--segment-s", args.segment_s, 0.0, math.inf),
    ):
        if not (math.isfinite(value) or value == math.inf) or not lo < value <= hi:
            raise InputError(f"{name} = {value!r} is invalid: expected a number in ({lo:g}, {hi:g}]")
    present = log_channels(args.log)
    columns = [args.excitation_column, args.speed_column, args.current_column, args.current_ref_column]
    missing = [c for c in columns if c not in present]
    if missing:
        raise InputError(
            f"{args.log} has no {' and no '.join(repr(m) for m in missing)} channel "
            f"(the {'excitation' if missing[0] == args.excitation_column else 'response'}): "
            f"channels present: {', '.join(present)}"
        )
    angle = args.angle_column if args.angle_column in present else None
    rotor_angle = args.rotor_angle_column if args.rotor_angle_column in present else None
    extra = [c for c in (angle, rotor_angle) if c]
    log = read_log(args.log, columns + extra + _optional(present))
    cfg = _config(args, log.metadata)
    excitation = excitation_of(log.metadata)
    result = identify(
        log,
        cfg,
        excitation=args.excitation_column,
        speed=args.speed_column,
        current=args.current_column,
        current_ref=args.current_ref_column,
        angle=angle,
        rotor_angle=rotor_angle,
        excitation_def=excitation,
        excitation_every_tick=args.excitation_hold == "current-tick",
        min_coherence=args.min_coherence,
        max_saturated=args.max_saturated,
        segment_s=args.segment_s,
    )
    with Staging(args.out, IDENTIFY_FILES) as staging:
        write_outputs(result, cfg, staging.path)
        staging.commit()
    wide = result.wide_intervals(math.radians(args.phase_margin_deg))
    for label in result.notes:
        print(label)
    print(f"wrote {', '.join(IDENTIFY_FILES)} to {args.out}")
    if wide:
        print(
            f"mprc identify: warning: the phase interval exceeds {args.phase_margin_deg:g} deg at "
            + ", ".join(f"{w:g} rad/s (+-{math.degrees(c):.2f} deg)" for w, c in wide)
        )
        return 1
    return 0


def _optional(present: list[str]) -> list[str]:
    """The channels used when the log has them: the speed reference and the rotor's speed (the
    operating point), the q voltage (saturation)."""
    return [c for c in ("omega_ref_rad_s", "rotor_speed_rad_s", "u_q_V", "u_d_V") if c in present]


def _config(args: argparse.Namespace, metadata) -> Config:
    """The run's configuration from the metadata unless one is given, else the default."""
    if config_given(args) or not metadata or "config" not in metadata:
        return config_from_args(args)
    try:
        return Config(metadata["config"])
    except ConfigError as exc:
        raise InputError(f"{args.log}'s metadata holds a configuration that is refused ({exc})") from None
