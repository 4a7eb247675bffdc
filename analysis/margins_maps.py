"""Two-factor survival maps: a fault-envelope sweep over two axes as heat maps with the boundary.

A fault-envelope sweep whose axes are two factors (say the rotors' time constant and the
sensing delay, ``lag-delay-map``), and optionally ``fault.rotors`` (every rotor in turn,
``rotor-loss-lag-map``), reads as a map per controller: a cell is survived when the point
is, over every rotor when the rotors are an axis (the worst single rotor). A categorical axis
(:data:`PANEL_AXES`: the cascade's ``allocation``, the plant) splits the maps further: one
map per controller and value, side by side (``rotor-loss-lag-map`` flies both allocations).
The boundary is drawn between the survived and the lost cells; the text gives, per value of
the second axis, the largest value of the first survived with every smaller one survived too.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.analysis.sweep_columns import (
    ROTORS,
    axis_values,
    ok_rows,
    pair_from_label,
    pair_name,
)

SHORT = {
    "scenario.rotor_dynamics.time_constant_up_s": ("rotor time constant", "ms", 1e3),
    "scenario.sensing.delay_s": ("sensing delay", "ms", 1e3),
    "fault.loss_fraction": ("single-rotor loss", "%", 100.0),
    "scenario.wind.gust_amplitude_m_s": ("gust", "m/s", 1.0),
}
"""Axis names as the maps show them: name, unit, scale."""


PANEL_AXES = ("allocation", "plant")
"""Categorical sweep axes that split a map into one panel per value."""


def map_axes(axes: Sequence[str]) -> tuple[str, str, tuple[str, ...]] | None:
    """``(x, y, panels)`` of a fault-envelope sweep's axes that make a two-factor map: two
    numeric axes besides ``fault.rotors`` and the :data:`PANEL_AXES` (not the fault envelope's
    own rotor set x loss x onset), and the panel axes among them; None for any other sweep."""
    rest = [a for a in axes if a != ROTORS]
    numeric = [a for a in rest if a not in PANEL_AXES]
    envelope = {"fault.loss_fraction", "fault.onset_s"}
    if len(numeric) != 2 or set(numeric) <= envelope:
        return None
    return numeric[0], numeric[1], tuple(a for a in rest if a in PANEL_AXES)


def _shown(axis: str) -> tuple[str, str, float]:
    return SHORT.get(axis, (axis, "", 1.0))


def _tick(axis: str, value: float) -> str:
    return f"{_shown(axis)[2] * value:.3g}"


def _panel_key(label: str, row: dict, panels: Sequence[str]) -> str:
    """A map's key: the pair's column label, then each panel axis's value (``"nftsmc+fto"``,
    ``"nftsmc+fto, allocation fault-aware"``)."""
    return ", ".join([label, *(f"{axis} {row[axis]}" for axis in panels)])


def survival_grids(
    rows: Sequence[dict], x: str, y: str, panels: Sequence[str] = ()
) -> tuple[list, list, dict]:
    """``(xs, ys, {map: grid})``: per pair (and value of each panel axis, :func:`_panel_key`)
    a (len(ys), len(xs)) grid, 1 where the cell survived (every rotor, when the rotors are an
    axis), 0 where lost, nan where no point completed."""
    xs, ys = axis_values(rows, x), axis_values(rows, y)
    pairs = sorted({k[: -len(".survived")] for r in rows for k in r if k.endswith(".survived")})
    grids: dict[str, np.ndarray] = {}
    for label in pairs:
        for r in ok_rows(rows):
            value = r.get(f"{label}.survived")
            if value is None:
                continue
            grid = grids.setdefault(
                _panel_key(label, r, panels), np.full((len(ys), len(xs)), np.nan)
            )
            i, j = ys.index(r[y]), xs.index(r[x])
            grid[i, j] = float(value) if np.isnan(grid[i, j]) else min(grid[i, j], float(value))
    return xs, ys, dict(sorted(grids.items()))


def map_summary(rows: Sequence[dict], x: str, y: str, panels: Sequence[str] = ()) -> dict:
    """Per map (pair, and panel value: :func:`survival_grids`) and value of ``y``: the largest
    ``x`` survived with every smaller one (None: not even the smallest)."""
    xs, ys, grids = survival_grids(rows, x, y, panels)
    out: dict = {"x": x, "y": y, "panels": list(panels), "points": len(rows), "pairs": {}}
    for label, grid in grids.items():
        largest = {}
        for i, yv in enumerate(ys):
            best = None
            for j, xv in enumerate(xs):
                if grid[i, j] != 1.0:
                    break
                best = xv
            largest[f"{yv:g}"] = best
        out["pairs"][label] = largest
    return out


def map_name(key: str) -> str:
    """A map's key (:func:`_panel_key`) as the reports name it: the pair's name, then the
    panel values (``"NFTSMC + FTO, allocation fault-aware"``)."""
    label, *panels = key.split(", ")
    return ", ".join([pair_name(pair_from_label(label)), *panels])


def map_text(summary: dict) -> str:
    """The map's headline: per controller, how far the first axis goes at each second-axis
    value."""
    x, y = summary["x"], summary["y"]
    (xname, xunit, xscale), (yname, yunit, yscale) = _shown(x), _shown(y)
    sentences = []
    for label, largest in summary["pairs"].items():
        said = [
            f"at {yscale * float(yv):.3g} {yunit}: "
            + ("none" if best is None else f"up to {xscale * best:.3g} {xunit}")
            for yv, best in largest.items()
        ]
        name = map_name(label)
        sentences.append(f"{name}, the largest {xname} survived ({yname}) " + "; ".join(said) + ".")
    return " ".join(sentences)


def plot_maps(
    rows: Sequence[dict], x: str, y: str, folder: Path, title: str, panels: Sequence[str] = ()
) -> list[str]:
    """One heat map per controller (and panel value) with the boundary drawn: survived green,
    lost red."""
    xs, ys, grids = survival_grids(rows, x, y, panels)
    if not grids:
        return []
    fig, axes = plt.subplots(
        1, len(grids), figsize=(4.2 * len(grids) + 0.6, 0.3 * len(ys) + 2.6), squeeze=False
    )
    for ax, (label, grid) in zip(axes[0], grids.items(), strict=True):
        ax.imshow(grid, origin="lower", aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
        filled = np.nan_to_num(grid, nan=0.0)
        if 0.0 < filled.mean() < 1.0:  # both kinds of cell: a boundary to draw
            ax.contour(filled, levels=[0.5], colors="k", linewidths=1.5)
        ax.set_xticks(range(len(xs)), [_tick(x, v) for v in xs], fontsize=7, rotation=45)
        ax.set_yticks(range(len(ys)), [_tick(y, v) for v in ys], fontsize=7)
        ax.set_xlabel(f"{_shown(x)[0]} [{_shown(x)[1]}]", fontsize=8)
        ax.set_ylabel(f"{_shown(y)[0]} [{_shown(y)[1]}]", fontsize=8)
        ax.set_title(map_name(label), fontsize=8)
    fig.suptitle(f"{title}: survived (green) or lost (red), the boundary in black", fontsize=9)
    fig.tight_layout()
    return [save_figure(fig, folder / "survival_map.png").name]
