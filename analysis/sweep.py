"""``aero-pin sweep``: run a sweep spec on Dask, write its table, its figures and a report.

``aero-pin sweep SPEC.toml|validity-map|fault-envelope --out DIR [--workers N | --scheduler
tcp://HOST:PORT]`` runs (or resumes) the sweep (:mod:`aero_pin.sweep`) and writes, beside
``DIR/points/`` and the table (``sweep.csv``, ``sweep.json``), the study's figures and
``DIR/report.md`` (the headline in words, every number read from the table).

* ``validity-map``: heatmaps over arm mass fraction x motion duration, one figure per mount
  offset (``validity_map_mount_<m>m.png``; rows: the lumped plants, columns: the controllers),
  coloured by how far the lumped prediction of the peak errors is from the truth in units of
  the tolerance (20 % or 1 mm / 1 mrad), the contour where it equals the tolerance, the
  paper's vehicle starred; and the open-loop error of the lumped structure
  (``validity_open_loop.png``).
* ``fault-envelope``: the largest loss survived per rotor and controller on a polar plot over
  the rotor azimuths (``fault_envelope_polar.png``), survived or not for every rotor set and
  loss (``fault_envelope_grid.png``), and the alternating-spin hexarotor's known result (full
  attitude control is lost with one rotor gone, :func:`aero_pin.testing.check_single_rotor_loss`)
  checked against what the envelope shows.

:func:`coarse_sweeps_section` runs the coarse versions of both for the main job and returns
its report section; :func:`sweep_throughput` measures points per second for ``aero-pin bench``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shutil
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from aero_pin import __version__
from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.cli import Command
from aero_pin.io import atomic_write_text
from aero_pin.robot import AerialRobot
from aero_pin.robot.source import RobotSource, robot_from_source
from aero_pin.sweep import SweepSpec, load_sweep, parse_sweep, run_sweep
from aero_pin.sweep.points import LUMPED_LABELS, pair_label
from aero_pin.sweep.runner import EXIT_MISSING, SweepOutcome, local_client
from aero_pin.sweep.spec import pair_text

MASS = "robot.arm.mass_fraction"
DURATION = "scenario.arm_motion.duration_s"
MOUNT = "robot.arm.mount_below_com_m"
ROTORS, LOSS, ONSET = "fault.rotors", "fault.loss_fraction", "fault.onset_s"
PAIR_NAMES = {"nftsmc + fto": "NFTSMC + FTO", "smc + none": "SMC (no observer)"}
LUMPED_NAMES = {
    "arm-ignored": "arm ignored (mass at the CoM)",
    "pitch-exact": "exact pitch moment of the planned motion",
    "paper-dtau": "the paper's d_tau",
}


def _pair_name(pair: str) -> str:
    return PAIR_NAMES.get(pair, pair)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.3g} %"


def _mm(x: float | None) -> str:
    return "-" if x is None else f"{1e3 * x:.3g} mm"


def _mrad(x: float | None) -> str:
    return "-" if x is None else f"{1e3 * x:.3g} mrad"


def _values(rows: Sequence[dict], name: str) -> list:
    return sorted({r[name] for r in rows if r.get(name) is not None})


def _ok(rows: Sequence[dict]) -> list[dict]:
    return [r for r in rows if r["status"] == "ok"]


# -- validity map ----------------------------------------------------------------------------


def _paper_row(rows: Sequence[dict]) -> dict | None:
    """The point at the paper's vehicle and motion (the one with the paper's d_tau)."""
    return next(
        (r for r in _ok(rows) if r.get("ol.paper_dtau_pitch_rms_error_n_m") is not None), None
    )


def validity_boundary(rows: Sequence[dict], pair: str, label: str) -> dict:
    """Per (mount, duration): the largest mass fraction up to which every point is valid
    (None: not even the smallest), and the counts."""
    column = f"{pair_label(pair)}.{label}.valid"
    ratio_column = f"{pair_label(pair)}.{label}.validity_ratio"
    out: dict = {"valid": 0, "points": 0, "both_lost": 0, "boundary": {}}
    for mount in _values(rows, MOUNT) or [None]:
        for duration in _values(rows, DURATION) or [None]:
            cells = sorted(
                (
                    r
                    for r in _ok(rows)
                    if r.get(MOUNT) == mount
                    and r.get(DURATION) == duration
                    and r.get(column) is not None
                ),
                key=lambda r: r[MASS],
            )
            largest = None
            for r in cells:
                if not r[column]:
                    break
                largest = r[MASS]
            out["boundary"][f"{mount}|{duration}"] = largest
            out["points"] += len(cells)
            out["valid"] += sum(bool(r[column]) for r in cells)
            out["both_lost"] += sum(bool(r[column]) and r.get(ratio_column) is None for r in cells)
    return out


def validity_summary(rows: Sequence[dict]) -> dict:
    """The validity map's headline numbers, from the table."""
    pairs = sorted({c.split(".")[0] for r in rows for c in r if c.endswith(".multibody.complete")})
    pairs = [p for p in PAIR_NAMES if pair_label(p) in pairs] + [
        p for p in pairs if p not in {pair_label(q) for q in PAIR_NAMES}
    ]
    summary: dict = {
        "points": len(rows),
        "failed": sum(r["status"] != "ok" for r in rows),
        "pairs": {},
    }
    durations = _values(rows, DURATION)
    for pair in pairs:
        entry = {}
        for label in ("arm-ignored", "pitch-exact"):
            b = validity_boundary(rows, pair, label)
            per_duration = {}
            for d in durations:
                cells = [v for k, v in b["boundary"].items() if k.endswith(f"|{d}")]
                per_duration[d] = None if None in cells else min(cells, default=None)
            by_mass = {}
            column = f"{pair_label(pair)}.{label}.valid"
            for m in _values(rows, MASS):
                cells = [r[column] for r in _ok(rows) if r[MASS] == m and r.get(column) is not None]
                by_mass[m] = (sum(bool(c) for c in cells), len(cells))
            entry[label] = {
                "valid": b["valid"],
                "points": b["points"],
                "valid_because_both_lost": b["both_lost"],
                "valid_by_mass_fraction": by_mass,
                "mass_fraction_valid_up_to_by_duration_s": per_duration,
            }
        prefix = pair_label(pair)
        lost = [r for r in _ok(rows) if r.get(f"{prefix}.multibody.complete") is False]
        entry["truth_lost"] = {
            "points": len(lost),
            "smallest_mass_fraction": min((r[MASS] for r in lost), default=None),
            "lumped_also_lost": sum(r.get(f"{prefix}.arm-ignored.complete") is False for r in lost),
        }
        summary["pairs"][pair] = entry
    paper = _paper_row(rows)
    if paper is not None:
        summary["paper_point"] = {
            "mass_fraction": paper[MASS] if MASS in paper else paper.get("ol.arm_mass_fraction"),
            "duration_s": paper.get(DURATION),
            "mount_m": paper.get(MOUNT),
            "open_loop": {k[3:]: v for k, v in paper.items() if k.startswith("ol.")},
            "closed_loop": {
                pair: {
                    label: {
                        "valid": paper.get(f"{pair_label(pair)}.{label}.valid"),
                        "gap_peak_position_m": paper.get(
                            f"{pair_label(pair)}.{label}.gap_peak_position_m"
                        ),
                        "gap_peak_attitude_rad": paper.get(
                            f"{pair_label(pair)}.{label}.gap_peak_attitude_rad"
                        ),
                    }
                    for label in LUMPED_LABELS
                }
                | {
                    "truth_peak_position_error_m": paper.get(
                        f"{pair_label(pair)}.multibody.peak_position_error_m"
                    ),
                    "truth_peak_attitude_error_rad": paper.get(
                        f"{pair_label(pair)}.multibody.peak_attitude_error_rad"
                    ),
                }
                for pair in pairs
            },
        }
    return summary


