"""The viewer's logic without a browser: derived trajectories, overlays, pages, server, errors."""

from __future__ import annotations

import base64
import dataclasses
import functools
import json
import math
import os
import re
import selectors
import signal
import socket
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from aero_pin import load_borinot, load_robot
from aero_pin.disturbances import NoFault, StepEffectiveness
from aero_pin.exceptions import ConfigError, ModelFileNotFoundError, ResultFileError
from aero_pin.robot.source import RobotSource
from aero_pin.scenarios import Scenario, load_scenario
from aero_pin.sim.result import SimResult
from aero_pin.sim.spec import run_spec
from aero_pin.viewer.command import main as view_main
from aero_pin.viewer.overlays import (
    FAULT_RGB,
    GHOST_RGB,
    HEALTHY_RGB,
    ViewStyle,
    quaternion_xyzw_from_y_to,
    rgb_int,
    rotor_colours,
    rotor_faulted,
)
from aero_pin.viewer.page import write_compare_page, write_page
from aero_pin.viewer.recorder import recording_visualizer
from aero_pin.viewer.scene import ROBOT, draw_replay, rotor_node
from aero_pin.viewer.server import MeshcatServer
from aero_pin.viewer.trajectory import (
    load_trajectory,
    quaternion_xyzw_from_euler_zyx,
    rotate_by_quaternion_xyzw,
    thrusts_from_virtual_inputs,
    trajectory_from_result,
)

REPO = Path(__file__).resolve().parent.parent
XML_NAMESPACES = {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}
"""URLs that three.js carries as XML namespace names, never fetched."""
_UUID = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$")
_DATA_URL = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


@functools.cache
def _robot_source(which: str) -> RobotSource:
    return RobotSource.of(load_borinot() if which == "borinot" else load_robot())


def synthetic_result(
    t_s,
    x,
    u=None,
    target=(0.0, 0.0, 0.0),
    metadata=None,
    extra=None,
    scenario: Scenario | str = "paper-exp1",
    plant: str = "multibody",
    robot: str | RobotSource = "default",
) -> SimResult:
    """A SimResult (N = 1) from channel positions x (n, 6); other logs zero or given; its run
    spec names ``scenario``, ``plant`` and ``robot``."""
    scenario = load_scenario(scenario) if isinstance(scenario, str) else scenario
    source = _robot_source(robot) if isinstance(robot, str) else robot
    spec = run_spec(scenario, plant, robot=source)
    x = np.asarray(x, dtype=float)[:, None, :]
    zeros = np.zeros_like(x)
    u = zeros if u is None else np.asarray(u, dtype=float)[:, None, :]
    return SimResult(
        t_s=np.asarray(t_s, dtype=float),
        x=x,
        v=zeros,
        u=u,
        s=zeros,
        gamma_hat=zeros,
        gamma_true=zeros,
        target=np.r_[target, 0.0, 0.0, 0.0][None, :],
        metadata=dict(metadata or {}),
        extra={k: np.asarray(v, dtype=float)[:, None, :] for k, v in (extra or {}).items()},
        spec=spec,
    )


def fault_flight(
    duration_s: float = 2.0,
    rate_hz: float = 100.0,
    failed_rotor: int = 2,
    fault_s: float = 1.0,
    rho_after: float = 0.7,
    robot: str = "default",
) -> SimResult:
    """A logged flight (multibody-style extras): x from 0 to 0.6 m, the arm swinging, and
    rotor ``failed_rotor`` (1-based) at effectiveness ``rho_after`` from ``fault_s``."""
    t = np.arange(round(duration_s * rate_hz) + 1) / rate_hz
    s = t / duration_s
    x = np.zeros((t.size, 6))
    x[:, 0] = 0.6 * s
    x[:, 2] = 0.3
    x[:, 4] = 0.15 * np.sin(2 * math.pi * s)
    quat = quaternion_xyzw_from_euler_zyx(x[:, 3], x[:, 4], x[:, 5])
    rho = np.ones((t.size, 6))
    rho[t >= fault_s, failed_rotor - 1] = rho_after
    thrust = (6.8 + 0.5 * np.sin(2 * math.pi * s)[:, None] + 0.1 * np.arange(6)) * rho
    q_arm = np.column_stack([-0.6 + 1.2 * s, -0.5 + 0.9 * s])
    wrench = np.column_stack([0.5 * s, 0 * s, -3.1 + 0 * s, 0 * s, 0.4 * s, 0 * s])
    return synthetic_result(
        t,
        x,
        target=(0.6, 0.0, 0.3),
        plant="multibody",
        robot=robot,
        extra={
            "base_position_m": x[:, :3],
            "base_quaternion_xyzw": quat,
            "q_arm_rad": q_arm,
            "rotor_thrust_n": thrust,
            "rotor_effectiveness": rho,
            "arm_wrench_body": wrench,
        },
    )


