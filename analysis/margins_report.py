"""The margins study in words and in a figure: a table of brackets, the gap to the vehicle.

Every number is read from ``margins.json`` (:func:`aero_pin.sweep.margins.margins_document`).
A bracket ``{"survived": a, "failed": b}`` reads "survives a, lost at b"; ``failed`` null:
the whole range holds; ``survived`` null: even the nominal vehicle is lost.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.analysis.sweep_envelope import loss_limit_text

SHOWN = {
    "motor_time_constant_s": ("motor time constant", "ms", 1e3),
    "sensing_delay_s": ("sensing delay", "ms", 1e3),
    "gust_m_s": ("1 - cos gust", "m/s", 1.0),
    "payload_mass_kg": ("tip payload", "kg", 1.0),
    "rotor_loss": ("worst single-rotor loss", "%", 100.0),
}
"""Each factor as the report shows it: its name, the unit shown and the scale to it."""

FIGURE = "margins.png"


def _shown(name: str) -> tuple[str, str, float]:
    return SHOWN.get(name, (name, "", 1.0))


def value_text(name: str, value: float | None) -> str:
    """A factor's value in the report's unit (``"-"`` for None)."""
    if value is None:
        return "-"
    _, unit, scale = _shown(name)
    return f"{scale * value:.3g} {unit}"


def bracket_text(name: str, bracket: dict, top: float) -> str:
    """One cell: ``"a - b"`` (survives a, lost at b), ``">= top"``, or ``"lost at 0"``."""
    if bracket["failed"] is None:
        return f"holds to {value_text(name, top)} (the whole range)"
    if bracket["survived"] is None:
        return f"lost at {value_text(name, bracket['failed'])}"
    return (
        f"{value_text(name, bracket['survived'])} (lost at {value_text(name, bracket['failed'])})"
    )


def margins_table(document: dict) -> str:
    """The Markdown table: a row per controller, a column per factor, and the vehicle's own
    rotor-loss limit as the last row."""
    factors = list(document["factors"])
    header = "| controller | " + " | ".join(_shown(f)[0] for f in factors) + " |"
    lines = [header, "|---|" + "---|" * len(factors)]
    for label, brackets in document["controllers"].items():
        cells = [
            bracket_text(f, brackets[f], document["factors"][f]["range"][1])
            if f in brackets
            else "not flown"
            for f in factors
        ]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    physical = document["physical"]
    shown = {
        "rotor_loss": physical_cell(physical["rotor_loss"], physical.get("rotor_loss_tilted")),
        "payload_mass_kg": payload_cell(physical.get("payload_mass_kg")),
    }
    cells = [shown.get(f, "-") for f in factors]
    lines.append("| the vehicle (hover LP) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def payload_cell(payload: dict | None) -> str:
    """The vehicle's own payload limit in a cell: the heaviest tip mass with a static hover at
    every pose of the swing, and at its first pose."""
    if payload is None:
        return "-"
    if payload["static_hover_kg"] is None:
        return "no interior hover even unloaded"
    return (
        f"static hover up to {value_text('payload_mass_kg', payload['static_hover_kg'])} over "
        f"the swing ({value_text('payload_mass_kg', payload['first_pose_kg'])} at its start)"
    )


def physical_cell(physical: dict, tilted: dict | None = None) -> str:
    """The vehicle's own rotor-loss limit in a cell: the interior-hover losses and the
    least-norm bound, level; and tilted to cancel the side force, when the vehicle's rotors
    push sideways (``tilted``)."""
    if physical["interior_hover"] is None:
        return "no interior hover even healthy"
    total = "total loss included" if physical["survives_total_loss"] else "not at total loss"
    interior = value_text("rotor_loss", physical["interior_hover"])
    least_norm = value_text("rotor_loss", physical["least_norm"])
    cell = f"interior hover up to {interior} ({total}); least-norm up to {least_norm}"
    if tilted is None or tilted["interior_hover"] is None:
        return cell
    total = "total loss included" if tilted["survives_total_loss"] else "not at total loss"
    return (
        f"level: {cell}; tilted to cancel its side force: interior hover up to "
        f"{value_text('rotor_loss', tilted['interior_hover'])} ({total})"
    )


def margins_text(document: dict) -> str:
    """The findings in words: the shipped controller's margins, each variant's rotor-loss gap
    to the vehicle, what could not be flown, and where the vehicle rule ran short."""
    parts = []
    controllers = document["controllers"]
    factors = document["factors"]
    tilted = document["physical"].get("rotor_loss_tilted")
    physical = tilted or document["physical"]["rotor_loss"]
    how = ", tilted to cancel the side force its rotors make," if tilted else ""
    for label, brackets in controllers.items():
        said = [
            f"{_shown(f)[0]} {bracket_text(f, b, factors[f]['range'][1])}"
            for f, b in brackets.items()
        ]
        parts.append(f"{label}: " + "; ".join(said) + ".")
        loss = brackets.get("rotor_loss")
        if loss is not None and physical["interior_hover"] is not None:
            survived = loss["survived"] or 0.0
            interior = loss_limit_text(physical["interior_hover"], physical["survives_total_loss"])
            parts.append(
                f"On rotor loss {label} stops {100 * (physical['interior_hover'] - survived):.3g} "
                f"points short of the vehicle, which{how} keeps an interior hover when its worst "
                f"rotor ({physical['rotor']}) loses {interior}, and "
                f"{100 * ((physical['least_norm'] or 0) - survived):.3g} points short of the "
                f"least-norm bound ({value_text('rotor_loss', physical['least_norm'])})."
            )
        carried = brackets.get("payload_mass_kg")
        static = (document["physical"].get("payload_mass_kg") or {}).get("static_hover_kg")
        if carried is not None and static is not None:
            parts.append(
                f"On payload {label} carries {value_text('payload_mass_kg', carried['survived'])} "
                f"through the swing; the airframe holds a static hover with up to "
                f"{value_text('payload_mass_kg', static)} at the tip at every pose of it."
            )
    for label, why in document["unavailable"]["controllers"].items():
        parts.append(f"Not flown: {label} ({why}).")
    for name, why in document["unavailable"]["factors"].items():
        parts.append(f"Not flown: {_shown(name)[0]} ({why}).")
    for label, by in document["notes"].items():
        for name, notes in by.items():
            value, message = notes[0]
            parts.append(
                f"{label}, {_shown(name)[0]}: the cascade's vehicle rule warned from "
                f"{value_text(name, value)} on (of the values flown): {message.rstrip('.')}."
            )
    return " ".join(parts)


def plot_margins(document: dict, folder: Path, title: str) -> str:
    """One panel per factor, one bar per controller to the value survived, its bracket to the
    value lost at drawn as a whisker (an arrow: the whole range held); on rotor loss the
    vehicle's interior-hover and least-norm limits. Returns the file name."""
    factors = list(document["factors"])
    labels = list(document["controllers"])
    fig, axes = plt.subplots(
        1, len(factors), figsize=(2.7 * len(factors) + 1.0, 0.45 * len(labels) + 2.2), squeeze=False
    )
    physical = document["physical"]["rotor_loss"]
    payload = document["physical"].get("payload_mass_kg")
    for ax, name in zip(axes[0], factors, strict=True):
        what, unit, scale = _shown(name)
        top = scale * document["factors"][name]["range"][1]
        y = np.arange(len(labels))
        for i, label in enumerate(labels):
            bracket = document["controllers"][label].get(name)
            if bracket is None:
                ax.text(0.02 * top, i, "not flown", va="center", fontsize=7)
                continue
            good = scale * (bracket["survived"] or 0.0)
            ax.barh(i, good, color=f"C{i}", height=0.6)
            if bracket["failed"] is None:
                ax.annotate(
                    "", (top, i), (good, i), arrowprops={"arrowstyle": "->", "color": f"C{i}"}
                )
            else:
                bad = scale * bracket["failed"]
                ax.errorbar(
                    [0.5 * (good + bad)],
                    [i],
                    xerr=[[0.5 * (bad - good)], [0.5 * (bad - good)]],
                    fmt="none",
                    ecolor="k",
                    capsize=3,
                )
        if name == "rotor_loss":
            tilted = document["physical"].get("rotor_loss_tilted") or {}
            for value, style, text in (
                (physical["interior_hover"], "--", "vehicle: interior hover"),
                (physical["least_norm"], ":", "vehicle: least-norm"),
                (tilted.get("interior_hover"), "-.", "vehicle, tilted: interior hover"),
            ):
                if value is not None:
                    ax.axvline(100 * value, ls=style, color="k", lw=1.2, label=text)
            ax.legend(fontsize=6, loc="lower right")
        static = (payload or {}).get("static_hover_kg")
        if name == "payload_mass_kg" and static is not None and static <= top:
            ax.axvline(static, ls="--", color="k", lw=1.2, label="vehicle: static hover")
            ax.legend(fontsize=6, loc="lower right")
        ax.set_xlim(0, top * 1.02)
        ax.invert_yaxis()  # the first controller on top
        ax.set_yticks(y, labels if ax is axes[0][0] else [""] * len(labels), fontsize=7)
        ax.set_xlabel(f"{what} [{unit}]", fontsize=8)
        ax.tick_params(axis="x", labelsize=7)
    fig.suptitle(
        f"{title}: largest value survived (bar), lost at (whisker's end), arrow: the whole "
        "range held",
        fontsize=9,
    )
    fig.tight_layout()
    return save_figure(fig, folder / FIGURE).name