def _pair_from_label(label: str) -> str:
    return next((p for p in PAIR_NAMES if pair_label(p) == label), label)


def validity_text(summary: dict) -> str:
    """Where the lumped model is good enough and where it is not, in words."""
    sentences = []
    for label_key, entry in summary["pairs"].items():
        pair = _pair_from_label(label_key)
        parts = []
        for label in ("arm-ignored", "pitch-exact"):
            e = entry[label]
            by_mass = e["valid_by_mass_fraction"]
            if not by_mass:
                continue
            shares = ", ".join(f"{_pct(m)}: {k}/{n}" for m, (k, n) in by_mass.items())
            lost = e["valid_because_both_lost"]
            both = f" ({lost} of them where truth and model both lose control)" if lost else ""
            text = (
                f"the {LUMPED_NAMES[label]} model is within tolerance at {e['valid']} of "
                f"{e['points']} points{both}; by arm mass fraction (valid of the motion "
                f"duration x mount cells): {shares}"
            )
            by_d = e["mass_fraction_valid_up_to_by_duration_s"]
            if any(f is not None for f in by_d.values()):
                spans = ", ".join(
                    f"{d:g} s: {'none' if f is None else _pct(f)}" for d, f in by_d.items()
                )
                text += (
                    f"; the largest mass fraction up to which it holds at every mount "
                    f"offset, by motion duration: {spans}"
                )
            parts.append(text)
        lost = entry["truth_lost"]
        if lost["points"]:
            parts.append(
                f"the multibody truth loses control at {lost['points']} points (from an arm "
                f"mass fraction of {_pct(lost['smallest_mass_fraction'])}), where the "
                f"arm-ignored plant still flies at {lost['points'] - lost['lumped_also_lost']}"
            )
        sentences.append(f"With {_pair_name(pair)}, " + "; ".join(parts) + ".")
    paper = summary.get("paper_point")
    if paper is not None:
        ol = paper["open_loop"]
        words = []
        for label_key, cl in paper["closed_loop"].items():
            pair = _pair_from_label(label_key)
            verdicts = ", ".join(
                f"{LUMPED_NAMES[label]} {'valid' if cl[label]['valid'] else 'not valid'} "
                f"(peak position gap {_mm(cl[label]['gap_peak_position_m'])}, attitude "
                f"{_mrad(cl[label]['gap_peak_attitude_rad'])})"
                for label in LUMPED_LABELS
                if cl[label]["valid"] is not None
            )
            words.append(
                f"with {_pair_name(pair)} (truth: peak position error "
                f"{_mm(cl['truth_peak_position_error_m'])}, attitude "
                f"{_mrad(cl['truth_peak_attitude_error_rad'])}): {verdicts}"
            )
        sentences.append(
            f"At the paper's vehicle (arm {_pct(ol.get('arm_mass_fraction'))} of the mass, "
            f"{paper['duration_s']:g} s motion, mount {paper['mount_m']:g} m) the exact pitch "
            f"moment the lumped structure must stand for peaks at "
            f"{ol['pitch_moment_peak_n_m']:.3f} N m (range {ol['pitch_moment_range_n_m']:.3f} "
            f"N m), the paper's d_tau misses it by {ol['paper_dtau_pitch_rms_error_n_m']:.3f} "
            f"N m RMS and no pitch-only term carries the {ol['force_peak_n']:.3f} N of force "
            "the arm puts on the other axes; in closed loop " + "; ".join(words) + "."
        )
    return " ".join(sentences)