def paper_result(scenario: str, t_s, x=None, u=None) -> SimResult:
    """A paper-plant result (no extras) for a shipped scenario."""
    t = np.asarray(t_s, dtype=float)
    x = np.zeros((t.size, 6)) if x is None else x
    return synthetic_result(t, x, u, scenario=scenario, plant="paper")


def page_commands(page: str) -> list[dict]:
    """Every meshcat command inlined in a static page, decoded."""
    return [umsgpack.unpackb(base64.b64decode(b64)) for b64 in _DATA_URL.findall(page)]


def animation_tracks(commands: list[dict]) -> dict[tuple[str, str], dict]:
    """(node path, property) -> {"frames", "values", "fps"} of the page's animation."""
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    tracks = {}
    for entry in anim["animations"]:
        clip = entry["clip"]
        for track in clip["tracks"]:
            keys = track["keys"]
            tracks[entry["path"], track["name"].lstrip(".")] = {
                "frames": np.array([k["time"] for k in keys]),
                "values": [k["value"] for k in keys],
                "fps": clip["fps"],
            }
    return tracks


def recorded_page(robot, primary, ghost=None, style=None) -> tuple[str, object]:
    vis, _ = recording_visualizer()
    info = draw_replay(vis, robot, primary, ghost, style)
    return vis.static_html(), info


def hand_built_rotation(phi, theta, psi) -> np.ndarray:
    cx, sx, cy, sy, cz, sz = (f(a) for a in (phi, theta, psi) for f in (np.cos, np.sin))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def as_matrix(quat_xyzw) -> np.ndarray:
    x, y, z, w = quat_xyzw
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


# --- trajectories derived from the channels ---------------------------------------------


def test_euler_quaternion_matches_a_hand_built_zyx_rotation(rng):
    angles = rng.uniform(-math.pi, math.pi, size=(40, 3)) * [1.0, 0.49, 1.0]
    quats = quaternion_xyzw_from_euler_zyx(angles[:, 0], angles[:, 1], angles[:, 2])
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-14)
    for (phi, theta, psi), quat in zip(angles, quats, strict=True):
        np.testing.assert_allclose(
            as_matrix(quat), hand_built_rotation(phi, theta, psi), atol=1e-13
        )


