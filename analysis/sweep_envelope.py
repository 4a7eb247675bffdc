"""The fault envelope's headline: the largest rotor loss survived, from the sweep table.

:func:`envelope_summary` reads the numbers (per pair and onset: the largest loss survived per
rotor set, the total losses; checked against the allocation's single-rotor-loss result,
:func:`aero_pin.testing.check_single_rotor_loss`; and beside them the vehicle's own limit,
:func:`physical_limit`); :func:`envelope_text` says them in words, ending with where the
controller stops short of the vehicle. Figures: :mod:`aero_pin.analysis.sweep_figures`.
"""

from __future__ import annotations

from collections.abc import Sequence

from aero_pin.analysis.sweep_columns import (
    LOSS,
    ONSET,
    PAIR_NAMES,
    ROTORS,
    axis_values,
    ok_rows,
    onset_of,
    pair_name,
    percent,
)
from aero_pin.robot import AerialRobot
from aero_pin.robot.hover_limit import hover_limit, tilted_hover_limit
from aero_pin.sweep.points import pair_label


def _rotor_entries(limit) -> dict:
    """Per rotor (1-based) the interior-hover and least-norm losses, and the worst rotor's."""
    worst = limit.worst_single()
    return {
        "per_rotor": {
            str(s.rotors[0] + 1): {
                "interior_hover": s.largest_loss,
                "least_norm": s.least_norm_loss,
                "survives_total_loss": s.survives_total_loss,
            }
            for s in limit.single
        },
        "worst_rotor": str(worst.rotors[0] + 1),
        "interior_hover": worst.largest_loss,
        "least_norm": worst.least_norm_loss,
    }


def physical_limit(robot: AerialRobot, pairs: bool = False) -> dict:
    """The airframe's own rotor-loss limit at a level hover
    (:func:`aero_pin.robot.hover_limit.hover_limit`): per rotor (1-based, as the envelope's
    rotor sets) the largest loss with an interior hover and the least-norm bound [0..1], the
    worst rotor's, and with ``pairs`` the worst pair's (two rotors losing the same fraction).
    On a vehicle whose rotors push sideways (rank 6: tilted rotors) ``tilted`` holds the same
    per rotor for a hover tilted to cancel that force (``lateral = "free"``), which a cascade
    that steers by tilting can use; None on any other vehicle, where the two are the same."""
    limit = hover_limit(robot, pairs=pairs)
    out: dict = {}
    if pairs and limit.pairs:
        pair = min(limit.pairs, key=lambda p: -1.0 if p.largest_loss is None else p.largest_loss)
        out["worst_pair"] = {
            "rotors": "+".join(str(k + 1) for k in pair.rotors),
            "interior_hover": pair.largest_loss,
            "least_norm": pair.least_norm_loss,
        }
    tilted = tilted_hover_limit(robot)
    entries = None if tilted is None else _rotor_entries(tilted)
    return out | _rotor_entries(limit) | {"tilted": entries}


