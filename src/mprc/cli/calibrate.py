"""``mprc calibrate``: the anticogging feedforward table from a calibration move, for ``--controller ff``."""

from __future__ import annotations

from pathlib import Path

from mprc.cli._common import add_config_args, check_new_file, config_from_args
from mprc.config.capacities import FF_BINS_MAX


def register(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit the anticogging feedforward table from a calibration move (for --controller ff)",
        description="Run the calibration move (simulated under PI, rotor at rest: --turns mechanical turns at "
        "+--speed, then at -speed; or read a measured --log), fit K harmonic pairs of ff.order "
        "theta (default the cogging order) to the current command in each direction (or with --pairs 0 "
        "the table's N entries themselves, linear between the bins as the servo reads them), average the "
        "two (friction cancels) and write the configuration with ff.table_A (N bins) to --save, "
        "for `mprc simulate --config FILE --controller ff` (or ff+mprc) and `mprc export-c`. It "
        "prints each harmonic of the table [A] and the cogging torque it identifies [N m], which "
        "does not depend on the current: the fit of i_q (K_T + F(theta)), where the load-dependent "
        "part i_q F(theta) is the torque of the configuration's flux harmonics ([[flux]] rows, "
        "F = 1.5 p (k psi_q + psi_d) N m/A at k p theta), printed apart. Exit "
        "code 2 on bad input (bins, pairs, a log without its columns or shorter than a period).",
    )
    add_config_args(p)
    p.add_argument(
        "--speed", type=float, default=0.5, metavar="RAD_S", help="speed of the move [rad/s] (default 0.5)"
    )
    p.add_argument("--turns", type=float, default=2.0, help="mechanical turns each way (default 2)")
    p.add_argument(
        "--bins",
        type=int,
        default=256,
        help=f"N, table entries: a power of two in [4, {FF_BINS_MAX}] (default 256)",
    )
    p.add_argument(
        "--pairs",
        type=int,
        default=4,
        help="K, harmonic pairs fitted (default 4); 0: the N entries fitted directly",
    )
    p.add_argument(
        "--order", type=int, default=0, help="periods of the table per mechanical turn (default 0: Nco)"
    )
    p.add_argument(
        "--log",
        metavar="FILE",
        help="a measured move instead of the simulated one: CSV, .npz or .parquet "
        "with the columns of --columns",
    )
    p.add_argument(
        "--columns",
        default="theta_rad,i_q_ref_A,omega_ref_rad_s",
        metavar="ANGLE,CURRENT,SPEED",
        help="the log's mechanical angle [rad], current command [A] and speed (its sign: the direction)",
    )
    p.add_argument("--save", required=True, metavar="FILE", help="the configuration (TOML) with the table")
    p.add_argument("--force", action="store_true", help="replace an existing --save FILE")
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.analysis.feedforward_calibration import calibrate
    from mprc.config import save_config
    from mprc.errors import InputError

    cfg = config_from_args(args)
    save = check_new_file("--save", args.save, args.force)
    columns = [c.strip() for c in args.columns.split(",")]
    if len(columns) != 3:
        raise InputError(f"--columns {args.columns!r} is invalid: expected three names ANGLE,CURRENT,SPEED")
    cal = calibrate(
        cfg,
        args.speed,
        args.turns,
        args.bins,
        args.pairs,
        args.order,
        Path(args.log) if args.log else None,
        tuple(columns),
    )
    save_config(cal.config(cfg), save)
    rows = {row["n"]: row["T_Nm"] for row in cfg["cogging"]} if cal.order == cfg.n_cogging else {}
    for (k, amp, _phase), torque in zip(cal.harmonics, cal.torque_Nm):
        plant = f" (the plant's cogging row n = {k}: {rows[k]:.4g} N m)" if k in rows else ""
        print(f"harmonic {k} x {cal.order} theta: {amp:.4g} A in the table, cogging {torque:.4g} N m{plant}")
    current = cal.load_current_A
    load = ", ".join(f"{F:.4g} N m per A at {m} theta ({F * current:.3g} N m)" for m, F in cal.load_dependent)
    print(
        f"load-dependent, not in the cogging above: i_q times the flux harmonics' {load} at the move's mean "
        f"{current:.3g} A"
        if load
        else "load-dependent: none (disturbance.flux off or no [[flux]] rows)"
    )
    print(
        f"{cal.periods:.1f} periods each way; wrote {save} (ff.order = {cal.order}, {len(cal.table_A)} entries)"
    )
    return 0
