"""The viewer in a real browser: headless Debian Chromium driven by Python Playwright.

Every assertion is on rendered pixels. The live tests start their own meshcat server on free
ports and stop it by PID; the static tests open pages from ``file://``. Where Chromium or
Playwright is missing the tests skip with the install commands, except under ``CI=true``,
where they fail.
"""

from __future__ import annotations

import os
import socket

import numpy as np
import pytest
from test_viewer import fault_flight, pid_alive

from aero_pin import load_borinot
from aero_pin.viewer.browser import (
    ViewerPage,
    browser_missing_reason,
    changed_pixels,
    fault_coloured_pixels,
    headless_chromium,
)
from aero_pin.viewer.overlays import ViewStyle
from aero_pin.viewer.page import LEGEND_ID, write_compare_page, write_page
from aero_pin.viewer.scene import ROBOT, draw_replay, rotor_node
from aero_pin.viewer.server import MeshcatServer
from aero_pin.viewer.trajectory import trajectory_from_result

# Every test shares the module's Chromium and the live tests its meshcat server: they run on
# one xdist worker, so each starts once.
pytestmark = pytest.mark.xdist_group("browser")

FAILED_ROTOR = 2
FAULT_S = 1.0
MIN_ROBOT_PIXELS = 3000
"""The robot covers far more of an 800 x 600 frame than this; a blank canvas covers none."""


@pytest.fixture(scope="module")
def browser():
    reason = browser_missing_reason()
    if reason is not None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"browser tests cannot run under CI: {reason}")
        pytest.skip(reason)
    with headless_chromium() as chromium:
        yield chromium


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture(scope="module")
def live_page(browser, robot):
    """The fault flight drawn on a fresh meshcat server, open in a tab; the server is stopped
    by PID afterwards."""
    server = MeshcatServer.start(web_port=_free_port(), zmq_port=_free_port())
    page = None
    try:
        traj = trajectory_from_result(
            fault_flight(FAULT_S + 1.0, failed_rotor=FAILED_ROTOR, fault_s=FAULT_S), robot
        )
        draw_replay(server.visualizer(), robot, traj, style=ViewStyle(fps=20.0))
        page = ViewerPage(browser, server.web_url)
        page.wait_ready()
        yield page
    finally:
        if page is not None:
            page.close()
        server.stop()
        assert not pid_alive(server.pid)


def _robot_pixels(page: ViewerPage, t_s: float) -> int:
    page.seek(t_s)
    shown = page.screenshot()
    page.set_visible(f"/meshcat/{ROBOT}", False)
    hidden = page.screenshot()
    page.set_visible(f"/meshcat/{ROBOT}", True)
    return changed_pixels(shown, hidden)


def test_live_robot_is_visible(live_page):
    assert _robot_pixels(live_page, 0.5) > MIN_ROBOT_PIXELS


def test_live_animation_moves(live_page):
    live_page.seek(0.2)
    early = live_page.screenshot()
    live_page.seek(0.2)
    assert changed_pixels(early, live_page.screenshot()) == 0  # the same time, the same frame
    live_page.seek(1.8)
    assert changed_pixels(early, live_page.screenshot()) > 1500


_PLAY_FOR_JS = """async (wait_ms) => {
    const animator = viewer.animator;
    animator.reset();
    animator.play();
    const start = performance.now();
    await new Promise((resolve) => setTimeout(resolve, wait_ms));
    const frame_start = await new Promise((resolve) => requestAnimationFrame(resolve));
    const played = animator.time;
    const now = performance.now();
    animator.pause();
    return [played, (frame_start - start) / 1000, (now - start) / 1000];
}"""
"""Play from 0 for ``wait_ms`` and read the animator's time in the next frame, with the
page's own clock (``performance.now``, the clock meshcat's animator reads) at the start of
that frame and after it: [played, after_s_low, after_s_high]. The animator advanced in that
frame's first callback (the viewer's render loop, queued before this one), between the two
readings; no round trip to Python is timed."""


def test_live_animation_has_its_controls_and_plays_in_real_time(live_page):
    controls = live_page.page.evaluate(
        "() => viewer.animator.folder.__folders['default'].__controllers.map((c) => c.property)"
    )
    assert {"play", "pause", "reset", "time", "timeScale"} <= set(controls)
    assert live_page.page.evaluate("() => viewer.animator.mixer.timeScale") == 1
    # meshcat's animator adds the wall-clock time between frames (THREE.Clock.getDelta, on
    # performance.now, not clamped) times timeScale: at real-time speed its time lies
    # between the two readings, however slowly a loaded machine renders the frames
    played, low, high = live_page.page.evaluate(_PLAY_FOR_JS, 1000)
    assert 1.0 <= high < FAULT_S + 1.0  # played 1 s, and not to the end of the clip (2 s)
    tick = 0.002  # the clock's start is taken just before ``start``; timer rounding
    assert low - tick <= played <= high + tick, (played, low, high)


def test_live_failed_rotor_arrow_turns_fault_coloured(live_page):
    live_page.seek(FAULT_S - 0.3)
    before = fault_coloured_pixels(live_page.screenshot()).sum()
    live_page.seek(FAULT_S + 0.3)
    after = fault_coloured_pixels(live_page.screenshot()).sum()
    live_page.set_visible(f"/meshcat/{rotor_node(FAILED_ROTOR)}", False)
    without_rotor = fault_coloured_pixels(live_page.screenshot()).sum()
    live_page.set_visible(f"/meshcat/{rotor_node(FAILED_ROTOR)}", True)
    assert before < 10  # healthy rotors are green
    assert after > 150  # the failed rotor's arrow and hub are magenta ...
    assert without_rotor < 10  # ... and they are all the magenta there is


