"""Time-series panels under the replay's 3D view, with a cursor that follows the animation.

Five panels (position error, attitude, rotor thrusts, arm angles, the observer's estimate
against the plant's true value on pitch), drawn in the page by uPlot, which ships with the
viewer (``static/uPlot.iife.min.js``, MIT, ``static/uPlot.LICENSE``) and is inlined into the
page with the data: the page still needs no server and no network. A compare run adds its
position error and attitude as dashed lines. The cursor is the animation's time
(``viewer.animator.time`` plus the replay's start); a click on a panel seeks the animation
there. The panels hide and show with the button above them (``aeroPinPlots.show(bool)``),
and the 3D view takes the room they leave.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aero_pin.params import CHANNELS
from aero_pin.sim.result import SimResult
from aero_pin.viewer.trajectory import Trajectory

STATIC = Path(__file__).resolve().parent / "static"
PLOTS_ID = "aero-pin-plots"
MAX_POINTS = 1500
"""Samples per series at most: a longer run is drawn every k-th sample [-]."""
ATTITUDE_REFERENCE = "attitude_reference_rad"


GHOST_DASH = (6, 4)
"""The compare run's lines: dashed [px on, px off]."""
REFERENCE_DASH = (2, 3)
"""A reference (the commanded attitude, the true gamma): dotted [px on, px off]."""


@dataclass(frozen=True)
class Series:
    """One line of a panel: its legend label, values per drawn sample, its colour (an index
    into the page's palette: a ghost or reference line takes the colour of the line it
    belongs to) and its dash pattern [px on, px off] (empty: solid)."""

    label: str
    values: np.ndarray
    colour: int
    dash: tuple[int, ...] = ()


@dataclass(frozen=True)
class Panel:
    """One plot: a title, the unit of its y axis and its lines."""

    title: str
    unit: str
    series: tuple[Series, ...]


def _on(t_s: np.ndarray, result: SimResult, values: np.ndarray) -> np.ndarray:
    """``values`` of ``result`` at the times ``t_s`` [s] (a ghost logged on another grid is
    interpolated; NaN outside its time span, e.g. after it stopped)."""
    if result.t_s.shape == t_s.shape and np.array_equal(result.t_s, t_s):
        return values
    return np.interp(t_s, result.t_s, values, left=np.nan, right=np.nan)


def panels(
    result: SimResult,
    trajectory: Trajectory,
    member: int = 0,
    ghost: SimResult | None = None,
) -> list[Panel]:
    """The panels of one run (and its ghost), on the run's own sample times."""
    t = result.t_s
    x, target = result.x[:, member], result.target[member]
    ghost_label = "" if ghost is None else f" ({ghost.require_spec().plant}, ghost)"
    error = [Series(f"e_{c}", target[i] - x[:, i], i) for i, c in enumerate(CHANNELS[:3])]
    attitude = [Series(c, x[:, i], i - 3) for i, c in enumerate(CHANNELS[3:], start=3)]
    if ATTITUDE_REFERENCE in result.extra:
        commanded = result.extra[ATTITUDE_REFERENCE][:, member]
        attitude += [
            Series(f"{c} commanded", commanded[:, k], k, REFERENCE_DASH)
            for k, c in enumerate(("phi", "theta"))
        ]
    if ghost is not None:
        gx, gtarget = ghost.x[:, min(member, ghost.n_batch - 1)], ghost.target[0]
        error += [
            Series(f"e_{c}{ghost_label}", _on(t, ghost, gtarget[i] - gx[:, i]), i, GHOST_DASH)
            for i, c in enumerate(CHANNELS[:3])
        ]
        attitude += [
            Series(f"{c}{ghost_label}", _on(t, ghost, gx[:, i]), i - 3, GHOST_DASH)
            for i, c in enumerate(CHANNELS[3:], start=3)
        ]
    thrusts = tuple(
        Series(f"rotor {k + 1}", trajectory.rotor_thrust_n[:, k], k)
        for k in range(trajectory.rotor_thrust_n.shape[1])
    )
    arm = tuple(
        Series(f"q{j + 1}", trajectory.q_arm_rad[:, j], j)
        for j in range(trajectory.q_arm_rad.shape[1])
    )
    pitch = CHANNELS.index("theta")
    observer = result.require_spec().observer.name
    estimate = (
        (Series("true gamma", result.gamma_true[:, member, pitch], 0),)
        if observer == "none"
        else (
            Series(f"{observer} estimate", result.gamma_hat[:, member, pitch], 0),
            Series("true gamma", result.gamma_true[:, member, pitch], 3, REFERENCE_DASH),
        )
    )
    return [
        Panel("position error (target - position)", "m", tuple(error)),
        Panel("attitude", "rad", tuple(attitude)),
        Panel("rotor thrusts", "N", thrusts),
        Panel("arm angles", "rad", arm),
        Panel(
            "observer: pitch estimate vs truth"
            if observer != "none"
            else "pitch gamma (no observer)",
            "rad/s^2",
            estimate,
        ),
    ]


