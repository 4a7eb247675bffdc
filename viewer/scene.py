"""Draw a replay into a meshcat scene: the robot, the overlays, the ghost and the animation.

Scene tree (under meshcat's ``/meshcat``)::

    aero_pin/                  shifted by -centre so the run sits at the orbit target
      robot/visuals/*          the robot (pinocchio MeshcatVisualizer), animated
      body/                    the airframe frame, animated with the base pose
        rotor_k/               rotor k's frame (thrust axis = the arrow's +y)
          arrow/               scaled [1, L, 1] with L from the thrust
            healthy/, fault/   green or magenta arrow, one visible at a time
          hub/healthy, hub/fault
        arm_force/arrow, arm_moment/arrow   the arm's reaction at the airframe CoM
      wind/arrow               the wind, above the airframe (vehicle plant, in wind)
      target                   set-point marker
      trail                    the airframe CoM path
      ghost/robot/visuals/*, ghost/trail    the compare run, translucent

One animation clip per animated node, keyframes at ``style.fps`` on a common clock, so the
ghost is time-synchronised with the primary run and playback is real time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from pinocchio.visualize import MeshcatVisualizer

from aero_pin.robot import AerialRobot
from aero_pin.viewer.overlays import (
    ARM_FORCE_RGB,
    ARM_MOMENT_RGB,
    FAULT_RGB,
    GHOST_RGB,
    GHOST_TRAIL_RGB,
    HEALTHY_RGB,
    TARGET_RGB,
    TRAIL_RGB,
    WIND_RGB,
    ViewStyle,
    arrow_lengths_m,
    draw_unit_arrow,
    material,
    quaternion_xyzw_from_y_to,
    rgb_int,
    rotor_faulted,
)
from aero_pin.viewer.trajectory import Trajectory

ROOT = "aero_pin"
ROBOT = f"{ROOT}/robot"
BODY = f"{ROOT}/body"
GHOST = f"{ROOT}/ghost"
CAMERA = "/Cameras/default/rotated/<object>"
_MIN_SCALE = 1e-4  # a zero scale makes a singular matrix; keep arrows finite
_CAMERA_VIEW = np.array([0.6, -1.5, 0.5])  # from the side (the arm swings in body x-z), above
_CAMERA_DIRECTION = _CAMERA_VIEW / np.linalg.norm(_CAMERA_VIEW)


def rotor_node(k: int) -> str:
    """Scene path of rotor ``k`` (1-based) under the airframe node."""
    return f"{BODY}/rotor_{k}"


@dataclass(frozen=True)
class SceneInfo:
    """What :func:`draw_replay` drew.

    Attributes:
        frame_times_s: the animation's keyframe times (k,) [s]; frame i plays at i / fps.
        centre_m: the world point moved to the scene origin (3,) [m].
        camera_position_m: the camera, in the world (3,) [m].
        has_ghost: whether a compare run is drawn.
    """

    frame_times_s: np.ndarray
    centre_m: np.ndarray
    camera_position_m: np.ndarray
    has_ghost: bool


class _Clips:
    """Animation tracks, one clip per scene node, on a common frame clock."""

    def __init__(self, vis: meshcat.Visualizer, fps: float) -> None:
        self.vis = vis
        self.fps = fps
        self.clips: dict = {}

    def add(self, path: str, prop: str, jstype: str, values: np.ndarray | list) -> None:
        """A track with one value per frame (frames 0, 1, 2 ...)."""
        values = values.tolist() if isinstance(values, np.ndarray) else list(values)
        self._track(path, prop, jstype, list(range(len(values))), values)

    def add_steps(self, path: str, prop: str, jstype: str, values: np.ndarray) -> None:
        """A piecewise-constant track: keyframes only where the value changes (and the ends)."""
        values = np.asarray(values)
        keep = np.flatnonzero(np.r_[True, values[1:] != values[:-1]])
        frames = sorted(set(keep.tolist()) | {len(values) - 1})
        self._track(path, prop, jstype, frames, [values[f].item() for f in frames])

    def _track(self, path: str, prop: str, jstype: str, frames: list, values: list) -> None:
        key = self.vis[path].path
        clip = self.clips.setdefault(key, AnimationClip(fps=self.fps))
        clip.tracks[prop] = AnimationTrack(prop, jstype, frames, values)

    def add_pose(self, path: str, position: np.ndarray, quat_xyzw: np.ndarray) -> None:
        self.add(path, "position", "vector3", position)
        self.add(path, "quaternion", "quaternion", quat_xyzw)

    def animation(self) -> Animation:
        return Animation(clips=self.clips, default_framerate=self.fps)


def _transform(position=(0.0, 0.0, 0.0), rotation=None) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = position
    if rotation is not None:
        T[:3, :3] = rotation
    return T


_Y_TO_Z = pin.utils.rotate("x", math.pi / 2)  # the arrow's +y onto the rotor's +z


def _load_robot(vis, robot: AerialRobot, root: str) -> MeshcatVisualizer:
    viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=root)
    return viz


def _animate_robot(clips: _Clips, viz: MeshcatVisualizer, robot: AerialRobot, q: np.ndarray):
    """Position / quaternion tracks of every visual geometry for configurations q (k, nq)."""
    model, gmodel = robot.model, robot.visual_model
    data, gdata = model.createData(), pin.GeometryData(gmodel)
    n_geom = len(gmodel.geometryObjects)
    pos = np.empty((q.shape[0], n_geom, 3))
    quat = np.empty((q.shape[0], n_geom, 4))
    for i, qi in enumerate(q):
        pin.forwardKinematics(model, data, qi)
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        for j, placement in enumerate(gdata.oMg):
            pos[i, j] = placement.translation
            quat[i, j] = pin.Quaternion(placement.rotation).coeffs()
    viz.display(q[0])  # static transforms first (they carry any mesh scale)
    for j, geom in enumerate(gmodel.geometryObjects):
        node = viz.getViewerNodeName(geom, pin.GeometryType.VISUAL)
        clips.add_pose(node, pos[:, j], quat[:, j])


def _draw_trail(vis, path_m: np.ndarray, rgb) -> None:
    points = mg.PointsGeometry(np.ascontiguousarray(path_m.T, dtype=np.float32))
    vis.set_object(mg.Line(points, mg.LineBasicMaterial(color=rgb_int(rgb))))


def _draw_rotors(vis, clips: _Clips, robot: AerialRobot, traj: Trajectory, idx, style):
    lengths = arrow_lengths_m(traj.rotor_thrust_n[idx], style.thrust_scale_m_per_n)
    faulted = rotor_faulted(traj.rotor_effectiveness[idx], style)
    ones = np.ones(len(idx))
    for k, fid in enumerate(robot.rotor_frame_ids):
        node = rotor_node(k + 1)
        placement = robot.model.frames[fid].placement
        vis[node].set_transform(_transform(placement.translation, placement.rotation @ _Y_TO_Z))
        for state, rgb in (("healthy", HEALTHY_RGB), ("fault", FAULT_RGB)):
            draw_unit_arrow(vis[f"{node}/arrow/{state}"], rgb, style.arrow_radius_m)
            hub = vis[f"{node}/hub/{state}"]
            hub.set_object(mg.Sphere(2.2 * style.arrow_radius_m), material(rgb))
            hub.set_transform(_transform((0.0, style.arrow_radius_m, 0.0)))  # above the disc
        scale = np.column_stack(
            [ones, np.where(np.abs(lengths[:, k]) > _MIN_SCALE, lengths[:, k], _MIN_SCALE), ones]
        )
        clips.add(f"{node}/arrow", "scale", "vector3", scale)
        for part in ("arrow", "hub"):
            clips.add_steps(f"{node}/{part}/healthy", "visible", "boolean", ~faulted[:, k])
            clips.add_steps(f"{node}/{part}/fault", "visible", "boolean", faulted[:, k])


def _draw_wrench(vis, clips: _Clips, robot: AerialRobot, traj: Trajectory, idx, style):
    wrench = traj.arm_wrench_body[idx]
    ones = np.ones(len(idx))
    for name, vec, scale, rgb in (
        ("arm_force", wrench[:, :3], style.force_scale_m_per_n, ARM_FORCE_RGB),
        ("arm_moment", wrench[:, 3:], style.moment_scale_m_per_n_m, ARM_MOMENT_RGB),
    ):
        node = f"{BODY}/{name}"
        vis[node].set_transform(_transform(robot.airframe_com_m))
        draw_unit_arrow(vis[f"{node}/arrow"], rgb, style.arrow_radius_m)
        length = np.maximum(arrow_lengths_m(np.linalg.norm(vec, axis=1), scale), _MIN_SCALE)
        clips.add(node, "quaternion", "quaternion", quaternion_xyzw_from_y_to(vec))
        clips.add(f"{node}/arrow", "scale", "vector3", np.column_stack([ones, length, ones]))


WIND_ABOVE_M = 0.45
"""How far above the airframe's path the wind arrow flies [m]: clear of the rotors' arrows."""


def _draw_wind(vis, clips: _Clips, traj: Trajectory, idx, com_path: np.ndarray, style):
    """The wind the vehicle flies in: an arrow above the airframe, along the wind (world
    frame), ``style.wind_scale_m_per_m_s`` long per m/s; nothing in still air."""
    if traj.wind_m_s is None:
        return
    wind = traj.wind_m_s[idx]
    node = f"{ROOT}/wind"
    draw_unit_arrow(vis[f"{node}/arrow"], WIND_RGB, style.arrow_radius_m)
    length = np.maximum(
        arrow_lengths_m(np.linalg.norm(wind, axis=1), style.wind_scale_m_per_m_s), _MIN_SCALE
    )
    clips.add_pose(node, com_path + [0.0, 0.0, WIND_ABOVE_M], quaternion_xyzw_from_y_to(wind))
    ones = np.ones(len(idx))
    clips.add(f"{node}/arrow", "scale", "vector3", np.column_stack([ones, length, ones]))


def _frame_times(trajs: list[Trajectory], fps: float) -> np.ndarray:
    start = min(t.t_s[0] for t in trajs)
    end = max(t.end_s for t in trajs)
    n = math.floor((end - start) * fps + 1e-9) + 1
    return start + np.arange(n) / fps


def _place_camera(vis, path_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    low, high = path_points.min(axis=0), path_points.max(axis=0)
    centre = 0.5 * (low + high)
    extent = float(np.max(high - low))
    distance = max(1.2, extent + 0.9)
    offset = distance * _CAMERA_DIRECTION
    vis[ROOT].set_transform(_transform(-centre))
    vis["/Grid"].set_transform(_transform((0.0, 0.0, -centre[2])))  # the grid stays at z = 0
    vis["/Axes"].set_property("visible", False)  # the world origin is no longer at (0, 0, 0)
    # meshcat 0.3.2's setCameraPosition fails: set the camera object's position instead, in
    # the camera node's y-up frame: (x, y, z)_world -> (x, z, -y).
    vis[CAMERA].set_property("position", [offset[0], offset[2], -offset[1]])
    return centre, centre + offset


def draw_replay(
    vis: meshcat.Visualizer,
    robot: AerialRobot,
    primary: Trajectory,
    ghost: Trajectory | None = None,
    style: ViewStyle | None = None,
    play: bool = True,
) -> SceneInfo:
    """Draw ``primary`` (and ``ghost``, translucent) on ``robot`` into ``vis`` as an animation.

    Args:
        vis: a meshcat visualizer (a server's, or a
            :class:`aero_pin.viewer.recorder.SceneRecorder`'s).
        robot: the robot both runs flew.
        primary: the run drawn solid, with its overlays.
        ghost: a second run, drawn as a translucent robot with its own trail.
        style: scales, colours threshold and frame rate.
        play: start playing when the page opens.
    """
    style = style or ViewStyle()
    runs = [primary] + ([ghost] if ghost is not None else [])
    times = _frame_times(runs, style.fps)
    clips = _Clips(vis, style.fps)
    com_paths = [run.com_position_m(robot) for run in runs]
    centre, camera = _place_camera(vis, np.vstack(com_paths + [primary.target_position_m]))

    idx = primary.indices_at(times)
    viz = _load_robot(vis, robot, ROBOT)
    _animate_robot(clips, viz, robot, primary.configurations(robot, idx))
    clips.add_pose(BODY, primary.base_position_m[idx], primary.base_quaternion_xyzw[idx])
    _draw_rotors(vis, clips, robot, primary, idx, style)
    _draw_wrench(vis, clips, robot, primary, idx, style)
    _draw_wind(vis, clips, primary, idx, com_paths[0][idx], style)
    target = vis[f"{ROOT}/target"]
    target.set_object(mg.Sphere(0.035), material(TARGET_RGB, opacity=0.7))
    target.set_transform(_transform(primary.target_position_m))
    _draw_trail(vis[f"{ROOT}/trail"], com_paths[0][idx], TRAIL_RGB)

    if ghost is not None:
        g_idx = ghost.indices_at(times)
        g_viz = _load_robot(vis, robot, f"{GHOST}/robot")
        for geom in robot.visual_model.geometryObjects:
            node = g_viz.getViewerNodeName(geom, pin.GeometryType.VISUAL)
            vis[node].set_property("color", [*GHOST_RGB, style.ghost_opacity])
        _animate_robot(clips, g_viz, robot, ghost.configurations(robot, g_idx))
        _draw_trail(vis[f"{GHOST}/trail"], com_paths[1][g_idx], GHOST_TRAIL_RGB)

    vis.set_animation(clips.animation(), play=play, repetitions=1)
    return SceneInfo(times, centre, camera, ghost is not None)