def _open_static(browser, path) -> ViewerPage:
    page = ViewerPage(browser, path.resolve().as_uri())
    page.wait_ready()
    page.set_element_display(f"#{LEGEND_ID}", "none")
    return page


def test_static_compare_page_renders_from_file_without_network(browser, robot, tmp_path):
    a = fault_flight(FAULT_S + 1.0, failed_rotor=FAILED_ROTOR, fault_s=FAULT_S)
    b = fault_flight(FAULT_S + 1.0, failed_rotor=FAILED_ROTOR, fault_s=FAULT_S)
    b.extra["base_position_m"][:, 0, 1] += 0.4  # the ghost flies 0.4 m to the side
    out = write_compare_page(a, b, tmp_path / "compare.html", robot)
    page = _open_static(browser, out)
    try:
        assert _robot_pixels(page, 0.5) > MIN_ROBOT_PIXELS
        page.seek(0.5)
        with_ghost = page.screenshot()
        page.set_visible("/meshcat/aero_pin/ghost", False)
        assert changed_pixels(with_ghost, page.screenshot()) > MIN_ROBOT_PIXELS / 3
        page.seek(FAULT_S + 0.3)
        assert fault_coloured_pixels(page.screenshot()).sum() > 150
        requested = {url.split(":", 1)[0] for url in page.requests}
        assert requested <= {"file", "data"}, page.requests
    finally:
        page.close()


def test_static_borinot_page_renders_its_meshes(browser, tmp_path):
    borinot = load_borinot()
    flight = fault_flight(1.0, robot="borinot")
    out = write_page(flight, tmp_path / "borinot.html", borinot)
    page = _open_static(browser, out)
    try:
        assert _robot_pixels(page, 0.5) > MIN_ROBOT_PIXELS / 2
        page.seek(0.1)
        early = page.screenshot()
        page.seek(0.9)
        assert changed_pixels(early, page.screenshot()) > 500  # it flies and its arm swings
    finally:
        page.close()


_CURSOR_JS = """() => {
    const u = aeroPinPlots.plots()[0];
    const box = u.over.getBoundingClientRect();
    return {left: box.left, top: box.top, width: box.width, height: box.height,
            x: box.left + u.valToPos(aeroPinPlots.time(), "x")};
}"""


def _dark_column_share(image, box: dict, x: float) -> float:
    """The share of the plot area's rows with a near-black pixel within a pixel of column
    ``x`` (the cursor line is black, 1.5 px wide and antialiased; the plot's own lines are
    coloured, its grid light grey)."""
    top, bottom = round(box["top"]) + 2, round(box["top"] + box["height"]) - 2
    near = image[top:bottom, int(x) - 1 : int(x) + 2].astype(int)
    return float(np.mean((near.max(axis=2) < 70).any(axis=1)))


def test_static_page_plots_follow_the_animation_clock(browser, tmp_path):
    """Five panels under the 3D view; the black cursor line sits at the animation's time in
    every panel and moves with it; a click on a panel seeks the animation there; hiding the
    panels gives the 3D view the whole window."""
    out = write_page(fault_flight(2.0), tmp_path / "plots.html")
    page = ViewerPage(browser, out.resolve().as_uri(), 1000, 800)
    try:
        page.wait_ready()
        assert page.page.evaluate("() => aeroPinPlots.plots().length") == 5
        titles = page.page.evaluate(
            "() => [...document.querySelectorAll('#aero-pin-plots .u-title')]"
            ".map((e) => e.textContent)"
        )
        assert titles[0] == "position error (target - position) [m]" and len(titles) == 5
        page.seek(1.5)
        assert page.page.evaluate("() => aeroPinPlots.time()") == 1.5
        box = page.page.evaluate(_CURSOR_JS)
        at_15 = page.screenshot()
        assert _dark_column_share(at_15, box, box["x"]) > 0.9  # the cursor, full height
        page.seek(0.5)
        moved = page.page.evaluate(_CURSOR_JS)
        at_05 = page.screenshot()
        assert moved["x"] < box["x"] - 100  # 1 s earlier, at least 100 px to the left
        assert _dark_column_share(at_05, moved, moved["x"]) > 0.9
        assert _dark_column_share(at_05, box, box["x"]) < 0.2  # gone from where it was
        # a click at 3/4 of the plot's width seeks the animation to 3/4 of its 2 s
        page.page.mouse.click(box["left"] + 0.75 * box["width"], box["top"] + box["height"] / 2)
        page.page.evaluate("() => new Promise((r) => requestAnimationFrame(r))")
        clicked = page.page.evaluate("() => viewer.animator.actions[0].time")
        assert abs(clicked - 1.5) < 0.05
        pane = page.page.evaluate("() => document.getElementById('meshcat-pane').offsetHeight")
        assert 450 < pane < 520  # 62 % of the 800 px window; the panels take the rest
        page.page.evaluate("() => aeroPinPlots.show(false)")
        pane = page.page.evaluate("() => document.getElementById('meshcat-pane').offsetHeight")
        assert pane > 750
        requested = {url.split(":", 1)[0] for url in page.requests}
        assert requested <= {"file", "data"}, page.requests
        page.page.evaluate("() => aeroPinPlots.show(true)")
        page.seek(1.5)
    finally:
        page.close()
