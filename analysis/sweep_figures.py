"""The figures of the shipped sweeps, from the sweep table.

* validity map: heatmaps over arm mass fraction x motion duration, one figure per mount
  offset (``validity_map_mount_<m>m.png``; rows: the lumped plants, columns: the controllers),
  coloured by how far the lumped prediction of the peak errors is from the truth in units of
  the tolerance (20 % or 1 mm / 1 mrad), the contour where it equals the tolerance, the
  paper's vehicle starred; and the open-loop error of the lumped structure
  (``validity_open_loop.png``).
* fault envelope: the largest loss survived per rotor and controller on a polar plot over
  the rotor azimuths (``fault_envelope_polar.png``), and survived or not for every rotor set
  and loss (``fault_envelope_grid.png``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.analysis.sweep_columns import (
    DURATION,
    LOSS,
    LUMPED_NAMES,
    MASS,
    MOUNT,
    ROTORS,
    axis_values,
    ok_rows,
    onset_of,
    pair_from_label,
    pair_name,
)
from aero_pin.analysis.sweep_validity import paper_row, validity_summary
from aero_pin.robot import AerialRobot
from aero_pin.sweep.points import pair_label


def _grid(rows, pair, label, mount, masses, durations):
    """(ratio, valid, text) grids; a cell where a run diverged gets the clip value."""
    ratio = np.full((len(masses), len(durations)), np.nan)
    valid = np.full(ratio.shape, np.nan)
    text = np.full(ratio.shape, "x", dtype=object)
    prefix = pair_label(pair)
    for r in ok_rows(rows):
        if r.get(MOUNT) != mount:
            continue
        i, j = masses.index(r[MASS]), durations.index(r[DURATION])
        v = r.get(f"{prefix}.{label}.valid")
        x = r.get(f"{prefix}.{label}.validity_ratio")
        valid[i, j] = np.nan if v is None else float(v)
        ratio[i, j] = x if x is not None else (0.01 if v else 100.0)
        truth_lost = r.get(f"{prefix}.multibody.complete") is False
        if x is None:
            text[i, j] = "both lost" if v else ("truth lost" if truth_lost else "lumped lost")
        else:
            text[i, j] = "ok" if v else f"{x:.2g}"
    return ratio, valid, text


def plot_validity_maps(rows: Sequence[dict], folder: Path, title: str) -> list[str]:
    """One heatmap figure per mount offset; returns the file names."""
    masses, durations = axis_values(rows, MASS), axis_values(rows, DURATION)
    pairs = [pair_from_label(p) for p in validity_summary(rows)["pairs"]]
    paper = paper_row(rows)
    names = []
    for mount in axis_values(rows, MOUNT):
        fig, axes = plt.subplots(
            2,
            len(pairs),
            figsize=(4.8 * len(pairs) + 1.5, 8.0),
            squeeze=False,
            layout="constrained",
        )
        for col, pair in enumerate(pairs):
            for row, label in enumerate(("arm-ignored", "pitch-exact")):
                ax = axes[row, col]
                ratio, valid, text = _grid(rows, pair, label, mount, masses, durations)
                image = ax.imshow(
                    np.log10(np.clip(ratio, 1e-2, 1e2)),
                    origin="lower",
                    cmap="RdYlGn_r",
                    vmin=-2,
                    vmax=2,
                    aspect="auto",
                )
                if min(ratio.shape) >= 2 and np.isfinite(ratio).all():
                    ax.contour(
                        np.log10(np.clip(ratio, 1e-2, 1e2)),
                        levels=[0.0],
                        colors="k",
                        linewidths=1.6,
                    )
                for i in range(len(masses)):
                    for j in range(len(durations)):
                        ax.text(j, i + 0.25, text[i, j], ha="center", va="center", fontsize=7)
                if paper is not None and paper.get(MOUNT) == mount:
                    ax.plot(
                        durations.index(paper[DURATION]),
                        masses.index(paper[MASS]),
                        "*",
                        ms=16,
                        mfc="none",
                        mec="b",
                        mew=1.6,
                    )
                    ax.annotate(
                        "paper",
                        (durations.index(paper[DURATION]), masses.index(paper[MASS]) - 0.3),
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="b",
                    )
                ax.set_xticks(range(len(durations)), [f"{d:g}" for d in durations])
                ax.set_yticks(range(len(masses)), [f"{100 * m:.3g}" for m in masses])
                ax.set_xlabel("arm motion duration [s]")
                ax.set_ylabel("arm mass / total mass [%]")
                ax.set_title(f"{pair_name(pair)}\n{LUMPED_NAMES[label]}", fontsize=9)
        fig.colorbar(
            image, ax=axes, shrink=0.6, label="log10(|lumped - truth| / tolerance), peak errors"
        )
        fig.suptitle(
            f"{title}: mount {mount:g} m below the CoM\nblack contour: the lumped "
            "peak errors within 20 % (or 1 mm / 1 mrad) of multibody; star: the "
            "paper's vehicle; 'lost': a run left the flight envelope",
            fontsize=9,
        )
        name = f"validity_map_mount_{mount:g}m.png"
        save_figure(fig, folder / name)
        names.append(name)
    return names


def plot_open_loop(rows: Sequence[dict], folder: Path, title: str) -> str:
    """The open-loop error of the lumped structure over mass fraction x duration, per mount."""
    masses, durations, mounts = (
        axis_values(rows, MASS),
        axis_values(rows, DURATION),
        axis_values(rows, MOUNT),
    )
    quantities = (
        ("ol.pitch_moment_peak_n_m", "pitch moment the arm-ignored model misses [N m]"),
        ("ol.force_peak_n", "force no pitch-only term carries [N]"),
    )
    fig, axes = plt.subplots(2, len(mounts), figsize=(3.6 * len(mounts) + 1, 6.6), squeeze=False)
    for col, mount in enumerate(mounts):
        for row, (column, label) in enumerate(quantities):
            grid = np.full((len(masses), len(durations)), np.nan)
            for r in ok_rows(rows):
                if r.get(MOUNT) == mount and r.get(column) is not None:
                    grid[masses.index(r[MASS]), durations.index(r[DURATION])] = r[column]
            ax = axes[row, col]
            image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
            fig.colorbar(image, ax=ax, shrink=0.8)
            ax.set_xticks(range(len(durations)), [f"{d:g}" for d in durations])
            ax.set_yticks(range(len(masses)), [f"{100 * m:.3g}" for m in masses])
            ax.set_xlabel("arm motion duration [s]")
            ax.set_ylabel("arm mass / total [%]")
            ax.set_title(f"mount {mount:g} m: {label}", fontsize=8)
    fig.suptitle(
        f"{title}: open loop, airframe held level (peak over the motion +- 1 s)", fontsize=10
    )
    fig.tight_layout()
    name = "validity_open_loop.png"
    save_figure(fig, folder / name)
    return name


def plot_envelope(
    rows: Sequence[dict], summary: dict, folder: Path, title: str, robot: AerialRobot | None
) -> list[str]:
    """The polar plot of the largest loss survived per rotor, and the survival grid."""
    singles = summary["single_rotors"]
    n_rotors = 6 if robot is None else len(robot.sidecar.rotors)
    if robot is not None:
        azimuth = {
            str(k + 1): math.atan2(p[1], p[0]) for k, p in enumerate(robot.rotor_positions_m)
        }
    else:
        azimuth = {str(k + 1): math.pi + k * math.pi / 3 for k in range(n_rotors)}
    fig = plt.figure(figsize=(6.4, 6.4))
    ax = fig.add_subplot(projection="polar")
    styles = ["-", "--", ":", "-."]
    for i, (pair, by_onset) in enumerate(summary["pairs"].items()):
        for j, (onset, entry) in enumerate(by_onset.items()):
            largest = entry["largest_loss_survived"]
            shown = [s for s in singles if s in largest]
            if not shown:
                continue
            theta = [azimuth[s] for s in shown] + [azimuth[shown[0]]]
            radius = [100 * (largest[s] or 0.0) for s in shown]
            radius.append(radius[0])
            ax.plot(
                theta,
                radius,
                styles[j % 4],
                marker="o",
                color=f"C{i}",
                label=f"{pair_name(pair)}, onset {onset} s",
            )
    physical = summary.get("physical")
    if physical is not None:
        shown = [s for s in singles if s in physical["per_rotor"]]
        tilted = (physical.get("tilted") or {}).get("per_rotor")
        for limits, key, style, what in (
            (physical["per_rotor"], "interior_hover", "--", "the vehicle: interior hover"),
            (physical["per_rotor"], "least_norm", ":", "the vehicle: least-norm allocation"),
            (tilted, "interior_hover", "-.", "the vehicle, tilted: interior hover"),
        ):
            if limits is None:
                continue
            radius = [100 * (limits[s][key] or 0.0) for s in shown]
            if shown:
                theta = [azimuth[s] for s in shown] + [azimuth[shown[0]]]
                ax.plot(theta, radius + radius[:1], style, color="k", lw=1.2, label=what)
    ax.set_thetagrids(
        [math.degrees(azimuth[s]) % 360 for s in singles],
        [f"rotor {s}" for s in singles],
        fontsize=8,
    )
    ax.set_rlim(0, 100)
    ax.set_theta_zero_location("N")  # body +x (forward) up
    ax.set_theta_direction(1)
    ax.set_title(
        f"{title}\nlargest loss of effectiveness survived [%] per rotor "
        "(azimuth in the body frame, +x up)",
        fontsize=9,
    )
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.28), fontsize=8)
    fig.tight_layout()
    names = [save_figure(fig, folder / "fault_envelope_polar.png").name]
    sets, losses = axis_values(rows, ROTORS), axis_values(rows, LOSS)
    panels = [(p, o) for p in summary["pairs"] for o in summary["pairs"][p]]
    if not panels:  # no point completed: nothing to grid
        return names
    fig, axes = plt.subplots(
        1, len(panels), figsize=(3.4 * len(panels) + 1, 0.35 * len(sets) + 2), squeeze=False
    )
    for ax, (pair, onset) in zip(axes[0], panels, strict=True):
        grid = np.full((len(sets), len(losses)), np.nan)
        for r in ok_rows(rows):
            if f"{onset_of(r, summary['default_onset_s']):g}" == onset:
                value = r.get(f"{pair_label(pair)}.survived")
                grid[sets.index(r[ROTORS]), losses.index(r[LOSS])] = float(value)
        ax.imshow(grid, origin="lower", aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
        ax.set_xticks(range(len(losses)), [f"{100 * x:.0f}" for x in losses], fontsize=7)
        ax.set_yticks(range(len(sets)), sets, fontsize=7)
        ax.set_xlabel("loss of effectiveness [%]")
        ax.set_ylabel("rotor(s)")
        ax.set_title(f"{pair_name(pair)}, onset {onset} s", fontsize=8)
    fig.suptitle(f"{title}: survived (green) or not (red)", fontsize=10)
    fig.tight_layout()
    names.append(save_figure(fig, folder / "fault_envelope_grid.png").name)
    return names