def margins_section(document: dict, folder: str, figure: str = FIGURE, level: int = 2) -> str:
    """The margins section (``folder``: where ``margins.json`` is, relative to the report;
    ``level``: its heading's level)."""
    criteria = document["criteria"]
    return f"""{"#" * level} Margins: how far each controller keeps the vehicle in its envelope

`aero-pin sweep {document["name"]}` on {document["robot"]["name"]}, the `{document["plant"]}`
plant: hover at paper-exp1's set-point with one arm swing and paper-exp1's noise, one factor
at a time, its largest value survived found by bisection ({document["steps"]} steps after the
two ends, seeds {", ".join(map(str, document["seeds"]))} at every step; the full study is
`aero-pin sweep margins --out DIR`). Survived, as in the fault envelope: the run completes,
position within {criteria["position_limit_m"]:g} m, tilt within {criteria["tilt_limit_rad"]:g}
rad, yaw within {criteria["yaw_limit_rad"]:g} rad, no working rotor at a thrust limit for more
than {criteria["pinned_limit_s"]:g} s, over {criteria["over"]}, judged from
{criteria["judged_from"]}. A cell reads "survived (lost at)". From `{folder}/margins.json`.

{margins_table(document)}

{margins_text(document)}

![{figure}]({folder}/{figure})
"""
