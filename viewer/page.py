"""Self-contained replay pages: one HTML file that opens from ``file://`` with no server.

The scene is drawn into a :class:`aero_pin.viewer.recorder.SceneRecorder` and meshcat's static page
(its bundled three.js viewer with every command inlined as a ``data:`` URL) gets a title and
a legend that says what each colour means and where each signal came from.
"""

from __future__ import annotations

import html
from pathlib import Path

from aero_pin.io import atomic_write_text
from aero_pin.robot import AerialRobot
from aero_pin.sim.result import SimResult
from aero_pin.viewer.mesh_access import allowed_roots, confined_robot
from aero_pin.viewer.overlays import (
    ARM_FORCE_RGB,
    ARM_MOMENT_RGB,
    FAULT_RGB,
    GHOST_RGB,
    HEALTHY_RGB,
    TARGET_RGB,
    TRAIL_RGB,
    WIND_RGB,
    ViewStyle,
)
from aero_pin.viewer.plots import plots_html
from aero_pin.viewer.recorder import recording_visualizer
from aero_pin.viewer.scene import draw_replay
from aero_pin.viewer.trajectory import Trajectory, load_trajectory, read_result

LEGEND_ID = "aero-pin-legend"


def _swatch(rgb) -> str:
    r, g, b = (round(255 * c) for c in rgb)
    return f'<span style="color:rgb({r},{g},{b})">&#9632;</span>'


def legend_html(primary: Trajectory, ghost: Trajectory | None, style: ViewStyle, title: str) -> str:
    """The legend box: runs, colours, scales and the source of each drawn signal."""
    esc = html.escape
    lines = [f"<b>{esc(title)}</b>", f"solid: {esc(primary.label or 'run')}"]
    if ghost is not None:
        lines.append(f"{_swatch(GHOST_RGB)} translucent ghost: {esc(ghost.label or 'compare')}")
    lines += [
        f"{_swatch(HEALTHY_RGB)} rotor thrust, healthy; {_swatch(FAULT_RGB)} effectiveness "
        f"&lt; {style.fault_below:g} ({style.thrust_scale_m_per_n:g} m/N)",
        f"{_swatch(ARM_FORCE_RGB)} arm force ({style.force_scale_m_per_n:g} m/N), "
        f"{_swatch(ARM_MOMENT_RGB)} arm moment ({style.moment_scale_m_per_n_m:g} m/(N m)) "
        "on the airframe",
        *(
            [
                f"{_swatch(WIND_RGB)} wind, above the airframe "
                f"({style.wind_scale_m_per_m_s:g} m per m/s)"
            ]
            if primary.wind_m_s is not None
            else []
        ),
        f"{_swatch(TARGET_RGB)} target, {_swatch(TRAIL_RGB)} airframe path; "
        "play / pause / time: Open Controls &gt; Animations",
    ]
    sources = "<br>".join(f"{esc(k)}: {esc(v)}" for k, v in primary.sources.items())
    body = "<br>".join(lines) + f'<div style="font-size:10px;opacity:0.8">{sources}</div>'

    return (
        f'<div id="{LEGEND_ID}" style="position:absolute;left:8px;bottom:8px;max-width:60%;'
        "font:11px/1.3 sans-serif;color:#fff;background:rgba(0,0,0,0.45);padding:5px 8px;"
        f'border-radius:4px;pointer-events:none">{body}</div>'
    )


def replay_page_html(
    robot: AerialRobot,
    primary: Trajectory,
    ghost: Trajectory | None = None,
    style: ViewStyle | None = None,
    title: str = "",
    plots: str = "",
) -> str:
    """The self-contained HTML page replaying ``primary`` (and ``ghost``) on ``robot``, with
    ``plots`` (:func:`aero_pin.viewer.plots.plots_html`) under the 3D view."""
    style = style or ViewStyle()
    vis, _ = recording_visualizer()
    draw_replay(vis, robot, primary, ghost, style)
    page = vis.static_html()
    title = title or f"aero_pin replay: {primary.label}" + (f" vs {ghost.label}" if ghost else "")
    page = page.replace("<title>MeshCat</title>", f"<title>{html.escape(title)}</title>", 1)
    legend = legend_html(primary, ghost, style, title)
    head, sep, tail = page.rpartition("</body>")
    return head + legend + "\n" + plots + sep + tail


def page_title(result: SimResult, compare: SimResult | None = None) -> str:
    """The page title from the run specs: scenario, plant, controller, observer and robot of
    the result (and of the ghost, when it differs in anything)."""
    spec = result.require_spec()
    if compare is None:
        return f"aero_pin replay: {spec.title}"
    other = compare.require_spec()
    if other.scenario.name == spec.scenario.name and other.label == spec.label:
        return (
            f"aero_pin {spec.scenario.name}, {spec.label}, robot {spec.robot.name}: "
            f"{spec.plant} (solid) vs {other.plant} (ghost)"
        )
    return f"aero_pin: {spec.title} (solid) vs {other.title} (ghost)"


def write_page(
    result: SimResult | str | Path,
    out_html: str | Path,
    robot: AerialRobot | None = None,
    compare: SimResult | str | Path | None = None,
    style: ViewStyle | None = None,
    member: int = 0,
    title: str = "",
) -> Path:
    """Write the replay page of ``result`` (with ``compare`` as a ghost) to ``out_html``.

    The file is written atomically; it needs no server and no network. A mesh that would read
    a file outside the results' folders and the robot's package folders (those of ``robot``
    when given, never those a result records) is drawn as a sphere, with a warning
    (:mod:`aero_pin.viewer.mesh_access`).

    Raises:
        ModelFileNotFoundError: a result file does not exist.
        ResultFileError: a corrupt result, or one made for another robot.
    """
    paths = [p for p in (result, compare) if isinstance(p, str | Path)]
    result = result if isinstance(result, SimResult) else read_result(result)
    compare = compare if compare is None or isinstance(compare, SimResult) else read_result(compare)
    given = robot
    robot = robot or result.require_spec().make_robot()
    robot = confined_robot(robot, allowed_roots(paths, given))  # see mesh_access
    primary = load_trajectory(result, robot, member)
    ghost = None if compare is None else load_trajectory(compare, robot, member)
    title = title or page_title(result, compare)
    panels = plots_html(result, primary, member, compare)
    page = replay_page_html(robot, primary, ghost, style, title, panels)
    return atomic_write_text(out_html, page)


def write_compare_page(
    result_a: SimResult | str | Path,
    result_b: SimResult | str | Path,
    out_html: str | Path,
    robot: AerialRobot | None = None,
    style: ViewStyle | None = None,
    title: str = "",
) -> Path:
    """One page with ``result_a`` solid (e.g. the multibody truth) and ``result_b`` as the
    translucent ghost (e.g. the lumped paper plant), on one clock.

    Labels are the results' plants; the title names scenario, controller, observer and robot
    from the run specs.

    Raises:
        ModelFileNotFoundError: a result file does not exist.
        ResultFileError: a corrupt result, or one made for another robot.
    """
    a = result_a if isinstance(result_a, SimResult) else read_result(result_a)
    b = result_b if isinstance(result_b, SimResult) else read_result(result_b)
    return write_page(a, out_html, robot, compare=b, style=style, title=title)