def test_rotation_by_quaternion_matches_the_matrix(rng):
    quat = rng.normal(size=(10, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    vec = rng.normal(size=(10, 3))
    got = rotate_by_quaternion_xyzw(quat, vec)
    for q, v, g in zip(quat, vec, got, strict=True):
        np.testing.assert_allclose(g, as_matrix(q) @ v, atol=1e-13)


def test_pose_from_channels_puts_the_airframe_com_on_the_channel_position(rng):
    robot = load_borinot()  # its airframe CoM is off the base-link origin
    assert np.linalg.norm(robot.airframe_com_m) > 0.01
    t = np.arange(5) * 0.1
    x = np.column_stack([rng.normal(size=(5, 3)), rng.uniform(-0.5, 0.5, size=(5, 3))])
    traj = trajectory_from_result(synthetic_result(t, x, robot="borinot"), robot)
    model, data = robot.model, robot.model.createData()
    for i, q in enumerate(traj.configurations(robot)):
        pin.forwardKinematics(model, data, q)
        base = data.oMi[1]
        np.testing.assert_allclose(base.rotation, hand_built_rotation(*x[i, 3:]), atol=1e-13)
        np.testing.assert_allclose(base.act(robot.airframe_com_m), x[i, :3], atol=1e-13)
    np.testing.assert_allclose(traj.com_position_m(robot), x[:, :3], atol=1e-13)
    assert "ZYX Euler" in traj.sources["pose"]


def test_arm_angles_follow_the_scenarios_cycloid(robot):
    # Section 5.1: q = q0 + (qf - q0)(s - sin(2 pi s)/(2 pi)), s = (t - 8)/3,
    # from [-20, -30] deg to [20, 10] deg.
    t = np.array([0.0, 8.0, 8.75, 9.5, 11.0, 12.0])
    traj = trajectory_from_result(paper_result("paper-exp1", t), robot)
    q0, qf = np.radians([-20.0, -30.0]), np.radians([20.0, 10.0])
    s = np.clip((t - 8.0) / 3.0, 0, 1)
    expected = q0 + (qf - q0) * (s - np.sin(2 * math.pi * s) / (2 * math.pi))[:, None]
    np.testing.assert_allclose(traj.q_arm_rad, expected, atol=1e-14)
    np.testing.assert_allclose(np.degrees(traj.q_arm_rad[3]), [0.0, -10.0], atol=1e-12)


def test_thrusts_are_the_least_norm_allocation_of_the_virtual_inputs(robot, rng):
    rows = robot.allocation[2:6]
    thrust_true = rng.uniform(0.5, 1.5, size=(8, 4)) @ rows  # in the row space: least norm
    phi, theta = rng.uniform(-0.3, 0.3, size=(2, 8))
    wrench = thrust_true @ rows.T  # (U_z, tau_x, tau_y, tau_z)
    u = np.zeros((8, 6))
    u[:, 2] = np.cos(theta) * np.cos(phi) * wrench[:, 0]
    u[:, 3:] = wrench[:, 1:]
    got = thrusts_from_virtual_inputs(u, phi, theta, robot.allocation)
    np.testing.assert_allclose(got, thrust_true, atol=1e-12)
    hover = thrusts_from_virtual_inputs(
        np.array([[0, 0, 4.17 * 9.8, 0, 0, 0]]), np.zeros(1), np.zeros(1), robot.allocation
    )
    np.testing.assert_allclose(hover, 4.17 * 9.8 / 6, rtol=1e-12)


def test_multiplicative_fault_scales_thrust_and_sets_rotor_effectiveness(robot):
    # paper-exp1: rho = 0.9 on every channel from t = 8 s, multiplying the input.
    t = np.array([0.0, 7.99, 8.0, 12.0])
    u = np.tile([0.3, -0.2, 40.0, 0.05, -0.04, 0.01], (4, 1))
    traj = trajectory_from_result(paper_result("paper-exp1", t, u=u), robot)
    np.testing.assert_allclose(traj.rotor_effectiveness, [[1.0] * 6] * 2 + [[0.9] * 6] * 2)
    np.testing.assert_allclose(traj.rotor_thrust_n[2:], 0.9 * traj.rotor_thrust_n[:2], rtol=1e-14)
    np.testing.assert_allclose(traj.rotor_thrust_n[0].sum(), 40.0, rtol=1e-12)


def test_additive_fault_leaves_rotors_healthy(robot):
    # paper-observer reads its schedule as an added acceleration: no rotor loses thrust.
    t = np.array([0.0, 5.0, 10.0, 15.0])
    u = np.tile([0.0, 0.0, 40.0, 0.0, 0.0, 0.0], (4, 1))
    traj = trajectory_from_result(paper_result("paper-observer", t, u=u), robot)
    np.testing.assert_array_equal(traj.rotor_effectiveness, 1.0)
    np.testing.assert_allclose(traj.rotor_thrust_n, 40.0 / 6, rtol=1e-12)


def test_lumped_arm_term_becomes_a_pitch_torque(robot):
    # eq. (40), paper reading: theta_dd += 0.18 cos(pi t / 3) on [8, 11]; torque = Iyy * that.
    t = np.array([7.0, 9.0, 9.5, 12.0])
    traj = trajectory_from_result(paper_result("paper-exp1", t), robot)
    expected = np.where((t >= 8) & (t <= 11), 0.29 * 0.18 * np.cos(math.pi * t / 3), 0.0)
    np.testing.assert_allclose(traj.arm_wrench_body[:, 4], expected, atol=1e-15)
    np.testing.assert_allclose(traj.arm_wrench_body[1, 4], -0.29 * 0.18, rtol=1e-12)
    np.testing.assert_array_equal(traj.arm_wrench_body[:, [0, 1, 2, 3, 5]], 0.0)


def test_a_user_scenario_named_like_a_shipped_one_is_drawn_with_its_own_fault(robot):
    """The replay reads the result's own scenario: a user's "paper-exp1" whose rotors stay
    healthy is not drawn with the shipped scenario's 10 % loss, and one with a 30 % loss from
    5 s is drawn with that loss, in the effectiveness and in the derived thrusts."""
    shipped = load_scenario("paper-exp1")
    healthy = dataclasses.replace(shipped, fault_schedule=NoFault())
    harsher = dataclasses.replace(shipped, fault_schedule=StepEffectiveness(5.0, 0.7))
    assert healthy.name == harsher.name == shipped.name
    t = np.array([0.0, 6.0, 10.0])
    u = np.tile([0.0, 0.0, 41.0, 0.1, -0.2, 0.05], (3, 1))
    drawn = {}
    for key, scenario in (("shipped", shipped), ("healthy", healthy), ("harsher", harsher)):
        result = synthetic_result(t, np.zeros((3, 6)), u, scenario=scenario, plant="paper")
        drawn[key] = trajectory_from_result(result, robot)
    at_10 = 2
    np.testing.assert_array_equal(drawn["shipped"].rotor_effectiveness[at_10], 0.9)
    np.testing.assert_array_equal(drawn["healthy"].rotor_effectiveness, 1.0)
    np.testing.assert_array_equal(drawn["harsher"].rotor_effectiveness[1:], 0.7)
    nominal = thrusts_from_virtual_inputs(u, np.zeros(3), np.zeros(3), robot.allocation)
    np.testing.assert_allclose(drawn["healthy"].rotor_thrust_n, nominal, rtol=1e-12)
    np.testing.assert_allclose(drawn["shipped"].rotor_thrust_n[at_10], 0.9 * nominal[at_10])
    np.testing.assert_allclose(drawn["harsher"].rotor_thrust_n[1], 0.7 * nominal[1])
    assert "from the result's run spec" in drawn["healthy"].sources["effectiveness"]


def test_logged_signals_are_used_as_logged(robot):
    result = fault_flight()
    traj = trajectory_from_result(result, robot)
    assert set(traj.sources.values()) == {"logged"}
    np.testing.assert_array_equal(traj.rotor_thrust_n, result.extra["rotor_thrust_n"][:, 0])
    np.testing.assert_array_equal(traj.q_arm_rad, result.extra["q_arm_rad"][:, 0])


# --- overlays --------------------------------------------------------------------------


def test_fault_colour_is_chosen_below_the_threshold():
    style = ViewStyle()
    rho = np.array([1.0, 0.9, 0.0, 0.9995, 0.998, 1.0])
    expected = np.array([HEALTHY_RGB, FAULT_RGB, FAULT_RGB, HEALTHY_RGB, FAULT_RGB, HEALTHY_RGB])
    np.testing.assert_array_equal(rotor_colours(rho, style), expected)
    np.testing.assert_array_equal(rotor_faulted(rho, ViewStyle(fault_below=0.95)), rho < 0.95)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fps": 0.0}, "fps = 0.0"),
        ({"thrust_scale_m_per_n": -1.0}, "thrust_scale_m_per_n"),
        ({"fault_below": 1.5}, "0 < fault_below <= 1"),
        ({"ghost_opacity": 1.0}, "0 < ghost_opacity < 1"),
    ],
)
def test_view_style_refuses_bad_values(kwargs, match):
    with pytest.raises(ConfigError, match=re.escape(match)):
        ViewStyle(**kwargs)


