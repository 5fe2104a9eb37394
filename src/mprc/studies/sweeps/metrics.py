"""What a sweep keeps of each run (one row), and what it says of the whole table."""

from __future__ import annotations

import math
import shlex
from typing import Any

import numpy as np

from mprc.controllers.methods import method as registered
from mprc.errors import InputError
from mprc.harmonics import fit_harmonics
from mprc.sim.result import Result
from mprc.sim.scenario import Scenario
from mprc.studies.sweeps.spec import Spec, is_controller_key

__all__ = [
    "harmonic_name",
    "harmonic_label",
    "frequencies",
    "run_metrics",
    "add_suppression",
    "summarize",
    "command_line",
    "WORST_POINTS",
]

#: worst points the summary lists
WORST_POINTS = 5


def harmonic_name(h) -> str:
    """The column suffix of a ``[metrics] harmonics_rad_s`` entry: ``60rad_s``, ``rotor``, ``60omega``."""
    return f"{h:g}rad_s" if isinstance(h, float) else h.replace(" ", "")


def harmonic_label(name: str) -> str:
    """A column suffix in words: ``60 rad/s``, ``the rotor frequency``, ``60 omega``."""
    if name == "rotor":
        return "the rotor frequency"
    return name.replace("rad_s", " rad/s") if name.endswith("rad_s") else name.replace("omega", " omega")


def frequencies(spec: Spec, scenario: Scenario) -> list[float]:
    """The harmonics of ``spec`` at a point's ``scenario`` [rad/s]: ``"rotor"`` its rotor speed,
    ``"K omega"`` K times its gimbal speed (both constant: InputError otherwise)."""
    out = []
    for h in spec.harmonics:
        if isinstance(h, float):
            out.append(h)
            continue
        profile, key = (scenario.rotor_speed, "rotor_rpm") if h == "rotor" else (scenario.speed_ref, "speed")
        if not profile.is_constant:
            raise InputError(
                f"metrics.harmonics_rad_s {h!r} needs a constant scenario.{key}: expected frequencies "
                f"in rad/s with a profile"
            )
        f = abs(profile.points[0][1]) * (1.0 if h == "rotor" else float(h.split()[0]))
        if f <= 0:
            raise InputError(
                f"metrics.harmonics_rad_s {h!r} is 0 rad/s at scenario.{key} = 0: expected a speed above 0"
            )
        out.append(f)
    t0, t1 = scenario.steady_window_s
    for h, f in zip(spec.harmonics, out):
        if 2 * math.pi / f > t1 - t0:
            raise InputError(
                f"metrics.harmonics_rad_s {h!r} ({f:g} rad/s) has a period longer than the {t1 - t0:g} s "
                f"steady window: lengthen scenario.duration_s or move scenario.steady_from_s"
            )
    return out


def run_metrics(
    points: list[tuple[dict[str, Result], list[float]]], names: list[str]
) -> list[dict[str, Any] | Exception]:
    """Each point's metrics, or the exception that stopped them. A point is its runs, each under
    the prefix of its columns (``"pi_"`` its PI reference, ``""`` its run), and its harmonics
    ``freqs`` [rad/s]; each run gives, over its steady window (`Result.speed_summary`), the
    verdict, the speed error's p-p, the speed range, the largest tracking error, the saturated
    fractions and the speed amplitude at each of ``freqs`` (columns named with ``names``). The
    runs on the same samples, window and frequencies (a point's PI reference and its run, and the
    points of a chunk that share their frequencies) have their harmonics fitted together, with one
    design matrix (`mprc.harmonics.fit_harmonics` of several signals: the numbers of one fit each)."""
    runs = [
        (p, prefix, r, freqs) for p, (results, freqs) in enumerate(points) for prefix, r in results.items()
    ]
    summaries = _speed_summaries([r for _, _, r, _ in runs], [freqs for *_, freqs in runs])
    out: list[dict[str, Any] | Exception] = [{} for _ in points]
    for (p, prefix, result, freqs), s in zip(runs, summaries):
        if isinstance(out[p], Exception):  # (the point's first error stands, as its runs come)
            continue
        if isinstance(s, Exception):
            out[p] = s
            continue
        a = result.assessment
        lo, hi = s["speed_range_rad_s"] or (math.nan, math.nan)
        row = {
            "verdict": s["verdict"],
            "verdict_message": s["verdict_message"],
            "error_pp_rad_s": a.error_pp_rad_s,
            "speed_min_rad_s": lo,
            "speed_max_rad_s": hi,
            "speed_pp_rad_s": hi - lo,
            "max_tracking_error_rad_s": s["max_tracking_error_rad_s"]
            if s["max_tracking_error_rad_s"] is not None
            else math.nan,
            "saturated_voltage": s["saturated_fraction"]["voltage"],
            "saturated_current": s["saturated_fraction"]["current"],
        }
        amps = {h["frequency_rad_s"]: h["amplitude_rad_s"] for h in s["speed_harmonics"]}
        for name, f in zip(names, freqs):
            row[f"amplitude_rad_s_{name}"] = amps.get(f, math.nan)
        out[p].update({prefix + k: v for k, v in row.items()})
    return out