def _grid(rows, pair, label, mount, masses, durations):
    """(ratio, valid, text) grids; a cell where a run diverged gets the clip value."""
    ratio = np.full((len(masses), len(durations)), np.nan)
    valid = np.full(ratio.shape, np.nan)
    text = np.full(ratio.shape, "x", dtype=object)
    prefix = pair_label(pair)
    for r in _ok(rows):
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
    masses, durations = _values(rows, MASS), _values(rows, DURATION)
    pairs = [_pair_from_label(p) for p in validity_summary(rows)["pairs"]]
    paper = _paper_row(rows)
    names = []
    for mount in _values(rows, MOUNT):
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
                ax.set_title(f"{_pair_name(pair)}\n{LUMPED_NAMES[label]}", fontsize=9)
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
    masses, durations, mounts = _values(rows, MASS), _values(rows, DURATION), _values(rows, MOUNT)
    quantities = (
        ("ol.pitch_moment_peak_n_m", "pitch moment the arm-ignored model misses [N m]"),
        ("ol.force_peak_n", "force no pitch-only term carries [N]"),
    )
    fig, axes = plt.subplots(2, len(mounts), figsize=(3.6 * len(mounts) + 1, 6.6), squeeze=False)
    for col, mount in enumerate(mounts):
        for row, (column, label) in enumerate(quantities):
            grid = np.full((len(masses), len(durations)), np.nan)
            for r in _ok(rows):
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


# -- fault envelope --------------------------------------------------------------------------