def test_arrow_quaternions_turn_y_onto_the_vector(rng):
    vectors = np.vstack([rng.normal(size=(6, 3)), [[0, -2.0, 0], [0, 3.0, 0], [0, 0, 0]]])
    quats = quaternion_xyzw_from_y_to(vectors)
    turned = rotate_by_quaternion_xyzw(quats, np.tile([0.0, 1.0, 0.0], (len(vectors), 1)))
    norms = np.linalg.norm(vectors[:-1], axis=1, keepdims=True)
    np.testing.assert_allclose(turned[:-1], vectors[:-1] / norms, atol=1e-12)
    np.testing.assert_allclose(quats[-1], [0, 0, 0, 1])  # a zero vector: identity


# --- the drawn scene -------------------------------------------------------------------


def test_thrust_arrow_lengths_are_proportional_to_thrust(robot):
    style = ViewStyle(fps=20.0, thrust_scale_m_per_n=0.04)
    result = fault_flight()
    page, info = recorded_page(robot, trajectory_from_result(result, robot), style=style)
    tracks = animation_tracks(page_commands(page))
    np.testing.assert_allclose(info.frame_times_s, np.arange(41) / 20.0, atol=1e-12)
    samples = np.round(info.frame_times_s * 100).astype(int)  # logged at 100 Hz
    thrust = result.extra["rotor_thrust_n"][samples, 0]
    for k in range(6):
        track = tracks[f"/meshcat/{rotor_node(k + 1)}/arrow", "scale"]
        assert track["fps"] == 20.0
        np.testing.assert_array_equal(track["frames"], np.arange(41))
        lengths = np.array(track["values"])[:, 1]
        np.testing.assert_allclose(lengths / thrust[:, k], 0.04, rtol=1e-12)


