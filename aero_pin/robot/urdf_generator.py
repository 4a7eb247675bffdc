"""Generate the URDF of a multirotor with the 2-DOF arm, and its rotor sidecar.

The generator is the source of truth for the default robot (the hexarotor) and the shipped
quadrotor and octorotor: ``urdf/`` holds its output, and a test proves the committed files
equal it. Variants (arm mass, link lengths, mount offset, rotor radius, rotor count, spin
pattern, coaxial pairs) are one call away::

    from aero_pin.params import VehicleParams, ArmParams
    xml = generate_urdf(VehicleParams(arm=ArmParams(tip_mass_kg=0.5)))
    quad = generate_urdf(VehicleParams(rotor_count=4))

Geometry (FLU body frame, origin at the airframe CoM): rotor k at the azimuth and height of
:class:`~aero_pin.params.VehicleParams` (the hexarotor: 180 deg + 60 deg (k - 1)), radius l,
thrust along +z; shoulder ``mount_below_com_m`` below the CoM; both arm joints revolute
about +y, q = 0 hanging straight down, q > 0 swinging the arm towards -x; massless links
with point masses at the elbow and the tip.

``arm_joints=n`` builds the same planar arm with n joints (:func:`arm_links`): n = 2 is the
arm above; any other n splits its reach L1 + L2 and its mass m1 into n equal links, each
with its point mass at its far end.
"""

from __future__ import annotations

import math
from pathlib import Path

from aero_pin.exceptions import ConfigError
from aero_pin.params import VehicleParams
from aero_pin.robot.sidecar import RotorSidecar, RotorSpec, format_sidecar

ROBOT_NAME = "aero_pin_hexarotor"
"""The default robot's name (six rotors in one plane)."""
_PLANAR_NAMES = {4: "quadrotor", 6: "hexarotor", 8: "octorotor"}
BASE_LINK = "base_link"
ARM_JOINTS = ("arm_joint_1", "arm_joint_2")
"""The default robot's arm joints."""
TIP_FRAME = "arm_tip"

_BODY_RADIUS_M = 0.12
_BODY_HEIGHT_M = 0.06
_PROP_RADIUS_M = 0.15
_LINK_RADIUS_M = 0.012


def _f(x: float) -> str:
    """Format a float reproducibly (shortest round-trip repr, no '-0')."""
    x = 0.0 if abs(x) < 1e-15 else x
    return repr(float(x))


def _xyz(x: float, y: float, z: float) -> str:
    return f"{_f(x)} {_f(y)} {_f(z)}"


def robot_name(params: VehicleParams) -> str:
    """The generated robot's name: ``aero_pin_hexarotor`` for six rotors in one plane,
    ``aero_pin_quadrotor`` / ``aero_pin_octorotor``, ``aero_pin_coaxial_<n>`` for coaxial
    pairs, ``aero_pin_<n>_rotor`` otherwise."""
    n = params.rotor_count
    if params.coaxial:
        return f"aero_pin_coaxial_{n}"
    return f"aero_pin_{_PLANAR_NAMES[n]}" if n in _PLANAR_NAMES else f"aero_pin_{n}_rotor"


def rotor_positions_m(params: VehicleParams) -> list[tuple[float, float, float]]:
    """Rotor centres in the body frame [m], rotors 1..n."""
    r = params.rotor_radius_m
    return [
        (r * math.cos(a), r * math.sin(a), z)
        for a, z in zip(params.rotor_azimuths_rad, params.rotor_heights_m, strict=True)
    ]


def arm_joint_names(arm_joints: int = 2) -> tuple[str, ...]:
    """Names of the generated arm's joints: ``arm_joint_1`` .. ``arm_joint_n``."""
    return tuple(f"arm_joint_{i}" for i in range(1, arm_joints + 1))


