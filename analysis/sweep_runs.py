"""A user's sweep of runs (kind ``runs``) in words and figures: the table, the conclusion and,
over one axis a line plot per metric, over two a heat map per metric.

Read from the sweep table alone (``sweep.json``'s rows: the axis values and, per run
``<pair>.<plant>``, ``complete`` and the metrics of :mod:`aero_pin.sweep.points`). A run that
did not complete is **lost**: its cells say so and none of its numbers is quoted or drawn.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from aero_pin.analysis.plotting import plt, save_figure

METRICS = (
    ("peak_position_error_m", "peak position error", "mm", 1e3),
    ("final_position_error_m", "final position error", "mm", 1e3),
    ("peak_attitude_error_rad", "peak attitude error", "mrad", 1e3),
    ("rotor_saturated_fraction", "rotor samples at a limit", "%", 100.0),
)
"""(column suffix, name, unit, scale from SI) of the metrics the report shows."""


def run_prefixes(rows: Sequence[Mapping]) -> list[str]:
    """The runs of every point, ``"<pair>.<plant>"``, in column order."""
    seen: dict[str, None] = {}
    for row in rows:
        for column in row:
            if column.endswith(".complete"):
                seen.setdefault(column[: -len(".complete")], None)
    return list(seen)


def _lost(row: Mapping, run: str) -> bool:
    return row["status"] != "ok" or row.get(f"{run}.complete") is False


def _value(row: Mapping, run: str, suffix: str) -> float | None:
    """A metric of a run that completed [SI], or None (lost, or not recorded)."""
    value = row.get(f"{run}.{suffix}")
    if _lost(row, run) or value is None or not math.isfinite(value):
        return None
    return float(value)


def _axis_text(row: Mapping, axes: Sequence[str]) -> str:
    return ", ".join(f"{a} = {row[a]}" for a in axes)


def runs_table(rows: Sequence[Mapping], axes: Sequence[str]) -> str:
    """One line per point and run: the axis values, the outcome and the metrics."""
    header = ["point", *axes, "run", "outcome", *(f"{n} [{u}]" for _, n, u, _ in METRICS)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        for run in run_prefixes(rows):
            cells = [str(row["point"]), *(str(row[a]) for a in axes), run.replace(".", " on ")]
            if _lost(row, run):
                why = row.get("reason") or "the run did not complete"
                cells += [f"**lost** ({why})"] + ["**lost**"] * len(METRICS)
            else:
                cells.append("complete")
                for suffix, _, _, scale in METRICS:
                    value = _value(row, run, suffix)
                    cells.append("-" if value is None else f"{value * scale:.3g}")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def runs_conclusion(rows: Sequence[Mapping], axes: Sequence[str]) -> str:
    """Per run: where each metric is smallest and largest over the points that completed,
    and the points where it was lost."""
    sentences = []
    for run in run_prefixes(rows):
        name = run.replace(".", " on ")
        flew = [r for r in rows if not _lost(r, run)]
        lost = [r for r in rows if _lost(r, run)]
        parts = []
        for suffix, metric, unit, scale in METRICS[:3]:
            valued = [(r, _value(r, run, suffix)) for r in flew]
            valued = [(r, v) for r, v in valued if v is not None]
            if not valued:
                continue
            low = min(valued, key=lambda rv: rv[1])
            high = max(valued, key=lambda rv: rv[1])
            parts.append(
                f"{metric} from {low[1] * scale:.3g} {unit} ({_axis_text(low[0], axes)}) to "
                f"{high[1] * scale:.3g} {unit} ({_axis_text(high[0], axes)})"
            )
        text = f"With {name}, " if parts else f"{name} "
        text += "; ".join(parts) if parts else "completes at no point"
        if lost:
            where = "; ".join(_axis_text(r, axes) for r in lost[:6])
            more = f" and {len(lost) - 6} more" if len(lost) > 6 else ""
            text += f"; **lost** at {len(lost)} of {len(rows)} points ({where}{more})"
        sentences.append(text + ".")
    return " ".join(sentences)


def _numeric(values: Sequence) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _tick(value) -> str:
    return f"{value:g}" if _numeric([value]) else str(value)


def plot_lines(rows: Sequence[Mapping], axis: str, folder: Path, title: str) -> str:
    """One panel per metric against the one axis, a line per run; lost points marked x."""
    values = sorted({r[axis] for r in rows}, key=lambda v: (str(type(v)), v))
    numeric = _numeric(values)
    where = {v: (v if numeric else i) for i, v in enumerate(values)}
    fig, axes = plt.subplots(len(METRICS), 1, figsize=(7, 2.1 * len(METRICS) + 0.6), sharex=True)
    for ax, (suffix, metric, unit, scale) in zip(axes, METRICS, strict=True):
        for run in run_prefixes(rows):
            points = sorted(rows, key=lambda r: where[r[axis]])
            x = [where[r[axis]] for r in points]
            y = [np.nan if (v := _value(r, run, suffix)) is None else v * scale for r in points]
            (line,) = ax.plot(x, y, "o-", ms=3, lw=1.2, label=run.replace(".", " on "))
            gone = [where[r[axis]] for r in points if _lost(r, run)]
            if gone:
                ax.plot(gone, [0.0] * len(gone), "x", color=line.get_color(), ms=8)
        ax.set_ylabel(f"{metric}\n[{unit}]", fontsize=8)
        ax.grid(alpha=0.3)
    if not numeric:
        axes[-1].set_xticks(range(len(values)), [str(v) for v in values])
    axes[-1].set_xlabel(axis)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{title} (x: a lost run)")
    fig.tight_layout()
    return save_figure(fig, folder / "sweep_lines.png").name


def plot_heatmaps(rows: Sequence[Mapping], axes: Sequence[str], folder: Path, title: str) -> str:
    """Per run and metric a heat map over the two axes (first: rows, second: columns); a
    lost point is left blank and marked "lost"."""
    first, second = (sorted({r[a] for r in rows}, key=lambda v: (str(type(v)), v)) for a in axes)
    runs = run_prefixes(rows)
    fig, grid = plt.subplots(
        len(runs),
        len(METRICS),
        figsize=(3.3 * len(METRICS), 2.8 * len(runs) + 0.6),
        squeeze=False,
    )
    for i, run in enumerate(runs):
        for j, (suffix, metric, unit, scale) in enumerate(METRICS):
            ax = grid[i, j]
            image = np.full((len(first), len(second)), np.nan)
            for r in rows:
                a, b = first.index(r[axes[0]]), second.index(r[axes[1]])
                value = _value(r, run, suffix)
                if value is not None:
                    image[a, b] = value * scale
                elif _lost(r, run):
                    ax.text(b, a, "lost", ha="center", va="center", fontsize=7, color="r")
            shown = ax.imshow(image, origin="lower", aspect="auto", cmap="viridis")
            bar = fig.colorbar(shown, ax=ax, shrink=0.85)
            bar.set_label(unit, fontsize=8)
            bar.ax.tick_params(labelsize=7)
            bar.ax.yaxis.get_major_formatter().set_useOffset(False)  # values as they are
            ax.set_xticks(range(len(second)), [_tick(v) for v in second])
            ax.set_yticks(range(len(first)), [_tick(v) for v in first])
            ax.tick_params(labelsize=7)
            ax.set_title(f"{run.replace('.', ' on ')}\n{metric}", fontsize=8)
            ax.set_xlabel(axes[1], fontsize=8)
            ax.set_ylabel(axes[0], fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, folder / "sweep_heatmaps.png").name


def runs_outputs(
    rows: Sequence[Mapping], axes: Sequence[str], folder: Path, title: str, grid: bool
) -> tuple[str, list[str], str]:
    """``(headline, figures, body)``: the conclusion, the figures drawn and the table (with a
    note when the sweep has no figure)."""
    figures = []
    note = ""
    if len(axes) == 1:
        figures.append(plot_lines(rows, axes[0], folder, title))
    elif len(axes) == 2 and grid:
        figures.append(plot_heatmaps(rows, axes, folder, title))
    else:
        note = (
            f"\nA sweep over {len(axes)} axes{'' if grid else ' sampled at random'} has no "
            "figure here; the table holds every point.\n"
        )
    return runs_conclusion(rows, axes), figures, runs_table(rows, axes) + "\n" + note
