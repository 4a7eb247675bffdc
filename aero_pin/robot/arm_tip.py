"""The arm's tip: the URDF link whose origin is the point a payload is carried at.

The sidecar may name it (``arm_tip_link``); otherwise it is found in the URDF's link tree:
the links no joint hangs from (the leaves) that a *last* arm joint carries, a last arm joint
being one with no arm joint below it. A serial arm ending in an end-effector link (the
toolkit's ``arm_tip``, Borinot's ``flying_arm_2__ee``, the hextilt's ``flying_arm_5__gripper``)
has exactly one such leaf. An arm that branches, or a last link that carries two leaves (two
fingers, a camera beside the gripper), has several: the sidecar then has to name the tip.

The tip is read from the URDF text (links and joints), not from Pinocchio's model, which
merges the links joined by fixed joints into frames: the payload is added to the same text
(:mod:`aero_pin.robot.payload`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from aero_pin.exceptions import RobotModelError


@dataclass(frozen=True)
class LinkTree:
    """A URDF's kinematic tree, by name.

    Attributes:
        links: every link, in document order.
        joint_parent: joint -> its parent link.
        joint_child: joint -> its child link.
    """

    links: tuple[str, ...]
    joint_parent: dict[str, str]
    joint_child: dict[str, str]

    @classmethod
    def of(cls, urdf_xml: str, where: str) -> LinkTree:
        """The tree of the URDF text ``urdf_xml`` (``where`` names it in messages).

        Raises:
            RobotModelError: the text is not XML, or a joint lacks its parent or child.
        """
        try:
            root = ET.fromstring(urdf_xml)
        except ET.ParseError as exc:
            raise RobotModelError(f"{where}: the URDF is not well-formed XML ({exc})") from None
        links = tuple(str(link.get("name")) for link in root.findall("link"))
        joint_parent, joint_child = {}, {}
        for joint in root.findall("joint"):
            name = str(joint.get("name"))
            parent, child = joint.find("parent"), joint.find("child")
            if parent is None or child is None:
                raise RobotModelError(f"{where}: joint {name!r} lacks its <parent> or <child>")
            joint_parent[name] = str(parent.get("link"))
            joint_child[name] = str(child.get("link"))
        return cls(links, joint_parent, joint_child)

    def below(self, link: str) -> list[str]:
        """``link`` and every link under it, depth first."""
        out, stack = [], [link]
        while stack:
            current = stack.pop()
            out.append(current)
            stack += [c for j, c in self.joint_child.items() if self.joint_parent[j] == current]
        return out

    def is_leaf(self, link: str) -> bool:
        """Whether no joint hangs from ``link``."""
        return link not in self.joint_parent.values()


def _carried_by(tree: LinkTree, arm_joints: tuple[str, ...]) -> dict[str, list[str]]:
    """Each arm joint -> the links it carries (its child link and every link under it)."""
    return {j: tree.below(tree.joint_child[j]) for j in arm_joints if j in tree.joint_child}


def arm_tip_link(
    urdf_xml: str, arm_joints: tuple[str, ...], named: str | None, where: str
) -> str | None:
    """The arm's tip link (module docstring), or None for a robot with no arm joints.

    Args:
        urdf_xml: the URDF text.
        arm_joints: the sidecar's arm joints.
        named: the sidecar's ``arm_tip_link``, or None to find the tip in the tree.
        where: names the robot in messages.

    Raises:
        RobotModelError: ``named`` is not a link the arm carries, a robot with no arm names
            a tip, or the tree has several candidate tips and the sidecar names none.
    """
    tree = LinkTree.of(urdf_xml, where)
    carried = _carried_by(tree, arm_joints)
    if not arm_joints:
        if named is not None:
            raise RobotModelError(
                f"{where}: the sidecar names arm_tip_link = {named!r}, but lists no arm joints"
            )
        return None
    if named is not None:
        on_arm = sorted({link for links in carried.values() for link in links})
        if named not in on_arm:
            raise RobotModelError(
                f"{where}: arm_tip_link = {named!r} is not a link the arm carries; the arm's "
                f"links are: {', '.join(on_arm)}"
            )
        return named
    arm_links = {j: set(links) for j, links in carried.items()}
    last = [
        j
        for j in carried
        if not any(tree.joint_child[k] in arm_links[j] for k in carried if k != j)
    ]
    leaves = sorted({link for j in last for link in carried[j] if tree.is_leaf(link)})
    if len(leaves) != 1:
        raise RobotModelError(
            f"{where}: the arm ends in {len(leaves)} leaf links ({', '.join(leaves)}); name its "
            'tip in the sidecar: arm_tip_link = "LINK" (the link whose origin is the tip)'
        )
    return leaves[0]