def _numbers(values: np.ndarray) -> list[float | None]:
    """Numbers for JSON, 5 significant digits, NaN as None (null: a gap in the line)."""
    return [float(f"{v:.5g}") if np.isfinite(v) else None for v in np.asarray(values, float)]


def panels_json(t_s: np.ndarray, start_s: float, drawn: list[Panel]) -> str:
    """The panels' data for the page's script: times, every series, at most
    :data:`MAX_POINTS` samples each (every k-th sample, the last one kept)."""
    stride = max(1, -(-len(t_s) // MAX_POINTS))
    keep = np.unique(np.r_[np.arange(0, len(t_s), stride), len(t_s) - 1])
    document = {
        "start": start_s,
        "t": _numbers(t_s[keep]),
        "panels": [
            {
                "title": p.title,
                "unit": p.unit,
                "series": [
                    {
                        "label": s.label,
                        "colour": s.colour,
                        "dash": list(s.dash),
                        "values": _numbers(s.values[keep]),
                    }
                    for s in p.series
                ],
            }
            for p in drawn
        ],
    }
    # "</" cannot close the page's <script> block: JSON allows the escaped solidus
    return json.dumps(document, separators=(",", ":")).replace("</", "<\\/")


LIBRARY_NOTICE = "/*! uPlot v1.6.32, Copyright (c) 2022 Leon Sorokin, MIT License */"
"""The banner the inlined library carries: its notice without the project's address, so the
page holds no URL a browser might fetch."""


def _library() -> str:
    """uPlot as vendored (``static/uPlot.iife.min.js``), its first-line banner replaced by
    :data:`LIBRARY_NOTICE`."""
    text = (STATIC / "uPlot.iife.min.js").read_text(encoding="utf-8")
    banner, _, body = text.partition("\n")
    if not banner.startswith("/*!") or "uPlot" not in banner:
        raise RuntimeError(f"{STATIC / 'uPlot.iife.min.js'} does not start with uPlot's banner")
    return LIBRARY_NOTICE + "\n" + body


def plots_html(
    result: SimResult, trajectory: Trajectory, member: int = 0, ghost: SimResult | None = None
) -> str:
    """The panels' HTML (uPlot, its stylesheet, the data and the script), to go before
    ``</body>`` of a replay page; the animation clock starts at the run's first sample."""
    data = panels_json(result.t_s, float(result.t_s[0]), panels(result, trajectory, member, ghost))
    library = _library()
    style = (STATIC / "uPlot.min.css").read_text(encoding="utf-8")
    script = (STATIC / "panels.js").read_text(encoding="utf-8")
    return (
        f"<style>{style}</style>\n<script>{library}</script>\n"
        f'<div id="{PLOTS_ID}"></div>\n'
        f'<script id="aero-pin-plot-data" type="application/json">{data}</script>\n'
        f"<script>{script}</script>\n"
    )