def test_failed_rotor_switches_to_its_fault_coloured_arrow(robot):
    style = ViewStyle(fps=10.0)
    page, info = recorded_page(robot, trajectory_from_result(fault_flight(), robot), style=style)
    commands = page_commands(page)
    tracks = animation_tracks(commands)
    after = info.frame_times_s >= 1.0 - 1e-9
    for k in range(1, 7):
        for part in ("arrow", "hub"):
            fault = tracks[f"/meshcat/{rotor_node(k)}/{part}/fault", "visible"]
            healthy = tracks[f"/meshcat/{rotor_node(k)}/{part}/healthy", "visible"]
            shown = np.zeros(info.frame_times_s.size, dtype=bool)
            for frame, value in zip(fault["frames"], fault["values"], strict=True):
                shown[int(frame) :] = value  # a step track holds its value
            np.testing.assert_array_equal(shown, after if k == 2 else False)
            assert healthy["values"][0] is True and healthy["values"][-1] is (k != 2)
    colours = {
        c["path"]: c["object"]["materials"][0]["color"]
        for c in commands
        if c["type"] == "set_object" and c["path"].endswith("/shaft")
    }
    assert colours[f"/meshcat/{rotor_node(2)}/arrow/fault/shaft"] == rgb_int(FAULT_RGB)
    assert colours[f"/meshcat/{rotor_node(2)}/arrow/healthy/shaft"] == rgb_int(HEALTHY_RGB)