def arm_links(params: VehicleParams, arm_joints: int = 2) -> tuple[tuple[float, float], ...]:
    """(length [m], point mass at its far end [kg]) of each arm link, shoulder first.

    Two joints: (L1, elbow mass), (L2, tip mass). Any other count n >= 1: n links of
    (L1 + L2) / n carrying m1 / n each (the same reach and mass).

    Raises:
        ConfigError: ``arm_joints`` is not an integer >= 1.
    """
    if isinstance(arm_joints, bool) or not isinstance(arm_joints, int) or arm_joints < 1:
        raise ConfigError(f"arm_joints = {arm_joints!r}; need an integer >= 1")
    arm = params.arm
    if arm_joints == 2:
        return ((arm.link1_m, arm.elbow_mass_kg), (arm.link2_m, arm.tip_mass_kg))
    reach = arm.link1_m + arm.link2_m
    return ((reach / arm_joints, arm.mass_kg / arm_joints),) * arm_joints


def _inertial(mass_kg: float, xyz: tuple[float, float, float], diag: tuple[float, ...]) -> str:
    ixx, iyy, izz = diag
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_xyz(*xyz)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(mass_kg)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0.0" ixz="0.0" iyy="{_f(iyy)}" iyz="0.0" '
        f'izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
    )


def _visual(
    geometry: str, xyz: tuple[float, float, float], material: str, rpy: str = "0 0 0"
) -> str:
    return (
        "    <visual>\n"
        f'      <origin xyz="{_xyz(*xyz)}" rpy="{rpy}"/>\n'
        f"      <geometry>{geometry}</geometry>\n"
        f'      <material name="{material}"/>\n'
        "    </visual>\n"
    )


def _material(name: str, rgba: str) -> str:
    return f'  <material name="{name}"><color rgba="{rgba}"/></material>\n'


def _fixed_joint(name: str, parent: str, child: str, xyz: tuple[float, float, float]) -> str:
    return (
        f'  <joint name="{name}" type="fixed">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_xyz(*xyz)}" rpy="0 0 0"/>\n'
        "  </joint>\n"
    )


def _revolute_joint(name: str, parent: str, child: str, xyz: tuple[float, float, float]) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_xyz(*xyz)}" rpy="0 0 0"/>\n'
        '    <axis xyz="0 1 0"/>\n'
        f'    <limit lower="{_f(-math.pi)}" upper="{_f(math.pi)}" '
        'effort="100.0" velocity="100.0"/>\n'
        "  </joint>\n"
    )


