"""Load an aerial manipulator into Pinocchio: ``load_robot`` and the ``AerialRobot`` it returns.

The airframe is the root link on a free-flyer joint (configuration ``[x y z qx qy qz qw,
q_arm...]``, velocity in the body frame); every other joint is an arm joint named in the
rotor sidecar. Gravity is set from the sidecar (9.8 m/s^2 for the default robot).
"""

from __future__ import annotations

import importlib.metadata
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from aero_pin.arrays import real_vector, require_unit_quaternion
from aero_pin.exceptions import (
    InputTypeError,
    ModelFileNotFoundError,
    RobotModelError,
    UnknownNameError,
)
from aero_pin.io import read_text
from aero_pin.params import NominalVehicle
from aero_pin.robot.allocation import (
    allocation_matrix,
    control_rank,
    length_scale_m,
    require_controllable,
)
from aero_pin.robot.arm_tip import arm_tip_link
from aero_pin.robot.inertials import (
    require_airframe_inertia,
    require_airframe_mass,
    require_physical,
    require_well_formed,
)
from aero_pin.robot.sidecar import RotorSidecar, parse_sidecar, read_sidecar
from aero_pin.robot.urdf_generator import default_sidecar, generate_urdf

BASE_JOINT_ID = 1
"""Index of the free-flyer joint in every model ``load_robot`` builds."""

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
BORINOT_ROTORS = DATA_DIR / "borinot_flying_arm_2.rotors.toml"
"""The rotor sidecar the toolkit ships for example-robot-data's ``borinot_flying_arm_2``."""
HEXTILT_ROTORS = DATA_DIR / "hextilt_flying_arm_5.rotors.toml"
"""The rotor sidecar the toolkit ships for example-robot-data's ``hextilt_flying_arm_5``."""

EXAMPLE_ROBOTS: dict[str, tuple[str, Path]] = {
    "borinot": ("borinot_flying_arm_2.urdf", BORINOT_ROTORS),
    "hextilt": ("hextilt_flying_arm_5.urdf", HEXTILT_ROTORS),
}
"""example-robot-data robots the toolkit ships a sidecar for: name -> (URDF file, sidecar)."""