def test_ghost_is_translucent_and_time_synchronised(robot):
    primary = trajectory_from_result(fault_flight(duration_s=2.0), robot)
    t = np.arange(101) / 100.0  # the ghost's run ends at 1 s
    x = np.zeros((101, 6))
    x[:, 1] = 0.5 * t  # it drifts along y
    ghost = trajectory_from_result(synthetic_result(t, x, metadata={"plant": "paper"}), robot)
    page, info = recorded_page(robot, primary, ghost, ViewStyle(fps=10.0))
    commands = page_commands(page)
    tracks = animation_tracks(commands)
    geom = robot.visual_model.geometryObjects[0]  # base_link_0, fixed to the airframe
    node = f"/meshcat/aero_pin/ghost/robot/visuals/{geom.name}"
    got = np.array(tracks[node, "position"]["values"])
    held = np.minimum(info.frame_times_s, 1.0)  # after its end the ghost holds its last pose
    expected = np.column_stack([0 * held, 0.5 * held, 0 * held]) + geom.placement.translation
    np.testing.assert_allclose(got, expected, atol=1e-12)
    colour = [c["value"] for c in commands if c["type"] == "set_property" and c["path"] == node]
    assert colour == [[*GHOST_RGB, ViewStyle().ghost_opacity]]


def test_static_page_is_self_contained(robot, tmp_path):
    out = write_page(fault_flight(duration_s=0.5), tmp_path / "page.html", robot)
    page = out.read_text(encoding="utf-8")
    commands = page_commands(page)
    assert len(commands) > 50
    tracks = animation_tracks(commands)
    assert any(path.startswith(f"/meshcat/{ROBOT}/visuals/") for path, _ in tracks)
    assert "<script src" not in page.replace(" ", "") and "<link" not in page
    assert set(re.findall(r"https?://[^\s\"'`<>)\\]+", page)) <= XML_NAMESPACES
    assert "MeshCat.Viewer" in page and "aero-pin-legend" in page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page.html"]  # no temp file left


def test_compare_page_labels_both_runs(robot, tmp_path):
    a, b = fault_flight(duration_s=0.5), fault_flight(duration_s=0.5)
    b = dataclasses.replace(b, spec=b.spec.replace(plant="paper"))
    page = write_compare_page(a, b, tmp_path / "cmp.html", robot).read_text(encoding="utf-8")
    title = "aero_pin paper-exp1, nftsmc + fto, robot aero_pin_hexarotor: multibody (solid) vs "
    assert f"<title>{title}paper (ghost)</title>" in page
    tracks = animation_tracks(page_commands(page))
    ghost_nodes = {path for path, _ in tracks if path.startswith("/meshcat/aero_pin/ghost/")}
    assert len(ghost_nodes) == len(robot.visual_model.geometryObjects)


def test_borinot_page_embeds_its_dae_meshes():
    robot = load_borinot()
    t = np.arange(3) * 0.5
    page, _ = recorded_page(
        robot,
        trajectory_from_result(synthetic_result(t, np.zeros((3, 6)), robot="borinot"), robot),
    )
    meshes = [
        c["object"]["object"]
        for c in page_commands(page)
        if c["type"] == "set_object" and c["path"].startswith(f"/meshcat/{ROBOT}/visuals/")
    ]
    assert len(meshes) == len(robot.visual_model.geometryObjects) == 3
    assert all(m["type"] == "_meshfile_object" and m["format"] == "dae" for m in meshes)
    assert all("COLLADA" in m["data"] for m in meshes)


