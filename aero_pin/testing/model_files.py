"""The model against its rotor sidecar: names, the base link, the rotor count.

``check_sidecar_matches_urdf`` works on a loaded robot or, before loading, on the two files:
``load_robot`` refuses a sidecar that names a frame the URDF lacks, and this check is how
``aero-pin validate`` reports every such mismatch at once, by name, instead of the first.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import overload

import pinocchio as pin

from aero_pin.exceptions import ModelFileNotFoundError, RobotModelError
from aero_pin.io import read_text
from aero_pin.robot.arm_tip import arm_tip_link
from aero_pin.robot.loader import (
    BASE_JOINT_ID,
    AerialRobot,
    default_sidecar_path,
    is_revolute,
    joint_kind,
    quiet_urdfdom,
)
from aero_pin.robot.sidecar import RotorSidecar, read_sidecar
from aero_pin.robot.urdf_generator import default_sidecar, generate_urdf
from aero_pin.testing.result import CheckResult, asserting


def _read_urdf(path: Path) -> str:
    text = read_text(path, "URDF", errors="replace")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotModelError(f"{path}: malformed URDF XML: {exc}") from None
    if root.tag != "robot":
        raise RobotModelError(f"{path}: root element is <{root.tag}>; a URDF needs <robot>")
    return text


def _inputs(
    robot_or_urdf: AerialRobot | str | Path | None, rotors: str | Path | None
) -> tuple[str, RotorSidecar, AerialRobot | None]:
    if isinstance(robot_or_urdf, AerialRobot):
        return robot_or_urdf.urdf_xml, robot_or_urdf.sidecar, robot_or_urdf
    if robot_or_urdf is None:
        sidecar = read_sidecar(rotors) if rotors is not None else default_sidecar()
        return generate_urdf(), sidecar, None
    urdf_path = Path(robot_or_urdf)
    xml = _read_urdf(urdf_path)
    return xml, read_sidecar(resolve_sidecar_path(urdf_path, rotors)), None


@overload
def resolve_sidecar_path(urdf: str | Path, rotors: str | Path | None) -> Path: ...
@overload
def resolve_sidecar_path(urdf: None, rotors: str | Path | None) -> Path | None: ...
def resolve_sidecar_path(urdf: str | Path | None, rotors: str | Path | None) -> Path | None:
    """The sidecar ``load_robot(urdf, rotors)`` reads (None: the default robot's, generated)."""
    if urdf is not None and not Path(urdf).is_file():
        raise ModelFileNotFoundError(f"URDF not found: {urdf}")
    if rotors is not None:
        return Path(rotors)
    if urdf is None:
        return None
    return default_sidecar_path(Path(urdf))


def _root_link(urdf_xml: str) -> str | None:
    root = ET.fromstring(urdf_xml)
    links = [link.get("name") for link in root.iter("link")]
    children = {c.get("link") for joint in root.iter("joint") for c in joint.iter("child")}
    roots = [name for name in links if name not in children]
    return roots[0] if len(roots) == 1 else None


def check_sidecar_matches_urdf(
    robot_or_urdf: AerialRobot | str | Path | None, rotors: str | Path | None = None
) -> CheckResult:
    """Every frame and joint the sidecar names exists, the base is the free-flyer's link, and
    the rotor count is as stated.

    Args:
        robot_or_urdf: a loaded robot, or the path of a URDF (None: the default robot's).
        rotors: with a path: its sidecar (default ``<urdf>.rotors.toml``).

    Raises:
        ModelFileNotFoundError, RobotModelError: a file is missing or malformed (bad input,
            not a failed check).
    """
    urdf_xml, sidecar, robot = _inputs(robot_or_urdf, rotors)
    checked = (
        "the sidecar's base link is the URDF's root (the free-flyer's link), its arm joints are "
        "the URDF's movable 1-DOF joints, each rotor frame exists on the airframe, "
        "and the loaded robot has one rotor column per rotor the sidecar lists"
    )
    try:
        with quiet_urdfdom():
            model = pin.buildModelFromXML(urdf_xml, pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise RobotModelError(f"Pinocchio could not build the URDF: {exc}") from None
    problems: list[tuple[str, str]] = []  # (culprit, sentence)
    if sidecar.robot != model.name:
        problems.append(
            (
                sidecar.robot,
                f"the sidecar was written for robot {sidecar.robot!r}, but the URDF is robot "
                f"{model.name!r}",
            )
        )
    root = _root_link(urdf_xml)
    if sidecar.base_link != root:
        problems.append(
            (
                sidecar.base_link,
                f"the sidecar's base_link {sidecar.base_link!r} is not the URDF's root link "
                f"{root!r}, which the free-flyer carries",
            )
        )
    joints = [model.names[j] for j in range(BASE_JOINT_ID + 1, model.njoints)]
    for name in sidecar.arm_joints:
        if name not in joints:
            problems.append(
                (
                    name,
                    f"arm joint {name!r} named in the sidecar is not a movable joint of the "
                    f"URDF (its movable joints: {', '.join(joints) or 'none'})",
                )
            )
    for name in joints:
        j = model.getJointId(name)
        if name not in sidecar.arm_joints:
            problems.append(
                (name, f"the URDF's movable joint {name!r} is not listed in arm_joints")
            )
        elif model.joints[j].nq != 1 or model.joints[j].nv != 1:
            problems.append(
                (
                    name,
                    f"arm joint {name!r} has nq={model.joints[j].nq}, nv={model.joints[j].nv}; "
                    "arm joints must be 1-DOF revolute joints",
                )
            )
        elif not is_revolute(model.joints[j]):
            problems.append(
                (
                    name,
                    f"arm joint {name!r} is a {joint_kind(model.joints[j])} joint; arm joints "
                    "must be revolute (their motion is given in radians)",
                )
            )
    frame_names = [f.name for f in model.frames]
    for k, rotor in enumerate(sidecar.rotors, start=1):
        where = f"rotor {k} ({rotor.frame!r})"
        if model.existFrame(rotor.frame):
            frame = model.frames[model.getFrameId(rotor.frame)]
            if frame.parentJoint != BASE_JOINT_ID:
                problems.append(
                    (
                        rotor.frame,
                        f"{where} is not fixed to the airframe {sidecar.base_link!r}: it moves "
                        f"with joint {model.names[frame.parentJoint]!r}",
                    )
                )
        elif rotor.parent_link is None:
            problems.append(
                (
                    rotor.frame,
                    f"{where}: frame {rotor.frame!r} named in the sidecar is missing "
                    "from the URDF, and the sidecar gives no parent_link/xyz_m to create it",
                )
            )
        elif not model.existFrame(rotor.parent_link):
            problems.append(
                (
                    rotor.frame,
                    f"{where}: its parent_link {rotor.parent_link!r} is missing from the URDF",
                )
            )
        elif model.frames[model.getFrameId(rotor.parent_link)].parentJoint != BASE_JOINT_ID:
            problems.append(
                (
                    rotor.frame,
                    f"{where}: its parent_link {rotor.parent_link!r} is not fixed to the airframe",
                )
            )
    if robot is not None:
        n_cols = robot.allocation.shape[1]
        if len(robot.rotor_frame_ids) != len(sidecar.rotors) or n_cols != len(sidecar.rotors):
            problems.append(
                (
                    robot.name,
                    f"the loaded robot has {len(robot.rotor_frame_ids)} rotor frames "
                    f"and {n_cols} allocation columns for {len(sidecar.rotors)} rotors",
                )
            )
    tip, tip_unresolved = None, None
    try:
        tip = arm_tip_link(urdf_xml, sidecar.arm_joints, sidecar.arm_tip_link, "the sidecar")
    except RobotModelError as exc:  # a named tip is a mismatch; several leaves are a note
        if sidecar.arm_tip_link is not None:
            problems.append((sidecar.arm_tip_link, str(exc)))
        tip_unresolved = str(exc)
    created = [r.frame for r in sidecar.rotors if r.frame not in frame_names]
    details = {
        "urdf_robot": ET.fromstring(urdf_xml).get("name"),
        "sidecar_robot": sidecar.robot,
        "root_link": root,
        "arm_joints": list(sidecar.arm_joints),
        "rotor_frames": [r.frame for r in sidecar.rotors],
        "rotor_frames_created_from_sidecar": created,
        "arm_tip_link": tip,
        "arm_tip_unresolved": tip_unresolved,
    }
    if problems:
        culprits = tuple(dict.fromkeys(c for c, _ in problems))
        message = "; ".join(s for _, s in problems)
        return CheckResult(
            "sidecar_matches_urdf",
            checked,
            float(len(problems)),
            0.0,
            "mismatches",
            False,
            message,
            culprits,
            details,
        )
    made = f" ({len(created)} of them created from the sidecar's placements)" if created else ""
    message = (
        f"base {sidecar.base_link!r} is the free-flyer's link; arm joints "
        f"{', '.join(sidecar.arm_joints) or '(none)'} exist and are 1-DOF; "
        f"{len(sidecar.rotors)} rotor frames on the airframe as stated{made}"
        + (f"; the arm's tip (where a payload is carried) is link {tip!r}" if tip else "")
    )
    return CheckResult(
        "sidecar_matches_urdf", checked, 0.0, 0.0, "mismatches", True, message, (), details
    )


assert_sidecar_matches_urdf = asserting(check_sidecar_matches_urdf)
