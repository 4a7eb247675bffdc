"""The validity map's headline: where the lumped model is good enough, from the sweep table.

:func:`validity_summary` reads the numbers (per pair and lumped plant: valid points, the
largest arm mass fraction up to which every point is valid, by motion duration; the paper's
vehicle); :func:`validity_text` says them in words. Figures: :mod:`aero_pin.analysis.sweep_figures`.
"""

from __future__ import annotations

from collections.abc import Sequence

from aero_pin.analysis.sweep_columns import (
    DURATION,
    LUMPED_NAMES,
    MASS,
    MOUNT,
    PAIR_NAMES,
    axis_values,
    millimetres,
    milliradians,
    ok_rows,
    pair_from_label,
    pair_name,
    percent,
)
from aero_pin.sweep.points import LUMPED_LABELS, pair_label


def paper_row(rows: Sequence[dict]) -> dict | None:
    """The point at the paper's vehicle and motion (the one with the paper's d_tau)."""
    return next(
        (r for r in ok_rows(rows) if r.get("ol.paper_dtau_pitch_rms_error_n_m") is not None), None
    )


def validity_boundary(rows: Sequence[dict], pair: str, label: str) -> dict:
    """Per (mount, duration): the largest mass fraction up to which every point is valid
    (None: not even the smallest), and the counts."""
    column = f"{pair_label(pair)}.{label}.valid"
    ratio_column = f"{pair_label(pair)}.{label}.validity_ratio"
    out: dict = {"valid": 0, "points": 0, "both_lost": 0, "boundary": {}}
    for mount in axis_values(rows, MOUNT) or [None]:
        for duration in axis_values(rows, DURATION) or [None]:
            cells = sorted(
                (
                    r
                    for r in ok_rows(rows)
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
    durations = axis_values(rows, DURATION)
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
            for m in axis_values(rows, MASS):
                cells = [
                    r[column] for r in ok_rows(rows) if r[MASS] == m and r.get(column) is not None
                ]
                by_mass[m] = (sum(bool(c) for c in cells), len(cells))
            entry[label] = {
                "valid": b["valid"],
                "points": b["points"],
                "valid_because_both_lost": b["both_lost"],
                "valid_by_mass_fraction": by_mass,
                "mass_fraction_valid_up_to_by_duration_s": per_duration,
            }
        prefix = pair_label(pair)
        lost = [r for r in ok_rows(rows) if r.get(f"{prefix}.multibody.complete") is False]
        entry["truth_lost"] = {
            "points": len(lost),
            "smallest_mass_fraction": min((r[MASS] for r in lost), default=None),
            "lumped_also_lost": sum(r.get(f"{prefix}.arm-ignored.complete") is False for r in lost),
        }
        summary["pairs"][pair] = entry
    paper = paper_row(rows)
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


def validity_text(summary: dict) -> str:
    """Where the lumped model is good enough and where it is not, in words."""
    sentences = []
    for label_key, entry in summary["pairs"].items():
        pair = pair_from_label(label_key)
        parts = []
        for label in ("arm-ignored", "pitch-exact"):
            e = entry[label]
            by_mass = e["valid_by_mass_fraction"]
            if not by_mass:
                continue
            shares = ", ".join(f"{percent(m)}: {k}/{n}" for m, (k, n) in by_mass.items())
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
                    f"{d:g} s: {'none' if f is None else percent(f)}" for d, f in by_d.items()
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
                f"mass fraction of {percent(lost['smallest_mass_fraction'])}), where the "
                f"arm-ignored plant still flies at {lost['points'] - lost['lumped_also_lost']}"
            )
        sentences.append(f"With {pair_name(pair)}, " + "; ".join(parts) + ".")
    paper = summary.get("paper_point")
    if paper is not None:
        ol = paper["open_loop"]
        words = []
        for label_key, cl in paper["closed_loop"].items():
            pair = pair_from_label(label_key)
            verdicts = ", ".join(
                f"{LUMPED_NAMES[label]} {'valid' if cl[label]['valid'] else 'not valid'} "
                f"(peak position gap {millimetres(cl[label]['gap_peak_position_m'])}, attitude "
                f"{milliradians(cl[label]['gap_peak_attitude_rad'])})"
                for label in LUMPED_LABELS
                if cl[label]["valid"] is not None
            )
            words.append(
                f"with {pair_name(pair)} (truth: peak position error "
                f"{millimetres(cl['truth_peak_position_error_m'])}, attitude "
                f"{milliradians(cl['truth_peak_attitude_error_rad'])}): {verdicts}"
            )
        sentences.append(
            f"At the paper's vehicle (arm {percent(ol.get('arm_mass_fraction'))} of the mass, "
            f"{paper['duration_s']:g} s motion, mount {paper['mount_m']:g} m) the exact pitch "
            f"moment the lumped structure must stand for peaks at "
            f"{ol['pitch_moment_peak_n_m']:.3f} N m (range {ol['pitch_moment_range_n_m']:.3f} "
            f"N m), the paper's d_tau misses it by {ol['paper_dtau_pitch_rms_error_n_m']:.3f} "
            f"N m RMS and no pitch-only term carries the {ol['force_peak_n']:.3f} N of force "
            "the arm puts on the other axes; in closed loop " + "; ".join(words) + "."
        )
    return "\n\n".join(sentences)  # a paragraph each: per controller, the paper's point