# --- server ----------------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _normalised(value):
    """A decoded command with meshcat's random uuids replaced by a placeholder."""
    if isinstance(value, dict):
        return {k: _normalised(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_normalised(v) for v in value]
    if isinstance(value, str) and _UUID.match(value):
        return "<uuid>"
    return value


def test_server_takes_the_next_free_port_serves_and_stops_by_pid(robot):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        server = MeshcatServer.start(web_port=taken)
        try:
            assert server.web_port > taken and server.web_url.startswith("http://127.0.0.1:")
            with urllib.request.urlopen(server.web_url, timeout=10) as response:
                assert b"MeshCat.Viewer" in response.read()
            traj = trajectory_from_result(fault_flight(duration_s=0.3), robot)
            live = server.visualizer()
            draw_replay(live, robot, traj)
            served = live.static_html()
        finally:
            server.stop()
    assert not pid_alive(server.pid)
    recorded, _ = recorded_page(robot, traj)
    # The serverless recorder writes the page the server writes, command for command.
    served_cmds, recorded_cmds = page_commands(served), page_commands(recorded)
    assert len(served_cmds) == len(recorded_cmds) > 50
    assert _normalised(served_cmds) == _normalised(recorded_cmds)


def _read_line(stream, timeout_s: float) -> str:
    selector = selectors.DefaultSelector()
    selector.register(stream, selectors.EVENT_READ)
    if not selector.select(timeout_s):
        raise TimeoutError(f"no output within {timeout_s} s")
    return stream.readline()


def test_view_command_serves_the_page_until_interrupted_then_exits_130(tmp_path):
    """Server mode serves the same page as ``--html`` (title, legend, panels), answers the
    browser's favicon request without an error, and Ctrl-C ends it with 130, nothing left
    listening."""
    result = fault_flight(duration_s=0.3).save(tmp_path / "run.npz")
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "aero_pin.viewer.command", str(result), "--port", str(port)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = _read_line(proc.stdout, 60.0)
        match = re.search(r"open (http://127\.0\.0\.1:(\d+)/) ; Ctrl-C stops serving", line)
        assert match, line
        url, served_port = match.group(1), int(match.group(2))
        assert served_port >= port
        with urllib.request.urlopen(url, timeout=10) as response:
            page = response.read().decode("utf-8")
        assert "<title>aero_pin replay: paper-exp1, multibody plant" in page
        assert "MeshCat.Viewer" in page and 'id="aero-pin-legend"' in page
        assert 'id="aero-pin-plots"' in page and "aeroPinPlots" in page
        with urllib.request.urlopen(url + "favicon.ico", timeout=10) as response:
            assert response.status == 204
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 130
        stderr = proc.stderr.read()
        assert "stopped serving the page" in stderr and "interrupted by SIGINT" in stderr
        with pytest.raises(urllib.error.URLError):  # nothing listens there any more
            urllib.request.urlopen(url, timeout=5)
    finally:
        if pid_alive(proc.pid):
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)


# --- errors ----------------------------------------------------------------------------


def test_missing_and_corrupt_results_give_one_line_errors(robot, tmp_path):
    with pytest.raises(ModelFileNotFoundError, match="result file not found"):
        load_trajectory(tmp_path / "missing.npz", robot)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ResultFileError, match=r"junk\.npz is not an aero_pin result"):
        load_trajectory(junk, robot)
    no_header = tmp_path / "no_header.npz"
    np.savez(no_header, t_s=np.zeros(3))
    with pytest.raises(ResultFileError, match="not a readable aero_pin result"):
        load_trajectory(no_header, robot)
    bad_keys = tmp_path / "bad_keys.npz"
    header = json.dumps({"format": "aero_pin.result/2"})
    arrays = {k: np.zeros((2, 1, 6)) for k in ("x", "v", "u", "s", "gamma_hat", "gamma_true")}
    np.savez(
        bad_keys, header_json=np.array(header), t_s=np.zeros(2), target=np.zeros((1, 6)), **arrays
    )
    with pytest.raises(ResultFileError, match="not a readable aero_pin result"):
        load_trajectory(bad_keys, robot)


def test_result_for_another_robot_is_refused(robot):
    t, x = np.arange(3) * 0.1, np.zeros((3, 6))
    other = synthetic_result(t, x, robot="borinot")
    with pytest.raises(
        ResultFileError, match="made for robot 'borinot_flynig_arm_2'.*aero_pin_hexarotor"
    ):
        trajectory_from_result(other, robot)
    assert trajectory_from_result(other).q_arm_rad.shape == (3, 2)  # its own robot, rebuilt
    unspecified = dataclasses.replace(synthetic_result(t, x), spec=None)
    with pytest.raises(ResultFileError, match="carries no run spec"):
        trajectory_from_result(unspecified, robot)
    three_joints = synthetic_result(t, x, extra={"q_arm_rad": np.zeros((3, 3))})
    with pytest.raises(ResultFileError, match="logs 3 arm joints.*has 2"):
        trajectory_from_result(three_joints, robot)
    with pytest.raises(ResultFileError, match="member 1 does not exist"):
        trajectory_from_result(synthetic_result(t, x), robot, member=1)
    bad_shape = synthetic_result(t, x)
    object.__setattr__(bad_shape, "x", np.zeros((3, 1, 4)))
    with pytest.raises(ResultFileError, match=r"x has shape \(3, 1, 4\)"):
        trajectory_from_result(bad_shape, robot)


