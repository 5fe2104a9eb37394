"""A sweep's figures (suppression histograms, maps of the verdict and of the worst suppression over
two varied fields) and its HTML report, in the style of `mprc reproduce`'s."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import numpy as np

from mprc.plotting import save_png, subplots
from mprc.studies.sweeps.metrics import harmonic_label

__all__ = ["figures", "report_html", "summary_tables"]

_VERDICT_COLORS = {
    "settled": "tab:green",
    "limit_cycle": "tab:orange",
    "diverging": "tab:red",
    "diverged": "black",
    "failed": "tab:purple",
}


def _numeric(table, key) -> bool:
    return key in table and table[key].dtype.kind in "fiu" and table[key].nunique() > 1


def figures(table, spec, names: list[str], folder: Path) -> dict[str, Path]:
    """``suppression_hist.png`` (one panel per harmonic) and, over ``[metrics] map`` (default: the
    first two numeric varied fields), ``verdict_map.png`` and ``suppression_map.png`` (the least suppression of the
    harmonics at each point); returns name -> path of those drawn."""
    out: dict[str, Path] = {}
    ok = table[table["status"] == "ok"] if len(table) else table
    cols = [
        f"suppression_dB_{n}"
        for n in names
        if f"suppression_dB_{n}" in ok and ok[f"suppression_dB_{n}"].notna().any()
    ]
    if cols:
        fig, axes = subplots(1, len(cols), figsize=(4.5 * len(cols), 3.4), squeeze=False)
        for ax, col in zip(axes[0], cols):
            x = ok[col].dropna().to_numpy()
            ax.hist(x, bins=min(40, max(5, int(math.sqrt(x.size)))), color="tab:blue", alpha=0.8)
            ax.axvline(
                np.percentile(x, 5),
                color="tab:red",
                ls="--",
                lw=1,
                label=f"5th percentile {np.percentile(x, 5):.1f} dB",
            )
            ax.set_xlabel(f"suppression at {harmonic_label(col.removeprefix('suppression_dB_'))} [dB]")
            ax.set_ylabel("runs")
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
        fig.tight_layout()
        out["suppression_hist"] = _save(fig, folder / "suppression_hist.png")
    keys = list(spec.map) if spec.map else [k for k in spec.keys if _numeric(table, k)][:2]
    if len(keys) == 2:
        x, y = keys
        status = np.where(table["status"] == "ok", table.get("verdict", "failed"), "failed")
        fig, ax = subplots(figsize=(6, 4.5))
        for verdict, color in _VERDICT_COLORS.items():
            m = status == verdict
            if m.any():
                ax.scatter(table[x][m], table[y][m], s=14, color=color, label=f"{verdict} ({int(m.sum())})")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        ax.set_title("verdict of each run")
        fig.tight_layout()
        out["verdict_map"] = _save(fig, folder / "verdict_map.png")
        if cols:
            worst = ok[cols].min(axis=1)
            fig, ax = subplots(figsize=(6, 4.5))
            sc = ax.scatter(ok[x], ok[y], c=worst, s=14, cmap="viridis")
            fig.colorbar(sc, ax=ax, label="least suppression of the harmonics [dB]")
            ax.set_xlabel(x)
            ax.set_ylabel(y)
            ax.grid(alpha=0.3)
            ax.set_title("worst suppression at each point")
            fig.tight_layout()
            out["suppression_map"] = _save(fig, folder / "suppression_map.png")
    return out


def _save(fig, path: Path) -> Path:
    return save_png(fig, path, 100)


def summary_tables(summary: dict, spec, goal_dB: float | None = None) -> list:
    """The summary as `mprc.tables.Table`s: the run, the suppression percentiles, the worst points."""
    from mprc.tables import Table

    verdicts = ", ".join(f"{k} {v}" for k, v in summary["verdicts"].items()) or "-"
    rows = [
        [
            "plan",
            f"{spec.sampling_method}, {summary['points']} points, seed {spec.seed}, "
            f"{'controller designed on the nominal plant' if spec.mismatch else 'controller redesigned per point'}",
        ],
        ["varied", ", ".join(spec.keys)],
        [
            "ran",
            f"{summary['ran']} of {summary['points']} points"
            f"{'' if summary['completed'] else ' (incomplete: --resume runs the rest)'}",
        ],
        ["failed", str(summary["failed"])],
        ["verdicts", verdicts],
        ["fraction settled", f"{100 * summary['fraction_settled']:.1f} %" if summary["ran"] else "-"],
    ]
    tables = [Table("The sweep", ["", ""], rows)]
    if summary["suppression_dB"]:
        supp = [
            [harmonic_label(name), f"{s['p5']:.1f}", f"{s['median']:.1f}", f"{s['worst']:.1f}"]
            for name, s in summary["suppression_dB"].items()
        ]
        note = ""
        if goal_dB is not None:
            met = summary["fraction_settled"] == 1.0 and all(
                s["p5"] >= goal_dB for s in summary["suppression_dB"].values()
            )
            note = (
                f"Goal: every run settled and at least {goal_dB:g} dB at the 5th percentile: "
                f"{'met' if met else 'NOT met: see the worst points'}."
            )
        tables.append(
            Table(
                "Suppression against PI at the same point [dB]",
                ["harmonic", "5th percentile", "median", "worst"],
                supp,
                note,
            )
        )
    worst = [
        [
            str(p["point"]),
            ", ".join(
                f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in p["values"].items()
            ),
            p["verdict"] if p["status"] == "ok" else f"failed: {p['error']}",
            ", ".join(f"{v:.1f}" for k, v in p.items() if k.startswith("suppression_dB_") and v == v) or "-",
            p["command"],
        ]
        for p in summary["worst_points"]
    ]
    if worst:
        tables.append(
            Table(
                "The worst points",
                ["point", "values", "verdict", "suppression [dB]", "reproduce with"],
                worst,
            )
        )
    return tables


def report_html(summary: dict, spec, figure_paths: dict[str, Path], goal_dB: float | None = None) -> str:
    """One self-contained page: the summary tables and the figures, embedded."""
    from mprc.tables import CSS

    figs = "".join(
        f"<figure><img alt='{html.escape(name)}' src='data:image/png;base64,"
        f"{base64.b64encode(Path(path).read_bytes()).decode()}'><figcaption>{html.escape(name)}"
        f"</figcaption></figure>"
        for name, path in figure_paths.items()
    )
    body = "".join(t.html() for t in summary_tables(summary, spec, goal_dB))
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>mprc sweep</title><style>{CSS}</style>"
        f"</head><body><h1>mprc sweep</h1>{body}<h2>Figures</h2>{figs}</body></html>"
    )