def _onset_of(row: dict, default: float | None) -> float | None:
    return row.get(ONSET, default)


def envelope_summary(
    rows: Sequence[dict], robot: AerialRobot | None = None, default_onset: float | None = None
) -> dict:
    """Largest loss survived per rotor, controller and onset, and the known-result check
    (``default_onset``: the onset when it is not an axis)."""
    pairs = [p for p in PAIR_NAMES if any(f"{pair_label(p)}.survived" in r for r in rows)]
    onsets = _values(rows, ONSET) or [default_onset]
    singles = [s for s in _values(rows, ROTORS) if "+" not in s]
    sets = _values(rows, ROTORS)
    out: dict = {
        "points": len(rows),
        "failed": sum(r["status"] != "ok" for r in rows),
        "onsets_s": onsets,
        "default_onset_s": default_onset,
        "pairs": {},
    }
    for pair in pairs:
        column = f"{pair_label(pair)}.survived"
        by_onset = {}
        for onset in onsets:
            largest = {}
            full_loss = {}
            for rotor_set in sets:
                cells = sorted(
                    (
                        r
                        for r in _ok(rows)
                        if r[ROTORS] == rotor_set and _onset_of(r, default_onset) == onset
                    ),
                    key=lambda r: r[LOSS],
                )
                best = None
                for r in cells:
                    if not r[column]:
                        break
                    best = r[LOSS]
                largest[rotor_set] = best
                total = [r for r in cells if r[LOSS] == 1.0]
                if total:
                    full_loss[rotor_set] = {
                        "survived": total[0][column],
                        "reason": total[0].get(f"{pair_label(pair)}.reason"),
                        "final_yaw_rate_rad_s": total[0].get(
                            f"{pair_label(pair)}.final_yaw_rate_rad_s"
                        ),
                    }
            by_onset[f"{onset:g}"] = {"largest_loss_survived": largest, "total_loss": full_loss}
        out["pairs"][pair] = by_onset
    out["single_rotors"] = singles
    if robot is not None:
        from aero_pin.testing import check_single_rotor_loss

        check = check_single_rotor_loss(robot)
        fatal = set(check.details["fatal"])
        names = list(check.details["per_rotor"])
        out["known_result"] = {
            "check": "single_rotor_loss",
            "message": check.message,
            "fatal_rotors": sorted(fatal),
        }
        agree, disagree = [], []
        for pair, by_onset in out["pairs"].items():
            for onset, entry in by_onset.items():
                for rotor_set, total in entry["total_loss"].items():
                    if "+" in rotor_set:
                        continue
                    name = names[int(rotor_set) - 1]
                    expected_lost = name in fatal
                    (agree if expected_lost == (not total["survived"]) else disagree).append(
                        f"{pair}@{onset}:rotor {rotor_set}"
                    )
        out["known_result"]["agree"] = len(agree)
        out["known_result"]["disagree"] = disagree
    return out