def generate_urdf(params: VehicleParams | None = None, *, arm_joints: int = 2) -> str:
    """URDF text of the multirotor with its arm, for ``params`` (defaults: docs/design.md 2.1).

    ``arm_joints``: the arm's joint count (:func:`arm_links`; 2 is the default robot).

    Returns:
        The URDF document as a string (deterministic: the same params give the same bytes).
    """
    p = params or VehicleParams()
    arm = p.arm
    ixx, iyy, izz = p.inertia_kg_m2
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by aero_pin.robot.urdf_generator; do not edit by hand. -->\n",
        f'<robot name="{robot_name(p)}">\n',
        _material("airframe", "0.25 0.3 0.38 1"),
        _material("boom", "0.15 0.15 0.15 1"),
        _material("prop_ccw", "0.2 0.6 0.9 0.8"),
        _material("prop_cw", "0.95 0.55 0.15 0.8"),
        _material("arm", "0.75 0.75 0.75 1"),
        _material("mass", "0.85 0.2 0.2 1"),
    ]
    body_visuals = [
        _visual(
            f'<cylinder radius="{_f(_BODY_RADIUS_M)}" length="{_f(_BODY_HEIGHT_M)}"/>',
            (0.0, 0.0, 0.0),
            "airframe",
        )
    ]
    arms = zip(rotor_positions_m(p)[: p.arm_count], p.rotor_azimuths_rad, strict=False)
    for (x, y, _), azimuth in arms:
        boom = f'<box size="{_f(p.rotor_radius_m)} 0.02 0.02"/>'
        body_visuals.append(_visual(boom, (x / 2, y / 2, 0.0), "boom", f"0 0 {_f(azimuth)}"))
    out += [f'  <link name="{BASE_LINK}">\n']
    out += [_inertial(p.airframe_mass_kg, (0.0, 0.0, 0.0), (ixx, iyy, izz))]
    out += body_visuals + ["  </link>\n"]
    for k, ((x, y, z), spin) in enumerate(
        zip(rotor_positions_m(p), p.spin_directions, strict=True), start=1
    ):
        material = "prop_ccw" if spin > 0 else "prop_cw"
        disc = f'<cylinder radius="{_f(_PROP_RADIUS_M)}" length="0.01"/>'
        out += [
            f'  <link name="rotor_{k}">\n',
            _visual(disc, (0.0, 0.0, 0.02), material),
            "  </link>\n",
            _fixed_joint(f"rotor_{k}_joint", BASE_LINK, f"rotor_{k}", (x, y, z)),
        ]
    link_rod = f'<cylinder radius="{_f(_LINK_RADIUS_M)}" length="{{length}}"/>'
    parent, offset_z = BASE_LINK, -arm.mount_below_com_m
    for i, (length, mass) in enumerate(arm_links(p, arm_joints), start=1):
        link = f"arm_link_{i}"
        out += [
            f'  <link name="{link}">\n',
            _inertial(mass, (0.0, 0.0, -length), (0.0, 0.0, 0.0)),
            _visual(link_rod.format(length=_f(length)), (0.0, 0.0, -length / 2), "arm"),
            _visual('<sphere radius="0.02"/>', (0.0, 0.0, -length), "mass"),
            "  </link>\n",
            _revolute_joint(f"arm_joint_{i}", parent, link, (0.0, 0.0, offset_z)),
        ]
        parent, offset_z = link, -length
    out += [
        f'  <link name="{TIP_FRAME}"/>\n',
        _fixed_joint(f"{TIP_FRAME}_joint", parent, TIP_FRAME, (0.0, 0.0, offset_z)),
        "</robot>\n",
    ]
    return "".join(out)


def default_sidecar(params: VehicleParams | None = None, *, arm_joints: int = 2) -> RotorSidecar:
    """The rotor sidecar of the generated robot: spin directions, k_m, thrust limits."""
    p = params or VehicleParams()
    rotors = tuple(
        RotorSpec(
            frame=f"rotor_{k}",
            spin=spin,
            thrust_min_n=p.thrust_min_n,
            thrust_max_n=p.thrust_max_n,
        )
        for k, spin in enumerate(p.spin_directions, start=1)
    )
    return RotorSidecar(
        robot=robot_name(p),
        base_link=BASE_LINK,
        arm_joints=arm_joint_names(arm_joints),
        yaw_moment_coeff_m=p.yaw_moment_coeff_m,
        gravity_m_s2=p.gravity_m_s2,
        rotors=rotors,
        source="generated by aero_pin.robot.urdf_generator from VehicleParams",
    )


def generate_sidecar(params: VehicleParams | None = None, *, arm_joints: int = 2) -> str:
    """TOML text of the rotor sidecar for ``params`` (and ``arm_joints``)."""
    return format_sidecar(default_sidecar(params, arm_joints=arm_joints))


def write_robot_files(
    directory: str | Path, params: VehicleParams | None = None, *, arm_joints: int = 2
) -> tuple[Path, Path]:
    """Write ``<dir>/<robot name>.urdf`` and ``.rotors.toml`` atomically (for the default
    robot ``aero_pin_hexarotor.urdf``; ``arm_joints``: the arm's joint count,
    :func:`arm_links`).

    Returns:
        The two paths written.
    """
    from aero_pin.io import atomic_write_text

    directory = Path(directory)
    name = robot_name(params or VehicleParams())
    urdf_path = directory / f"{name}.urdf"
    sidecar_path = directory / f"{name}.rotors.toml"
    atomic_write_text(urdf_path, generate_urdf(params, arm_joints=arm_joints))
    atomic_write_text(sidecar_path, generate_sidecar(params, arm_joints=arm_joints))
    return urdf_path, sidecar_path
