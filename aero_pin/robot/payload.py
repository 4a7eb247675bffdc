"""A point-mass payload carried at the arm's tip, for any robot.

:func:`with_tip_payload` adds to the robot's URDF text a link holding only a point mass (a
mass, no rotational inertia) and a fixed joint that hangs it from the arm's tip link
(:func:`aero_pin.robot.arm_tip.arm_tip_link`) at the tip link's origin, then builds the robot
again from that text: Pinocchio merges the new link into the tip's body, so every model the
toolkit derives (the multibody plant, the cascade's nominal model, the hover trim, the
allocation's CoM) is the loaded robot's. The rest of the URDF text is kept byte for byte, so a
run's robot record shows the payload as the block added before ``</robot>``.

On the toolkit's generated robot this is its ``tip_mass_kg`` raised by the payload (the
generator's tip mass is a point mass at ``arm_tip``'s origin).
"""

from __future__ import annotations

import math

from aero_pin.exceptions import ConfigError, RobotModelError
from aero_pin.robot.arm_tip import LinkTree, arm_tip_link
from aero_pin.robot.loader import AerialRobot, assemble_robot

PAYLOAD_LINK = "aero_pin_tip_payload"
"""The name of the payload's link (numbered ``_2``, ``_3``... when a robot already has one)."""


def _payload_block(link: str, tip: str, mass_kg: float) -> str:
    return (
        f'  <link name="{link}">\n'
        "    <inertial>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{mass_kg!r}"/>\n'
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>\n'
        "    </inertial>\n"
        "  </link>\n"
        f'  <joint name="{link}_joint" type="fixed">\n'
        f'    <parent link="{tip}"/>\n'
        f'    <child link="{link}"/>\n'
        '    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        "  </joint>\n"
    )


def tip_payload_urdf(urdf_xml: str, tip_link: str, mass_kg: float, where: str = "URDF") -> str:
    """``urdf_xml`` with a point mass of ``mass_kg`` [kg] fixed at ``tip_link``'s origin.

    Raises:
        RobotModelError: the text is not XML or has no ``</robot>`` to insert before.
        ConfigError: ``tip_link`` is not a link of the URDF.
    """
    tree = LinkTree.of(urdf_xml, where)
    if tip_link not in tree.links:
        raise ConfigError(f"{where}: no link {tip_link!r} to carry the payload")
    taken = set(tree.links)
    link, k = PAYLOAD_LINK, 1
    while link in taken:
        k += 1
        link = f"{PAYLOAD_LINK}_{k}"
    end = urdf_xml.rfind("</robot>")
    return urdf_xml[:end] + _payload_block(link, tip_link, mass_kg) + urdf_xml[end:]


def require_payload_mass(mass_kg: object) -> float:
    """``mass_kg`` as a float when it is a finite number >= 0 [kg].

    Raises:
        ConfigError: naming the value and what is allowed.
    """
    ok = isinstance(mass_kg, int | float) and not isinstance(mass_kg, bool)
    if not ok or not math.isfinite(float(mass_kg)) or float(mass_kg) < 0:  # type: ignore[arg-type]
        raise ConfigError(f"payload mass = {mass_kg!r}; need a finite number >= 0 [kg]")
    return float(mass_kg)  # type: ignore[arg-type]


def robot_tip_link(robot: AerialRobot) -> str:
    """The link ``robot`` carries a tip payload at (:func:`~aero_pin.robot.arm_tip.arm_tip_link`).

    Raises:
        RobotModelError: the robot has no arm, or several candidate tips and no
            ``arm_tip_link`` in its sidecar.
    """
    tip = arm_tip_link(
        robot.urdf_xml, robot.sidecar.arm_joints, robot.sidecar.arm_tip_link, robot.source
    )
    if tip is None:
        raise RobotModelError(f"{robot.name} has no arm to carry a tip payload")
    return tip


def payload_unavailable(robot: AerialRobot) -> str | None:
    """None when ``robot`` has an arm tip to carry a payload at, else why not (one line)."""
    try:
        robot_tip_link(robot)
    except RobotModelError as exc:
        return str(exc)
    return None


def with_tip_payload(robot: AerialRobot, mass_kg: float) -> AerialRobot:
    """``robot`` carrying a point mass of ``mass_kg`` [kg] at its arm's tip (module
    docstring); ``robot`` itself when the mass is 0. Its source reads
    ``"<source> + <mass> kg at <tip link>"``.

    Raises:
        ConfigError: the mass is not a finite number >= 0.
        RobotModelError: the robot has no arm tip (:func:`robot_tip_link`).
    """
    mass = require_payload_mass(mass_kg)
    if mass == 0:
        return robot
    tip = robot_tip_link(robot)
    source = f"{robot.source} + {mass:g} kg at {tip}"
    urdf = tip_payload_urdf(robot.urdf_xml, tip, mass, source)
    return assemble_robot(urdf, robot.sidecar, robot.package_dirs, source, source)