def envelope_text(summary: dict) -> str:
    """The fault envelope's headline in words."""
    sentences = []
    for pair, by_onset in summary["pairs"].items():
        for onset, entry in by_onset.items():
            single = {k: v for k, v in entry["largest_loss_survived"].items() if "+" not in k}
            double = {k: v for k, v in entry["largest_loss_survived"].items() if "+" in k}
            if not single:
                continue
            worst = min(single, key=lambda k: -1 if single[k] is None else single[k])
            best = max(single, key=lambda k: -1 if single[k] is None else single[k])
            text = (
                f"{_pair_name(pair)}, onset at {onset} s: the largest single-rotor loss survived "
                f"(every smaller loss survived too) is {_pct(single[best])} (rotor {best}) at "
                f"best and {_pct(single[worst])} (rotor {worst}) at worst"
            )
            if double:
                lo = min(double.values(), key=lambda v: -1 if v is None else v)
                text += f"; for two rotors at once at worst {_pct(lo)}"
            total = {k: v for k, v in entry["total_loss"].items() if "+" not in k}
            lost = [v for v in total.values() if not v["survived"]]
            if lost:
                rates = [
                    v["final_yaw_rate_rad_s"] for v in lost if v["final_yaw_rate_rad_s"] is not None
                ]
                first = (lost[0]["reason"] or "").split(";")[0].split(" (")[0]
                text += (
                    f"; with one rotor completely gone it is lost in {len(lost)} of "
                    f"{len(total)} cases (e.g. {first})"
                )
                if rates:
                    text += (
                        f", yawing at {min(rates):.2g}-{max(rates):.2g} rad/s at the end of the run"
                    )
            sentences.append(text + ".")
    known = summary.get("known_result")
    if known is not None:
        total = known["agree"] + len(known["disagree"])
        if not known["fatal_rotors"]:
            expected = "the allocation check finds every single-rotor loss survivable"
        else:
            expected = (
                f"the allocation check finds full attitude control at hover lost with "
                f"{len(known['fatal_rotors'])} of the rotors gone (the known result for "
                "alternating-spin hexarotors)"
            )
        verdict = (
            "the envelope agrees at every total single-rotor loss"
            if not known["disagree"]
            else f"the envelope disagrees at {len(known['disagree'])} of {total} total "
            f"single-rotor losses ({', '.join(known['disagree'][:4])})"
        )
        sentences.append(
            f"Known result: {expected}; {verdict} ({known['agree']} of {total} "
            "controller/onset/rotor cases)."
        )
    return " ".join(sentences)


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
                label=f"{_pair_name(pair)}, onset {onset} s",
            )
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
    sets, losses = _values(rows, ROTORS), _values(rows, LOSS)
    panels = [(p, o) for p in summary["pairs"] for o in summary["pairs"][p]]
    fig, axes = plt.subplots(
        1, len(panels), figsize=(3.4 * len(panels) + 1, 0.35 * len(sets) + 2), squeeze=False
    )
    for ax, (pair, onset) in zip(axes[0], panels, strict=True):
        grid = np.full((len(sets), len(losses)), np.nan)
        for r in _ok(rows):
            if f"{_onset_of(r, summary['default_onset_s']):g}" == onset:
                value = r.get(f"{pair_label(pair)}.survived")
                grid[sets.index(r[ROTORS]), losses.index(r[LOSS])] = float(value)
        ax.imshow(grid, origin="lower", aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
        ax.set_xticks(range(len(losses)), [f"{100 * x:.0f}" for x in losses], fontsize=7)
        ax.set_yticks(range(len(sets)), sets, fontsize=7)
        ax.set_xlabel("loss of effectiveness [%]")
        ax.set_ylabel("rotor(s)")
        ax.set_title(f"{_pair_name(pair)}, onset {onset} s", fontsize=8)
    fig.suptitle(f"{title}: survived (green) or not (red)", fontsize=10)
    fig.tight_layout()
    names.append(save_figure(fig, folder / "fault_envelope_grid.png").name)
    return names


# -- the command ------------------------------------------------------------------------------


def _robot_of(sweep: SweepSpec) -> AerialRobot:
    return robot_from_source(sweep.robot)


def write_study_outputs(sweep: SweepSpec, outcome, folder: Path) -> tuple[str, dict, list[str]]:
    """Figures and ``report.md`` of a finished sweep; returns (headline, summary, figures)."""
    rows = outcome.rows
    if sweep.kind == "validity-map":
        summary = validity_summary(rows)
        headline = validity_text(summary)
        figures = plot_validity_maps(rows, folder, sweep.name) + [
            plot_open_loop(rows, folder, sweep.name)
        ]
    elif sweep.kind == "fault-envelope":
        robot = _robot_of(sweep)
        summary = envelope_summary(rows, robot, sweep.fixed.get(ONSET))
        headline = envelope_text(summary)
        figures = plot_envelope(rows, summary, folder, sweep.name, robot)
    else:
        summary = {"points": len(rows), "failed": sum(r["status"] != "ok" for r in rows)}
        headline = f"{summary['points']} points, {summary['failed']} failed."
        figures = []
    failed = [f"- point {i}: {reason}" for i, reason in outcome.failed[:20]]
    text = f"""# {sweep.name}

{sweep.description}

Generated by `aero-pin sweep` (aero_pin {__version__}): {outcome.n_points} points
({outcome.reused} reused from `points/`, {outcome.computed} computed), {len(outcome.failed)}
failed. The table is `sweep.csv` / `sweep.json` (one row per point: every axis value and
metric, units in the column names); each point's record is in `points/`; the spec is
`sweep.toml`.

**Headline.** {headline}

{chr(10).join(f"![{n}]({n})" for n in figures)}
"""
    if failed:
        text += "\nFailed points (the rest completed):\n\n" + "\n".join(failed) + "\n"
    atomic_write_text(folder / "report.md", text)
    return headline, summary, figures


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "spec",
        help="a sweep spec .toml, or a shipped study: validity-map, "
        "fault-envelope (and their -coarse versions)",
    )
    parser.add_argument("--out", required=True, type=Path, help="the sweep folder (resumable)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: one per core; 0: in this process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on an existing Dask scheduler",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _run(args: argparse.Namespace) -> int:
    sweep = load_sweep(args.spec)
    if args.workers is not None and args.workers < 0:
        from aero_pin.exceptions import ConfigError

        raise ConfigError(f"--workers {args.workers}: need 0 or more")
    outcome = run_sweep(
        sweep,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        log=lambda m: print(f"aero-pin sweep: {m}", file=sys.stderr),
    )
    if not outcome.complete:
        example = next(iter(outcome.missing.values()))
        print(
            f"aero-pin sweep: {len(outcome.missing)} point(s) could not be computed (e.g. "
            f"{example}); the others are stored: rerun the same command to finish",
            file=sys.stderr,
        )
        return EXIT_MISSING
    headline, _, _ = write_study_outputs(sweep, outcome, Path(args.out))
    print(
        f"{sweep.name}: {outcome.n_points} points ({outcome.reused} reused, {outcome.computed} "
        f"computed, {len(outcome.failed)} failed) in {outcome.wall_time_s:.1f} s; wrote "
        f"{args.out}/sweep.csv, sweep.json, report.md"
    )
    print(headline)
    return 0


def _command() -> Command:
    fields = {f.name for f in dataclasses.fields(Command)}
    # the sweep folder is its own transaction (every point is written atomically and kept on
    # Ctrl-C, a rerun resumes), so it is not swapped into place as a whole
    extra = {"writes_folder": False} if "writes_folder" in fields else {}
    return Command(
        name="sweep",
        help="run a sweep (validity-map, fault-envelope or a spec .toml) on Dask, resumably",
        add_arguments=_add_arguments,
        run=_run,
        **extra,
    )


COMMAND = _command()


# -- for the main job and the benchmark -------------------------------------------------------


COARSE_SWEEPS = ("validity-map-coarse", "fault-envelope-coarse")
"""The coarse sweeps of the main job, in the report's order."""


def run_coarse_sweeps(
    out_dir: str | Path,
    robot: AerialRobot | None = None,
    workers: int | None = None,
    client=None,
) -> list[tuple[SweepSpec, SweepOutcome]]:
    """Compute :data:`COARSE_SWEEPS` into ``out_dir/sweeps/<name>/`` (points and tables, no
    figures): ``(sweep, outcome)`` each; raises RuntimeError if a point is missing.

    The validity map generates the toolkit's arm for every point, so it always maps the
    default hexarotor; the fault envelope flies ``robot`` (default: the toolkit's hexarotor).
    ``workers``: local worker processes (default one per core; 0: in this process);
    ``client``: an existing ``distributed.Client`` to run on instead (left open). Nothing
    here draws, so it may run in a thread beside the figures of other studies.
    """
    studies = [load_sweep(name) for name in COARSE_SWEEPS]
    if robot is not None:
        studies[1] = dataclasses.replace(studies[1], robot=RobotSource.of(robot))
    done = []
    with ExitStack() as stack:
        if client is None:  # a local cluster of its own (None again for workers = 0)
            client = stack.enter_context(local_client(workers))
        for sweep in studies:
            outcome = run_sweep(
                sweep,
                Path(out_dir) / "sweeps" / sweep.name,
                workers=0 if client is None else None,
                client=client,
                progress=False,
            )
            if not outcome.complete:
                raise RuntimeError(f"sweep {sweep.name}: points missing: {outcome.missing}")
            done.append((sweep, outcome))
    return done


def coarse_sweeps_section(
    out_dir: str | Path,
    robot: AerialRobot | None = None,
    progress: Callable[[str], None] = print,
    workers: int | None = None,
    client=None,
    computed: list[tuple[SweepSpec, SweepOutcome]] | None = None,
) -> tuple[str, dict]:
    """The coarse sweeps' figures, report section (Markdown; figure paths relative to
    ``out_dir``) and summary, from :func:`run_coarse_sweeps` (its arguments), or from what
    it returned (``computed``)."""
    out_dir = Path(out_dir)
    if computed is None:
        progress(f"sweeps {', '.join(COARSE_SWEEPS)} ...")
        computed = run_coarse_sweeps(out_dir, robot, workers, client)
    parts, summary = [], {}
    for sweep, outcome in computed:
        folder = out_dir / "sweeps" / sweep.name
        headline, numbers, figures = write_study_outputs(sweep, outcome, folder)
        summary[sweep.name] = numbers | {"wall_time_s": outcome.wall_time_s}
        rel = folder.relative_to(out_dir)
        images = "\n".join(f"![{n}]({rel.as_posix()}/{n})" for n in figures)
        parts.append((sweep, outcome, headline, images, rel))
        progress(
            f"sweep {sweep.name}: {outcome.n_points} points, done "
            f"{outcome.wall_time_s:.1f} s after it started"
        )
    (vm, vm_out, vm_text, vm_images, vm_rel), (fe, fe_out, fe_text, fe_images, fe_rel) = parts
    robot_note = (
        ""
        if robot is None or robot.source == "default"
        else (
            f" The validity map generates the toolkit's arm at every point, so it maps the default "
            f"hexarotor; the fault envelope flies {robot.name}."
        )
    )
    text = f"""## 5. Sweeps: where the lumped model holds, how much rotor loss is survived

Coarse versions of the two shipped sweeps (`aero-pin sweep validity-map-coarse` and
`fault-envelope-coarse`; the full maps are `aero-pin sweep validity-map --out DIR` and
`aero-pin sweep fault-envelope --out DIR`), run on a local Dask cluster.{robot_note}

**Validity map** ({vm_out.n_points} points, arm mass fraction x arm motion duration at the
paper's mount offset, hover with the arm as the only disturbance; tables in
`{vm_rel.as_posix()}/`). A lumped plant is valid where its peak position and attitude errors
are within 20 % (or 1 mm / 1 mrad) of the multibody truth's under the same controller. {vm_text}

{vm_images}

**Fault envelope** ({fe_out.n_points} points: each single rotor, loss of effectiveness
0-100 %, onset in hover, multibody; tables in `{fe_rel.as_posix()}/`). Survived: the run
completes, position within 0.25 m, tilt within 0.35 rad, yaw within 0.5 rad, no working rotor
at a thrust limit for more than 0.5 s. {fe_text}

{fe_images}
"""
    return text, summary


def sweep_throughput(points: int = 6, workers: int = 1, duration_s: float = 1.0) -> float:
    """Points per second of a sweep of ``points`` multibody runs (``paper-exp1`` shortened to
    ``duration_s``, NFTSMC + FTO, one noise seed per point) on a local cluster of ``workers``
    processes, measured from submission to the last point (the cluster is started and warmed
    up first)."""
    doc = {
        "name": "throughput",
        "kind": "runs",
        "base": {"scenario": "paper-exp1", "plants": ["multibody"], "pairs": ["nftsmc + fto"]},
        "set": {"scenario.duration_s": float(duration_s)},
        "axes": [{"name": "seed", "values": list(range(points))}],
    }
    sweep = parse_sweep(tomllib.loads(_toml(doc)), "throughput")
    folder = Path(tempfile.mkdtemp(prefix="aero_pin_sweep_bench_"))
    try:
        with local_client(workers or None) as client:
            client.run(_warm_up)
            started = time.perf_counter()
            run_sweep(sweep, folder, client=client, progress=False)
            return points / (time.perf_counter() - started)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _warm_up() -> None:
    """Import what a point runs and build the default robot once (on each worker)."""
    import aero_pin.plants.factory  # noqa: F401
    import aero_pin.sim.runner  # noqa: F401
    from aero_pin.sweep.points import _robot
    from aero_pin.sweep.spec import generated_robot  # noqa: F401

    del _robot


def _toml(doc: dict) -> str:
    import tomli_w

    return tomli_w.dumps(doc)


__all__ = [
    "COARSE_SWEEPS",
    "COMMAND",
    "coarse_sweeps_section",
    "pair_text",
    "run_coarse_sweeps",
    "sweep_throughput",
]