#: the most memory the speeds stacked for one fit of several runs may take [bytes]
STACK_BYTES = 64 * 2**20


def _speed_summaries(results: list[Result], freqs: list[list[float]]) -> list[dict[str, Any] | Exception]:
    """`Result.speed_summary` of each of ``results`` at its ``freqs``, or what it raised; the speed
    harmonics of the runs with the same frequencies, sample times and steady window fitted at once
    (`fit_harmonics` of their speeds, at most ``STACK_BYTES`` of them a fit), each alone where
    that fit fails (so that each run raises its own error)."""
    out: list[dict[str, Any] | Exception] = []
    for r in results:  # all but the harmonics
        try:
            out.append(r.speed_summary([]))
        except Exception as exc:  # (a row records it)
            out.append(exc)
    groups: list[list[int]] = []  # indices into results, by samples, window and frequencies
    for i, (r, s) in enumerate(zip(results, out)):
        if isinstance(s, Exception) or not freqs[i] or s["mean_speed_rad_s"] is None:  # (no fit)
            continue
        group = next(
            (
                g
                for g in groups
                if freqs[g[0]] == freqs[i]
                and out[g[0]]["window_s"] == s["window_s"]
                and np.array_equal(results[g[0]].t_s, r.t_s)
            ),
            None,
        )
        if group is None:
            groups.append([i])
        else:
            group.append(i)
    for group in groups:
        first = results[group[0]]
        per_fit = max(1, STACK_BYTES // (8 * first.t_s.size))
        for start in range(0, len(group), per_fit):
            batch = group[start : start + per_fit]
            window = tuple(out[batch[0]]["window_s"])
            try:
                fits = fit_harmonics(
                    first.t_s,
                    np.vstack([results[i]["omega_rad_s"] for i in batch]),
                    freqs[batch[0]],
                    window=window,
                )
            except Exception:
                fits = None
            for k, i in enumerate(batch):
                try:
                    fit = (
                        fits[k] if fits is not None else results[i].harmonics("omega_rad_s", freqs[i], window)
                    )
                    out[i]["speed_harmonics"] = [h.as_dict("rad_s") for h in fit]
                except Exception as exc:
                    out[i] = exc
    return out


def add_suppression(row: dict[str, Any], names: list[str]) -> None:
    """``suppression_dB_NAME`` = 20 log10(PI amplitude / MPRC amplitude) for each harmonic (positive:
    the resonators took that much out)."""
    for name in names:
        a, ref = row.get(f"amplitude_rad_s_{name}", math.nan), row.get(f"pi_amplitude_rad_s_{name}", math.nan)
        row[f"suppression_dB_{name}"] = 20 * math.log10(ref / a) if a > 0 and ref > 0 else math.nan


def command_line(spec: Spec, values: dict[str, Any]) -> str:
    """The `mprc simulate` command that runs the MPRC run of a point as the sweep ran it: the
    point's controller keys (`mprc.studies.sweeps.spec.is_controller_key`) as ``--set``; its plant keys
    as ``--plant-set`` with ``mismatch`` (the controller and its schedules, ``--schedule auto``
    too, stay designed on the nominal plant), else as ``--set`` (designed on the point's plant)."""
    sc = spec.point_scenario_table(values)
    base = spec.data["base"]
    words = ["mprc", "simulate"]
    words += ["--config", spec.base_file] if spec.base_file else ["--preset", base.get("preset", "corrected")]
    for k, v in base.get("set", {}).items():
        words += ["--set", f"{k}={_text(v)}"]
    words += ["--controller", sc["controller"]]
    if registered(sc["controller"]).compensates:
        words += ["--on", f"{sc['compensation_on_s']!r}"]
    words += [
        "--speed",
        str(sc["speed"]),
        "--rotor-rpm",
        str(sc["rotor_rpm"]),
        "--duration",
        f"{sc['duration_s']!r}",
    ]
    if sc["steady_from_s"] is not None:
        words += ["--steady-from", f"{sc['steady_from_s']!r}"]
    if (
        sc["schedule"] is not None
    ):  # left out: each row's own (or the --config file's), as mprc simulate without it
        words += ["--schedule", sc["schedule"]]
    if sc["precision"] != "double":
        words += ["--precision", sc["precision"]]
    for k, v in values.items():
        if not k.startswith("scenario."):
            option = "--plant-set" if spec.mismatch and not is_controller_key(k) else "--set"
            words += [option, f"{k}={_text(v)}"]
    try:
        freqs = frequencies(spec, spec.scenario_at(values))
    except InputError:
        freqs = []
    if freqs:
        words += ["--harmonics", ",".join(repr(f) for f in freqs)]
    return " ".join(shlex.quote(w) for w in words + ["--allow-unsettled"])


def _text(v) -> str:
    return str(v).lower() if isinstance(v, bool) else repr(v) if isinstance(v, float) else str(v)


def summarize(table, spec: Spec, names: list[str], planned: int) -> dict[str, Any]:
    """The sweep's summary: how many points ran and settled, each suppression's 5th percentile,
    median and worst, and the worst points with the command line of each."""
    if "verdict" not in table:  # (no point ran to its end)
        table = table.assign(verdict=None, error=table.get("error"))
    ok = table[table["status"] == "ok"] if len(table) else table
    verdicts = ok["verdict"].value_counts().to_dict() if len(ok) else {}
    out: dict[str, Any] = {
        "points": planned,
        "ran": int(len(table)),
        "completed": int(len(table)) == planned,
        "failed": int((table["status"] != "ok").sum()) if len(table) else 0,
        "verdicts": {k: int(v) for k, v in verdicts.items()},
        # (a failed point is not settled: the share is of every point that ran)
        "fraction_settled": float((table["verdict"] == "settled").mean()) if len(table) else math.nan,
        "suppression_dB": {},
    }
    for name in names:
        col = f"suppression_dB_{name}"
        if col in ok and ok[col].notna().any():
            x = ok[col].dropna().to_numpy()
            out["suppression_dB"][name] = {
                "p5": float(np.percentile(x, 5)),
                "median": float(np.median(x)),
                "worst": float(x.min()),
            }
    out["worst_points"] = [_point(spec, row, names) for _, row in _worst(table, names).iterrows()]
    return out


def _worst(table, names: list[str]):
    """The ``WORST_POINTS`` worst rows: failed and unsettled first, then the least suppression."""
    if not len(table):
        return table
    rank = {"failed": 0, "diverged": 1, "diverging": 2, "limit_cycle": 3, "settled": 4}
    order = table.assign(
        _rank=[
            rank["failed"] if s != "ok" else rank.get(v, 4) for s, v in zip(table["status"], table["verdict"])
        ],
        _supp=table[[f"suppression_dB_{n}" for n in names if f"suppression_dB_{n}" in table]].min(axis=1)
        if any(f"suppression_dB_{n}" in table for n in names)
        else 0.0,
    )
    return order.sort_values(["_rank", "_supp", "point"]).head(WORST_POINTS)


def _point(spec: Spec, row, names: list[str]) -> dict[str, Any]:
    values = {k: _scalar(row[k]) for k in spec.keys}
    out = {
        "point": int(row["point"]),
        "values": values,
        "status": row["status"],
        "verdict": row.get("verdict"),
        "error": row.get("error"),
    }
    for n in names:
        if f"suppression_dB_{n}" in row:
            out[f"suppression_dB_{n}"] = _scalar(row[f"suppression_dB_{n}"])
    out["command"] = command_line(spec, values)
    return out


def _scalar(v):
    return v.item() if hasattr(v, "item") else v