def test_view_command_errors_exit_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "out.html"
    assert view_main([str(tmp_path / "missing.npz"), "--html", str(out)]) == 2
    junk = tmp_path / "junk.npz"
    junk.write_text("not a result")
    assert view_main([str(junk), "--html", str(out)]) == 2
    other = synthetic_result(np.arange(2.0), np.zeros((2, 6)), robot="borinot")
    saved = str(other.save(tmp_path / "borinot.npz"))
    assert view_main([saved, "--html", str(out), "--robot", "default"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 3 and all(line.startswith("aero-pin view: error: ") for line in lines)
    assert "not found" in lines[0] and "not an aero_pin result" in lines[1]
    assert "made for robot 'borinot_flynig_arm_2'" in lines[2]
    assert not out.exists()


def test_view_command_writes_a_page(tmp_path, capsys):
    result = fault_flight(duration_s=0.3).save(tmp_path / "run.npz")
    out = tmp_path / "sub" / "view.html"
    assert view_main([str(result), "--html", str(out), "--robot", "default"]) == 0
    assert capsys.readouterr().out.strip() == f"aero-pin view: wrote {out}"
    assert len(animation_tracks(page_commands(out.read_text(encoding="utf-8")))) > 20


def test_the_wind_arrow_follows_the_wind_the_vehicle_flew_in(robot):
    # a mean wind and a 1 - cos gust across it: the arrow's length is the wind speed times
    # the style's scale and it points along the wind, frame by frame
    from aero_pin.sim.runner import run_scenario
    from aero_pin.vehicle.air import Wind

    wind = Wind(
        mean_m_s=(2.0, 0.0, 0.0), gust_amplitude_m_s=3.0, gust_direction=(0.0, 1.0, 0.0),
        gust_start_s=0.2, gust_length_s=0.5,
    )  # fmt: skip
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=1.0, wind=wind)
    result = run_scenario(scenario, plant="vehicle", robot=robot).result
    traj = trajectory_from_result(result, robot)
    np.testing.assert_allclose(traj.wind_m_s, wind.velocity(traj.t_s), rtol=0, atol=1e-12)
    style = ViewStyle(fps=20.0, wind_scale_m_per_m_s=0.2)
    page, info = recorded_page(robot, traj, style=style)
    tracks = animation_tracks(page_commands(page))
    expected = wind.velocity(info.frame_times_s)
    lengths = np.array(tracks["/meshcat/aero_pin/wind/arrow", "scale"]["values"])[:, 1]
    np.testing.assert_allclose(lengths, 0.2 * np.linalg.norm(expected, axis=1), rtol=1e-9)
    turns = tracks["/meshcat/aero_pin/wind", "quaternion"]["values"]
    for quat, vec in zip(turns, expected, strict=True):
        np.testing.assert_allclose(as_matrix(quat)[:, 1], vec / np.linalg.norm(vec), atol=1e-9)
    assert "wind, above the airframe" in write_page_legend(traj, style)
    calm = trajectory_from_result(
        run_scenario(dataclasses.replace(scenario, wind=None), plant="vehicle", robot=robot).result,
        robot,
    )
    assert calm.wind_m_s is None  # still air: no arrow, no legend line


def write_page_legend(traj, style) -> str:
    from aero_pin.viewer.page import legend_html

    return legend_html(traj, None, style, "run")