def envelope_summary(
    rows: Sequence[dict], robot: AerialRobot | None = None, default_onset: float | None = None
) -> dict:
    """Largest loss survived per rotor, controller and onset, and the known-result check
    (``default_onset``: the onset when it is not an axis)."""
    pairs = [p for p in PAIR_NAMES if any(f"{pair_label(p)}.survived" in r for r in rows)]
    onsets = axis_values(rows, ONSET) or [default_onset]
    singles = [s for s in axis_values(rows, ROTORS) if "+" not in s]
    sets = axis_values(rows, ROTORS)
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
                        for r in ok_rows(rows)
                        if r[ROTORS] == rotor_set and onset_of(r, default_onset) == onset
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
            "rotors": len(names),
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
        out["physical"] = physical_limit(robot, pairs=any("+" in s for s in sets))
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
            head = f"{pair_name(pair)}, onset at {onset} s: "
            if single[best] is None:
                text = head + (
                    "no loss of any single rotor is survived, not even the smallest swept "
                    "(the vehicle is lost with every rotor set)"
                )
            else:
                at_worst = (
                    f"rotor {worst} survives none of the losses swept"
                    if single[worst] is None
                    else f"{percent(single[worst])} (rotor {worst}) at worst"
                )
                text = head + (
                    "the largest single-rotor loss survived (every smaller loss survived too) "
                    f"is {percent(single[best])} (rotor {best}) at best and {at_worst}"
                )
            if double:
                lo = min(double.values(), key=lambda v: -1 if v is None else v)
                text += "; for two rotors at once " + (
                    "some pair survives none" if lo is None else f"at worst {percent(lo)}"
                )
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
            fatal = known["fatal_rotors"]
            expected = (
                "the allocation check finds full attitude control at hover lost with any "
                f"one of the {len(fatal)} rotors gone"
                if len(fatal) == known["rotors"]
                else "the allocation check finds full attitude control at hover lost with "
                f"{', '.join(fatal)} gone"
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
    physical = summary.get("physical")
    if physical is not None:
        sentences.append(physical_text(summary, physical))
    return "\n\n".join(sentences)  # a paragraph each: per controller, the known result, the vehicle


def _worst_survived(entry: dict) -> float | None:
    single = [v for k, v in entry["largest_loss_survived"].items() if "+" not in k]
    return None if not single or any(v is None for v in single) else min(single)


def loss_limit_text(largest: float, survives_total: bool) -> str:
    """How much one rotor may lose with an interior hover left, to follow "loses":
    ``"up to 81.9 % of its thrust"``, ``"any fraction of its thrust short of all of it (with
    the rotor gone it has none)"`` or ``"any fraction of its thrust, all of it included"``."""
    if largest >= 1.0:
        return (
            "any fraction of its thrust, all of it included"
            if survives_total
            else "any fraction of its thrust short of all of it (with the rotor gone it has none)"
        )
    return f"up to {percent(largest)} of its thrust"


def physical_text(summary: dict, physical: dict) -> str:
    """Where each controller stops short of the vehicle: its worst single-rotor loss survived
    against the airframe's own limit (:func:`physical_limit`)."""
    interior, least_norm = physical["interior_hover"], physical["least_norm"]
    worst = physical["per_rotor"][physical["worst_rotor"]]
    loses = None if interior is None else loss_limit_text(interior, worst["survives_total_loss"])
    vehicle = (
        "The vehicle itself (rotor geometry and thrust limits, a level hover) has no interior "
        "hover even with every rotor healthy"
        if interior is None
        else "The vehicle itself (rotor geometry and thrust limits, a level hover) keeps an "
        f"interior hover with full attitude control when its worst rotor (rotor "
        f"{physical['worst_rotor']}) loses {loses}"
        "; a least-norm allocation that knows the loss stays within the thrust limits up to a "
        f"loss of {percent(least_norm)}"
    )
    tilted = physical.get("tilted")
    if interior is not None and tilted is not None and tilted["interior_hover"] is not None:
        worst_tilted = tilted["per_rotor"][tilted["worst_rotor"]]
        interior = tilted["interior_hover"]  # the hover a cascade that tilts can use
        vehicle += (
            "; tilted to cancel the side force its rotors make, it keeps one when its worst "
            f"rotor (rotor {tilted['worst_rotor']}) loses "
            + loss_limit_text(interior, worst_tilted["survives_total_loss"])
        )
    gaps = []
    for pair, by_onset in summary["pairs"].items():
        for onset, entry in by_onset.items():
            worst = _worst_survived(entry)
            if interior is None:
                continue
            if worst is None:
                gaps.append(f"{pair_name(pair)} (onset {onset} s) survives none of the losses")
                continue
            gaps.append(
                f"{pair_name(pair)} (onset {onset} s) survives {percent(worst)} at worst of the "
                f"losses swept, {100 * (interior - worst):.3g} points short of the vehicle"
            )
    text = vehicle + (": " + "; ".join(gaps) + "." if gaps else ".")
    pair = physical.get("worst_pair")
    if pair is not None and pair["interior_hover"] is not None:
        text += (
            " With two rotors losing the same fraction it keeps one up to "
            f"{percent(pair['interior_hover'])} at worst (rotors {pair['rotors']}; least-norm "
            f"{percent(pair['least_norm'])})."
        )
    return text
