"""The tables of `mprc compare` as a person reads them: every key of comparison.json with its name in
words and unit (`COLUMNS`, `SCENARIO_COLUMNS`), its cells formatted by kind (dB to 0.1, fractions in
percent to 0.1, amplitudes in engineering notation with their unit), a headline table and the details below it."""

from __future__ import annotations

import math

from mprc.tables import Table

__all__ = ["COLUMNS", "SCENARIO_COLUMNS", "HEADLINE", "METHOD_DETAILS", "cell", "engineering", "tables"]

#: the keys of a method's row (comparison.json's ``table``): (name in words with its unit, the cell's
#: format); ``{w}`` is the cogging's harmonic (``60 ω`` for the paper's motor); a ``percent`` cell is the
#: fraction in percent, its column named with `PERCENT` after it
COLUMNS = {
    "method": ("method", "text"),
    "6000rpm_cogging_dB": ("{w} at 6000 rpm [dB]", "dB"),
    "6000rpm_rotor_dB": ("rotor frequency at 6000 rpm [dB]", "dB"),
    "10000rpm_cogging_dB": ("{w} at 10000 rpm [dB]", "dB"),
    "10000rpm_rotor_dB": ("rotor frequency at 10000 rpm [dB]", "dB"),
    "10000rpm_error_rms_rad_s": ("speed error RMS at 10000 rpm", "rad/s"),
    "10000rpm_other_peak_vs_pi_dB": ("largest other peak at 10000 rpm, against PI's [dB]", "dB"),
    "case4_max_error_rad_s": ("case 4 largest speed error", "rad/s"),
    "instructions_per_tick": ("instructions per 20 kHz tick", "count"),
    "state_bytes": ("state [bytes]", "int"),
    "robust_settled_fraction": ("robust share settled", "percent"),
    "verdict": ("worst verdict", "text"),
    "reversal_max_error_rad_s": ("reversal largest speed error", "rad/s"),
    "settling_cogging_s": ("{w} settling [s]", "s"),
    "settling_rotor_s": ("rotor frequency settling [s]", "s"),
    "voltage_saturated": ("voltage saturated, largest share", "percent"),
    "current_saturated": ("current saturated, largest share", "percent"),
    "phase_margin_deg": ("phase margin [deg]", "deg"),
    "rc_worst_factor": ("RC factor", "factor"),
    "float_minus_double_cogging_dB": ("{w}, float minus double [dB]", "dB"),
    "instructions_per_tick_float": ("instructions per tick, float", "count"),
}
#: the keys of a method's run of a scenario (comparison.json's ``scenario_table``), as `COLUMNS`
SCENARIO_COLUMNS = {
    "method": ("method", "text"),
    "scenario": ("scenario", "text"),
    "steady_from_s": ("steady window from [s]", "s"),
    "steady_to_s": ("to [s]", "s"),
    "settled": ("settled (ripple steady, verdict settled)", "bool"),
    "cogging_dB": ("{w} [dB]", "dB"),
    "rotor_dB": ("rotor frequency [dB]", "dB"),
    "error_rms_rad_s": ("speed error RMS", "rad/s"),
    "error_peak_to_peak_rad_s": ("speed error peak-to-peak", "rad/s"),
    "other_peak_rad_s": ("largest other peak [rad/s]", "freq"),
    "other_peak_amplitude_rad_s": ("its amplitude", "rad/s"),
    "other_peak_vs_pi_dB": ("against PI's [dB]", "dB"),
    "verdict": ("verdict over the window", "text"),
}
#: the headline table's keys: one row per method
HEADLINE = (
    "method",
    "6000rpm_cogging_dB",
    "6000rpm_rotor_dB",
    "10000rpm_cogging_dB",
    "10000rpm_rotor_dB",
    "10000rpm_error_rms_rad_s",
    "10000rpm_other_peak_vs_pi_dB",
    "case4_max_error_rad_s",
    "instructions_per_tick",
    "state_bytes",
    "robust_settled_fraction",
)
#: the details of each method below the scenarios' table
METHOD_DETAILS = (
    "method",
    "verdict",
    "reversal_max_error_rad_s",
    "settling_cogging_s",
    "settling_rotor_s",
    "voltage_saturated",
    "current_saturated",
    "phase_margin_deg",
    "rc_worst_factor",
    "float_minus_double_cogging_dB",
    "instructions_per_tick_float",
)

#: what a ``percent`` column's name gets after it in the tables
PERCENT = " [%]"
#: the text of a cell whose run did not settle (`mprc.studies.comparison.compare.not_settled`)
NOT_SETTLED = "not settled"

_PREFIXES = {-12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M"}


def engineering(value: float, unit: str) -> str:
    """``value`` in engineering notation, three significant digits, with ``unit``: 0.0218 -> '21.8 mrad/s'."""
    if value == 0:
        return f"0 {unit}"
    exp = max(-12, min(6, 3 * math.floor(math.log10(abs(value)) / 3)))
    mantissa = value / 10.0**exp
    if abs(float(f"{mantissa:.3g}")) >= 1000 and exp < 6:  # 999.95 m rounds to 1.00
        exp, mantissa = exp + 3, mantissa / 1000
    return f"{mantissa:.3g} {_PREFIXES[exp]}{unit}"


def cell(value, kind: str) -> str:
    """The text of a cell of ``kind`` (a format of `COLUMNS`); n/a where there is no finite number."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if kind == "bool":
        return "yes" if value else "no"
    if kind == "text":
        return str(value)
    formats = {
        "dB": "{:.1f}",
        "s": "{:.3g}",
        "percent": "{:.1f}",
        "count": "{:.1f}",
        "int": "{:.0f}",
        "deg": "{:.1f}",
        "factor": "{:.3f}",
        "freq": "{:.0f}",
    }
    if kind == "percent":
        value = 100 * value
    if kind in formats:
        text = formats[kind].format(value)
        return text[1:] if text.startswith("-") and not text.strip("-0.") else text  # -0.0: 0.0
    return engineering(float(value), kind)


def _table(title: str, rows, keys, columns, cogging: str, unsettled=frozenset()) -> Table:
    def text(row, k):
        return NOT_SETTLED if (row["method"], k) in unsettled else cell(row[k], columns[k][1])

    return Table(
        title,
        [columns[k][0].format(w=cogging) + (PERCENT if columns[k][1] == "percent" else "") for k in keys],
        [[text(row, k) for k in keys] for row in rows],
    )


def tables(rows, scenario_rows, cogging: str, unsettled=frozenset()) -> list[Table]:
    """The headline table (one row per method), the runs of every scenario and the methods' details;
    ``unsettled``: the (method, key) cells that read `NOT_SETTLED`."""
    return [
        _table(
            "Every method on the same plant: case 2 (suppression against PI), case 4 and the cost",
            rows,
            HEADLINE,
            COLUMNS,
            cogging,
            unsettled,
        ),
        _table(
            "Each method in each scenario, over its own steady window",
            scenario_rows,
            tuple(SCENARIO_COLUMNS),
            SCENARIO_COLUMNS,
            cogging,
        ),
        _table("Each method's details", rows, METHOD_DETAILS, COLUMNS, cogging, unsettled),
    ]