@dataclass(frozen=True, eq=False)
class AerialRobot:
    """A multirotor with an arm, as Pinocchio models plus the rotor layout.

    Attributes:
        name: robot name from the URDF.
        model: free-flyer model of the whole system (g set from the sidecar).
        arm_model: the same URDF on a fixed base (the airframe held level at the origin).
        visual_model: visual geometry for meshcat.
        urdf_xml: the URDF text the models were built from.
        sidecar: the rotor data.
        arm_joint_names: arm joints, in model order.
        arm_q_idx, arm_v_idx: their indices in q (nq) and v (nv).
        arm_root_joint_ids: arm joints whose parent is the airframe.
        rotor_frame_ids: frame ids of rotors 1..n.
        rotor_positions_m: rotor centres in the body frame (n, 3) [m].
        rotor_axes: thrust axes in the body frame (n, 3).
        airframe_com_m: the airframe's CoM in the base-link frame (3,) [m].
        airframe_mass_kg: airframe mass (without the arm) [kg].
        airframe_inertia_kg_m2: airframe inertia about its CoM (3, 3) [kg m^2].
        allocation: (6, n) thrusts -> body wrench about the airframe CoM.
        package_dirs: folders meshes are resolved against.
        source: how the robot was given: ``"default"``, ``"borinot"`` or the URDF's path
            (provenance only: a replay rebuilds the robot from ``urdf_xml`` and the sidecar,
            never from this path).
    """

    name: str
    model: pin.Model
    arm_model: pin.Model
    visual_model: pin.GeometryModel
    urdf_xml: str
    sidecar: RotorSidecar
    arm_joint_names: tuple[str, ...]
    arm_q_idx: np.ndarray
    arm_v_idx: np.ndarray
    arm_root_joint_ids: tuple[int, ...]
    rotor_frame_ids: tuple[int, ...]
    rotor_positions_m: np.ndarray
    rotor_axes: np.ndarray
    airframe_com_m: np.ndarray
    airframe_mass_kg: float
    airframe_inertia_kg_m2: np.ndarray
    allocation: np.ndarray
    package_dirs: tuple[str, ...]
    source: str = "default"

    def __repr__(self) -> str:
        """One line: name, source, rotors, arm joints and masses (not the Pinocchio models
        and the URDF text, which ``model`` and ``urdf_xml`` hold)."""
        return (
            f"AerialRobot({self.name!r}, source={self.source!r}, {self.n_rotors} rotors, "
            f"{self.n_arm} arm joints, mass {self.total_mass_kg:.4g} kg "
            f"(arm {self.arm_mass_kg:.3g} kg))"
        )

    @property
    def gravity_m_s2(self) -> float:
        """|g| [m/s^2]."""
        return float(np.linalg.norm(self.model.gravity.linear))

    @property
    def total_mass_kg(self) -> float:
        """m_T, airframe plus arm [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    @property
    def arm_mass_kg(self) -> float:
        """m1, the arm alone [kg]."""
        return self.total_mass_kg - self.airframe_mass_kg

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return len(self.arm_joint_names)

    def control_rank(self) -> int:
        """:func:`control_rank` of the allocation, torque rows over the longest rotor arm:
        4 when the rotors control thrust, roll, pitch and yaw independently."""
        return control_rank(
            self.allocation, length_scale_m(self.rotor_positions_m, self.airframe_com_m)
        )

    @property
    def n_rotors(self) -> int:
        """Number of rotors (the sidecar's; every rotor array is this wide)."""
        return len(self.sidecar.rotors)

    @property
    def spins(self) -> np.ndarray:
        """s_k of rotors 1..n."""
        return np.array([r.spin for r in self.sidecar.rotors], dtype=float)

    @property
    def thrust_limits_n(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-rotor (min, max) thrust [N]."""
        rotors = self.sidecar.rotors
        return (
            np.array([r.thrust_min_n for r in rotors]),
            np.array([r.thrust_max_n for r in rotors]),
        )

    def nominal_vehicle(self) -> NominalVehicle:
        """The channel model's vehicle: total mass, the airframe's principal inertia about its
        CoM (diagonal; off-diagonal products are outside the paper's model), gravity."""
        ixx, iyy, izz = (float(i) for i in np.diag(self.airframe_inertia_kg_m2))
        return NominalVehicle(self.total_mass_kg, (ixx, iyy, izz), self.gravity_m_s2)

    def configuration(
        self,
        position_m=(0.0, 0.0, 0.0),
        quaternion_xyzw=(0.0, 0.0, 0.0, 1.0),
        q_arm_rad=None,
    ) -> np.ndarray:
        """Full configuration q (nq,) from the base pose and arm angles (default zeros).

        NaN and inf pass through (a diverging simulation builds configurations too); the
        functions that compute with q (``reaction_wrench``, ``arm_terms``) refuse them.

        Raises:
            InputTypeError, DimensionError: not 3 / 4 / ``n_arm`` real numbers.
            QuaternionError: a finite quaternion whose norm is not 1 (within
                ``aero_pin.arrays.QUATERNION_TOLERANCE``).
        """
        q = np.zeros(self.model.nq)
        q[:3] = real_vector("position_m", position_m, 3, finite=False)
        quat = real_vector("quaternion_xyzw", quaternion_xyzw, 4, finite=False)
        if np.isfinite(quat).all():
            require_unit_quaternion("quaternion_xyzw", quat)
        q[3:7] = quat
        if q_arm_rad is not None:
            q[self.arm_q_idx] = real_vector(
                f"q_arm_rad (one angle per arm joint of {self.name!r})",
                q_arm_rad,
                self.n_arm,
                finite=False,
            )
        return q


def _path_argument(value: object, name: str) -> None:
    if not isinstance(value, str | os.PathLike):
        raise InputTypeError(
            f"{name} = {value!r} ({type(value).__name__}); give the path of a file (str or "
            "pathlib.Path), or None for the default"
        )


def _urdf_text(urdf: str | Path) -> tuple[str, Path]:
    path = Path(urdf)
    # a URDF in another encoding is read with replacement characters, as before: its XML
    # names and numbers are ASCII
    text = read_text(path, "URDF", errors="replace")
    _check_urdf_root(text, str(path))
    return text, path


def _check_urdf_root(text: str, where: str) -> None:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotModelError(f"{where}: malformed URDF XML: {exc}") from None
    if root.tag != "robot":
        raise RobotModelError(f"{where}: root element is <{root.tag}>; a URDF needs <robot>")


def default_sidecar_path(urdf_path: Path) -> Path:
    """The sidecar beside ``urdf_path`` (``<urdf>.rotors.toml``), or the shipped one for an
    example-robot-data robot of :data:`EXAMPLE_ROBOTS`; ModelFileNotFoundError otherwise."""
    candidate = urdf_path.with_suffix(".rotors.toml")
    if candidate.is_file():
        return candidate
    for urdf_name, sidecar in EXAMPLE_ROBOTS.values():
        if urdf_path.name == urdf_name:
            return sidecar
    raise ModelFileNotFoundError(
        f"no rotor sidecar given for {urdf_path} and {candidate} does not exist; "
        "pass rotors=PATH (--rotors PATH)"
    )


def _package_dirs_for(urdf_path: Path | None) -> tuple[str, ...]:
    """Folders that ``package://`` mesh paths resolve against (a URDF's share/ ancestor)."""
    if urdf_path is None:
        return ()
    dirs = [str(p) for p in urdf_path.resolve().parents if p.name == "share"]
    return tuple(dirs) or (str(urdf_path.resolve().parent),)


def _add_missing_rotor_frames(model: pin.Model, sidecar: RotorSidecar, where: str) -> None:
    for rotor in sidecar.rotors:
        if model.existFrame(rotor.frame):
            continue
        if rotor.parent_link is None:
            raise RobotModelError(
                f"{where}: the sidecar names rotor frame {rotor.frame!r}, which the URDF lacks "
                "(give parent_link and xyz_m in the sidecar to create it)"
            )
        if not model.existFrame(rotor.parent_link):
            raise RobotModelError(
                f"{where}: rotor {rotor.frame!r} has parent_link {rotor.parent_link!r}, "
                "which the URDF lacks"
            )
        parent = model.frames[model.getFrameId(rotor.parent_link)]
        local = pin.SE3(pin.rpy.rpyToMatrix(np.array(rotor.rpy_rad)), np.array(rotor.xyz_m))
        placement = parent.placement * local
        model.addFrame(
            pin.Frame(
                rotor.frame,
                parent.parentJoint,
                model.getFrameId(rotor.parent_link),
                placement,
                pin.FrameType.OP_FRAME,
            )
        )


@contextmanager
def quiet_urdfdom() -> Iterator[None]:
    """Hold back what urdfdom prints on the C stderr while a model is built (its warnings
    about inertials read as 0 and the like): the toolkit reports such faults itself, in one
    line. Nothing is held back when stderr is not a real file descriptor."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _build_models(urdf_xml: str, package_dirs: tuple[str, ...], where: str):
    try:
        with quiet_urdfdom():
            model = pin.buildModelFromXML(urdf_xml, pin.JointModelFreeFlyer())
            arm_model = pin.buildModelFromXML(urdf_xml)
            visual = pin.buildGeomFromUrdfString(
                model, urdf_xml, pin.GeometryType.VISUAL, package_dirs=list(package_dirs)
            )
    except (RuntimeError, ValueError) as exc:
        raise RobotModelError(f"{where}: Pinocchio could not build the model: {exc}") from None
    return model, arm_model, visual


def _joint_indices(model: pin.Model, sidecar: RotorSidecar, where: str):
    names = [model.names[j] for j in range(2, model.njoints)]
    for name in sidecar.arm_joints:
        if name not in names:
            raise UnknownNameError(
                f"{where}: arm joint {name!r} is not in the URDF; its joints are: "
                f"{', '.join(names) or '(none)'}"
            )
    if sorted(names) != sorted(sidecar.arm_joints):
        extra = sorted(set(names) - set(sidecar.arm_joints))
        raise RobotModelError(
            f"{where}: the URDF has joints the sidecar does not list as arm joints: {extra}"
        )
    ids = [model.getJointId(n) for n in names]
    for j in ids:
        if model.joints[j].nq != 1 or model.joints[j].nv != 1:
            raise RobotModelError(
                f"{where}: arm joint {model.names[j]!r} has nq={model.joints[j].nq}; aero_pin "
                "needs 1-DOF arm joints (use type 'revolute', not 'continuous')"
            )
        if not is_revolute(model.joints[j]):
            raise RobotModelError(
                f"{where}: arm joint {model.names[j]!r} is a {joint_kind(model.joints[j])} "
                "joint; aero_pin's arm joints are revolute (their motion is given in radians)"
            )
    q_idx = np.array([model.joints[j].idx_q for j in ids], dtype=int)
    v_idx = np.array([model.joints[j].idx_v for j in ids], dtype=int)
    roots = tuple(j for j in ids if model.parents[j] == BASE_JOINT_ID)
    return tuple(names), q_idx, v_idx, roots


def is_revolute(joint: pin.JointModel) -> bool:
    """Whether a Pinocchio joint is a 1-DOF revolute joint (about an axis, bounded)."""
    return joint.nq == 1 and joint.shortname().startswith(("JointModelR", "JointModelRevolute"))


def joint_kind(joint: pin.JointModel) -> str:
    """A joint's kind in words (``prismatic``, ``helical``, ...), for messages."""
    name = joint.shortname()
    for prefix, kind in (("JointModelP", "prismatic"), ("JointModelH", "helical")):
        if name.startswith(prefix):
            return kind
    return name.removeprefix("JointModel")


def _rotor_layout(model: pin.Model, sidecar: RotorSidecar, where: str):
    data = model.createData()
    q0 = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q0)
    ids, positions, axes = [], [], []
    for rotor in sidecar.rotors:
        fid = model.getFrameId(rotor.frame)
        if model.frames[fid].parentJoint != BASE_JOINT_ID:
            raise RobotModelError(
                f"{where}: rotor frame {rotor.frame!r} is not fixed to the airframe "
                f"{sidecar.base_link!r}"
            )
        placement = data.oMf[fid]
        ids.append(fid)
        positions.append(placement.translation.copy())
        axes.append(placement.rotation[:, 2].copy())
    return tuple(ids), np.array(positions), np.array(axes)


def load_robot(
    urdf: str | Path | None = None,
    rotors: str | Path | None = None,
    *,
    check_physical: bool = True,
) -> AerialRobot:
    """Load an aerial manipulator.

    Args:
        urdf: path to a URDF; None loads the toolkit's default hexarotor with its 2-DOF arm
            (built from the generator, identical to ``urdf/aero_pin_hexarotor.urdf``).
        rotors: path to its rotor sidecar; None looks for ``<urdf>.rotors.toml`` beside the
            URDF (and the shipped sidecar for example-robot-data's ``borinot_flying_arm_2``).
        check_physical: refuse inertials no body can have (``aero_pin.robot.inertials``);
            ``aero-pin validate`` turns it off to report them as failed checks instead.

    Raises:
        InputTypeError: ``urdf`` or ``rotors`` is not a path.
        ModelFileNotFoundError: a path does not exist.
        FileAccessError: a file cannot be read (permission, I/O error, a name too long).
        RobotModelError: malformed XML or sidecar, rotor frames missing, an allocation that
            cannot control thrust, roll, pitch and yaw (rank below 4).
        NonPhysicalModelError: a mass or inertia no body can have (with ``check_physical``).
        UnknownNameError: the sidecar names joints the URDF lacks.
    """
    if urdf is not None:
        _path_argument(urdf, "urdf")
    if rotors is not None:
        _path_argument(rotors, "rotors")
    if urdf is None:
        urdf_xml, urdf_path, where = generate_urdf(), None, "default robot"
        sidecar = read_sidecar(rotors) if rotors is not None else default_sidecar()
        source = "default" if rotors is None else f"default URDF, sidecar {rotors}"
    else:
        urdf_xml, urdf_path = _urdf_text(urdf)
        where = source = str(urdf_path)
        sidecar = read_sidecar(rotors if rotors is not None else default_sidecar_path(urdf_path))
    return assemble_robot(
        urdf_xml, sidecar, _package_dirs_for(urdf_path), where, source, check_physical
    )


def load_robot_from_text(
    urdf_xml: str,
    sidecar_toml: str,
    package_dirs: tuple[str, ...] = (),
    source: str = "text",
) -> AerialRobot:
    """A robot from the text of its URDF and sidecar (how a result's run spec rebuilds it).

    Args:
        urdf_xml: the URDF document.
        sidecar_toml: the rotor sidecar document.
        package_dirs: folders ``package://`` meshes resolve against.
        source: provenance recorded on the robot (and quoted in errors).

    Raises:
        RobotModelError: malformed XML or sidecar, or the two disagree.
    """
    _check_urdf_root(urdf_xml, source)
    sidecar = parse_sidecar(sidecar_toml, f"{source} (sidecar)")
    return assemble_robot(urdf_xml, sidecar, tuple(package_dirs), source, source)


def assemble_robot(
    urdf_xml: str,
    sidecar: RotorSidecar,
    package_dirs: tuple[str, ...],
    where: str,
    source: str,
    check_physical: bool = True,
) -> AerialRobot:
    """Build the Pinocchio models of ``urdf_xml`` and check them against ``sidecar`` (and,
    with ``check_physical``, its inertials before Pinocchio reads them and the allocation's
    rank on thrust and the three torques; ``aero-pin validate`` reports both as checks)."""
    require_well_formed(urdf_xml, where)
    if check_physical:
        require_physical(urdf_xml, where)
    model, arm_model, visual = _build_models(urdf_xml, package_dirs, where)
    if sidecar.robot != model.name:
        raise RobotModelError(
            f"{where}: the sidecar was written for robot {sidecar.robot!r}, but the URDF is "
            f"robot {model.name!r}; give the sidecar of this URDF"
        )
    root_link = model.frames[model.getFrameId(model.names[BASE_JOINT_ID])]
    if not model.existFrame(sidecar.base_link) or (
        model.frames[model.getFrameId(sidecar.base_link)].parentJoint != BASE_JOINT_ID
    ):
        raise RobotModelError(
            f"{where}: sidecar base_link {sidecar.base_link!r} is not the URDF's root link"
            f" (the free-flyer carries {root_link.name!r})"
        )
    gravity = np.array([0.0, 0.0, -sidecar.gravity_m_s2])
    model.gravity = pin.Motion(gravity, np.zeros(3))
    arm_model.gravity = pin.Motion(gravity, np.zeros(3))
    _add_missing_rotor_frames(model, sidecar, where)
    arm_names, q_idx, v_idx, roots = _joint_indices(model, sidecar, where)
    if sidecar.arm_tip_link is not None:  # a named tip must be a link the arm carries
        arm_tip_link(urdf_xml, sidecar.arm_joints, sidecar.arm_tip_link, where)
    rotor_ids, positions, axes = _rotor_layout(model, sidecar, where)
    body = model.inertias[BASE_JOINT_ID]
    if check_physical:
        require_airframe_mass(float(body.mass), sidecar.base_link, where)
        require_airframe_inertia(body.inertia, sidecar.base_link, where)
    com = body.lever.copy()
    alloc = allocation_matrix(
        positions,
        axes,
        [r.spin for r in sidecar.rotors],
        sidecar.yaw_moment_coeff_m,
        about_point_m=com,
    )
    if check_physical:
        require_controllable(alloc, length_scale_m(positions, com), where)
    return AerialRobot(
        name=model.name,
        model=model,
        arm_model=arm_model,
        visual_model=visual,
        urdf_xml=urdf_xml,
        sidecar=sidecar,
        arm_joint_names=arm_names,
        arm_q_idx=q_idx,
        arm_v_idx=v_idx,
        arm_root_joint_ids=roots,
        rotor_frame_ids=rotor_ids,
        rotor_positions_m=positions,
        rotor_axes=axes,
        airframe_com_m=com,
        airframe_mass_kg=float(body.mass),
        airframe_inertia_kg_m2=body.inertia.copy(),
        allocation=alloc,
        package_dirs=package_dirs,
        source=source,
    )


def example_robot_urdf_path(name: str) -> Path:
    """Path of the URDF of :data:`EXAMPLE_ROBOTS` ``name`` in the installed example-robot-data.

    Raises:
        UnknownNameError: ``name`` is not in :data:`EXAMPLE_ROBOTS` (they are listed).
        ModelFileNotFoundError: example-robot-data is missing or lacks the file.
    """
    if name not in EXAMPLE_ROBOTS:
        raise UnknownNameError(
            f"unknown example-robot-data robot {name!r}; known: {', '.join(EXAMPLE_ROBOTS)}"
        )
    urdf_name = EXAMPLE_ROBOTS[name][0]
    try:
        files = importlib.metadata.distribution("example-robot-data").files or []
    except importlib.metadata.PackageNotFoundError:
        raise ModelFileNotFoundError(
            "example-robot-data is not installed; pip install example-robot-data"
        ) from None
    for f in files:
        if f.name == urdf_name:
            return Path(f.locate()).resolve()
    raise ModelFileNotFoundError(f"example-robot-data does not ship {urdf_name}")


def load_example_robot(name: str) -> AerialRobot:
    """:data:`EXAMPLE_ROBOTS` ``name`` with the toolkit's sidecar; its source is ``name``."""
    urdf = example_robot_urdf_path(name)
    return replace(load_robot(urdf, EXAMPLE_ROBOTS[name][1]), source=name)


def borinot_urdf_path() -> Path:
    """Path of example-robot-data's ``borinot_flying_arm_2.urdf`` in the installed package."""
    return example_robot_urdf_path("borinot")


def load_borinot() -> AerialRobot:
    """example-robot-data's ``borinot_flying_arm_2`` with the toolkit's rotor sidecar."""
    return load_example_robot("borinot")


def load_hextilt() -> AerialRobot:
    """example-robot-data's ``hextilt_flying_arm_5`` (tilted rotors, a 5-joint arm) with the
    toolkit's rotor sidecar (docs/design.md 2.5)."""
    return load_example_robot("hextilt")


def require_robot(robot: object, where: str) -> None:
    """Refuse anything but a loaded :class:`AerialRobot`.

    Raises:
        InputTypeError: naming what was given.
    """
    if not isinstance(robot, AerialRobot):
        raise InputTypeError(
            f"{where}: robot = {robot!r} ({type(robot).__name__}); need an AerialRobot "
            "(aero_pin.load_robot())"
        )
