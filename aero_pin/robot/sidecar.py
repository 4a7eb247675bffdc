"""The rotor sidecar: what a URDF cannot hold (spin directions, k_m, thrust limits).

A sidecar is a small TOML file next to the URDF::

    format = "aero_pin.rotors/1"
    robot = "aero_pin_hexarotor"
    base_link = "base_link"
    arm_joints = ["arm_joint_1", "arm_joint_2"]
    yaw_moment_coeff_m = 0.016      # k_m: reaction torque per unit thrust [m]
    gravity_m_s2 = 9.8

    [[rotors]]
    frame = "rotor_1"               # a frame of the URDF; its origin is the rotor centre and
    spin = 1                        # its +z the thrust axis. Q_k = spin k_m T_k about +z.
    thrust_min_n = 0.0
    thrust_max_n = 15.0
    radius_m = 0.127                # optional: the propeller's radius (the ground effect's)

A top-level ``arm_tip_link = "LINK"`` (optional) names the link whose origin is the arm's tip,
where a payload is carried; without it the tip is found in the URDF's link tree
(:mod:`aero_pin.robot.arm_tip`).

A rotor whose URDF has no frame for it gives ``parent_link``, ``xyz_m`` (and optionally
``rpy_rad``); the loader then adds the frame ``frame`` to the model at that placement.

Any number of rotors may be listed, in the order the toolkit numbers them (rotor k is the
k-th table); the loader accepts the robot when its allocation has full rank on the thrust and
the three torques (:func:`aero_pin.robot.loader.assemble_robot`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aero_pin.exceptions import ConfigError, InputTypeError, RobotModelError
from aero_pin.io import load_toml, read_text

SIDECAR_FORMAT = "aero_pin.rotors/1"

_TOP_KEYS = {
    "format",
    "robot",
    "base_link",
    "arm_joints",
    "yaw_moment_coeff_m",
    "gravity_m_s2",
    "source",
    "arm_tip_link",
    "rotors",
}
_ROTOR_KEYS = {
    "frame",
    "spin",
    "thrust_min_n",
    "thrust_max_n",
    "parent_link",
    "xyz_m",
    "rpy_rad",
    "radius_m",
}


@dataclass(frozen=True)
class RotorSpec:
    """One rotor.

    Attributes:
        frame: name of the rotor frame (origin at the rotor centre, +z the thrust axis).
        spin: +1 or -1; the rotor's reaction torque is spin * k_m * T about its +z.
        thrust_min_n, thrust_max_n: thrust limits [N].
        parent_link: when the URDF lacks ``frame``: the link it is fixed to.
        xyz_m: its position in ``parent_link`` [m] (with ``parent_link``).
        rpy_rad: its orientation in ``parent_link`` [rad] (with ``parent_link``).
        radius_m: the propeller's radius [m], > 0, or None when not given (the vehicle
            plant's ground effect needs it).
    """

    frame: str
    spin: int
    thrust_min_n: float
    thrust_max_n: float
    parent_link: str | None = None
    xyz_m: tuple[float, float, float] | None = None
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius_m: float | None = None

    def __post_init__(self) -> None:
        if self.spin not in (1, -1):
            raise RobotModelError(f"rotor {self.frame!r}: spin = {self.spin!r}; allowed: 1 or -1")
        if not (0 <= self.thrust_min_n < self.thrust_max_n and math.isfinite(self.thrust_max_n)):
            raise RobotModelError(
                f"rotor {self.frame!r}: thrust limits ({self.thrust_min_n!r}, "
                f"{self.thrust_max_n!r}) N; need 0 <= thrust_min_n < thrust_max_n"
            )
        if (self.parent_link is None) != (self.xyz_m is None):
            raise RobotModelError(
                f"rotor {self.frame!r}: give both parent_link and xyz_m, or neither"
            )
        for name, vec in (("xyz_m", self.xyz_m), ("rpy_rad", self.rpy_rad)):
            if vec is not None and len(vec) != 3:
                raise RobotModelError(f"rotor {self.frame!r}: {name} = {vec!r}; need 3 numbers")
        radius = self.radius_m
        if radius is not None and not (
            isinstance(radius, int | float)
            and not isinstance(radius, bool)
            and math.isfinite(radius)
            and radius > 0
        ):
            raise RobotModelError(
                f"rotor {self.frame!r}: radius_m = {radius!r}; need a finite number > 0 [m]"
            )


@dataclass(frozen=True)
class RotorSidecar:
    """The rotor data of one robot (see the module docstring for the file format).

    Attributes:
        robot: the URDF's robot name.
        base_link: the airframe's link (the URDF's root).
        arm_joints: the arm's joints, by name.
        yaw_moment_coeff_m: k_m, the rotors' reaction torque per unit thrust [m].
        gravity_m_s2: gravity [m/s^2].
        rotors: the rotors, rotor 1 first.
        source: where the numbers come from (free text).
        arm_tip_link: the link whose origin is the arm's tip, or None to find it in the
            URDF's tree (:func:`aero_pin.robot.arm_tip.arm_tip_link`).
    """

    robot: str
    base_link: str
    arm_joints: tuple[str, ...]
    yaw_moment_coeff_m: float
    gravity_m_s2: float
    rotors: tuple[RotorSpec, ...]
    source: str = ""
    arm_tip_link: str | None = None

    def __post_init__(self) -> None:
        if not self.rotors:
            raise RobotModelError(
                f"sidecar for {self.robot!r} lists no rotors; give one [[rotors]] table per "
                "rotor (any count whose allocation controls thrust, roll, pitch and yaw)"
            )
        frames = [r.frame for r in self.rotors]
        if len(set(frames)) != len(frames):
            raise RobotModelError(f"sidecar for {self.robot!r}: rotor frames repeat: {frames}")
        if not (self.yaw_moment_coeff_m > 0 and math.isfinite(self.yaw_moment_coeff_m)):
            raise RobotModelError(
                f"sidecar yaw_moment_coeff_m = {self.yaw_moment_coeff_m!r}; it must be > 0"
            )
        if not (self.gravity_m_s2 > 0 and math.isfinite(self.gravity_m_s2)):
            raise RobotModelError(f"sidecar gravity_m_s2 = {self.gravity_m_s2!r}; must be > 0")


def _check_keys(found: dict, allowed: set[str], where: str, path: str | Path) -> None:
    unknown = sorted(set(found) - allowed)
    if unknown:
        raise RobotModelError(
            f"{path}: unknown key {unknown[0]!r} in {where}; allowed: {', '.join(sorted(allowed))}"
        )


def _require(
    table: dict, key: str, kind: type | tuple[type, ...], where: str, path: str | Path
) -> Any:
    if key not in table:
        raise RobotModelError(f"{path}: missing key {key!r} in {where}")
    value = table[key]
    if not isinstance(value, kind) or isinstance(value, bool):
        raise RobotModelError(f"{path}: {where}.{key} = {value!r} has the wrong type")
    return value


def _names(values: list, path: str | Path) -> tuple[str, ...]:
    if not all(isinstance(v, str) for v in values):
        raise RobotModelError(f"{path}: arm_joints = {values!r}; need a list of joint names")
    return tuple(values)


def _optional_str(table: dict, key: str, where: str, path: str | Path) -> str | None:
    value = table.get(key)
    if value is not None and not isinstance(value, str):
        raise RobotModelError(f"{path}: {where}.{key} = {value!r}; need a link name (a string)")
    return value


def _numbers(
    table: dict, key: str, where: str, path: str | Path
) -> tuple[float, float, float] | None:
    """A list of 3 finite numbers, or None when ``key`` is absent."""
    if key not in table:
        return None
    value = table[key]
    ok = (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    )
    if not ok or not all(math.isfinite(v) for v in value):
        raise RobotModelError(f"{path}: {where}.{key} = {value!r}; need a list of 3 finite numbers")
    return float(value[0]), float(value[1]), float(value[2])


def read_sidecar(path: str | Path) -> RotorSidecar:
    """Read and validate a rotor sidecar TOML file.

    Raises:
        ModelFileNotFoundError: the file does not exist.
        RobotModelError: malformed TOML, unknown or missing keys, bad values.
    """
    if not isinstance(path, str | os.PathLike):
        raise InputTypeError(
            f"rotors = {path!r} ({type(path).__name__}); give the path of a rotor sidecar"
        )
    path = Path(path)
    try:
        text = read_text(path, "rotor sidecar")
    except ConfigError as exc:  # not UTF-8
        raise RobotModelError(f"{exc}; a sidecar is UTF-8 TOML") from None
    return parse_sidecar(text, path)


def parse_sidecar(text: str, path: str | Path) -> RotorSidecar:
    """Validate the sidecar document ``text``; ``path`` names it in messages.

    Raises:
        RobotModelError: malformed TOML, unknown or missing keys, bad values.
    """
    doc = load_toml(text, str(path), RobotModelError, "not valid TOML")
    _check_keys(doc, _TOP_KEYS, "the top level", path)
    fmt = doc.get("format", SIDECAR_FORMAT)
    if fmt != SIDECAR_FORMAT:
        raise RobotModelError(f"{path}: format = {fmt!r}; this version reads {SIDECAR_FORMAT!r}")
    number = (int, float)
    rotor_tables = _require(doc, "rotors", list, "the top level", path)
    rotors = []
    for i, table in enumerate(rotor_tables, start=1):
        where = f"rotors[{i}]"
        if not isinstance(table, dict):
            raise RobotModelError(f"{path}: {where} must be a table ([[rotors]])")
        _check_keys(table, _ROTOR_KEYS, where, path)
        xyz = _numbers(table, "xyz_m", where, path)
        radius = table.get("radius_m")
        if radius is not None and (not isinstance(radius, int | float) or isinstance(radius, bool)):
            raise RobotModelError(f"{path}: {where}.radius_m = {radius!r} has the wrong type")
        rpy = _numbers(table, "rpy_rad", where, path)
        rotors.append(
            RotorSpec(
                frame=_require(table, "frame", str, where, path),
                spin=_require(table, "spin", int, where, path),
                thrust_min_n=float(_require(table, "thrust_min_n", number, where, path)),
                thrust_max_n=float(_require(table, "thrust_max_n", number, where, path)),
                parent_link=_optional_str(table, "parent_link", where, path),
                xyz_m=xyz,
                rpy_rad=(0.0, 0.0, 0.0) if rpy is None else rpy,
                radius_m=None if radius is None else float(radius),
            )
        )
    return RotorSidecar(
        robot=_require(doc, "robot", str, "the top level", path),
        base_link=_require(doc, "base_link", str, "the top level", path),
        arm_joints=_names(_require(doc, "arm_joints", list, "the top level", path), path),
        yaw_moment_coeff_m=float(
            _require(doc, "yaw_moment_coeff_m", number, "the top level", path)
        ),
        gravity_m_s2=float(_require(doc, "gravity_m_s2", number, "the top level", path)),
        rotors=tuple(rotors),
        source=str(doc.get("source", "")),
        arm_tip_link=_optional_str(doc, "arm_tip_link", "the top level", path),
    )


def _toml_value(v: object) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def format_sidecar(sidecar: RotorSidecar) -> str:
    """TOML text of ``sidecar`` (deterministic; ``read_sidecar`` reads it back)."""
    lines = [
        "# aero_pin rotor sidecar: the rotor data a URDF cannot hold.",
        f"format = {_toml_value(SIDECAR_FORMAT)}",
        f"robot = {_toml_value(sidecar.robot)}",
        f"source = {_toml_value(sidecar.source)}",
        f"base_link = {_toml_value(sidecar.base_link)}",
        f"arm_joints = {_toml_value(list(sidecar.arm_joints))}",
        f"yaw_moment_coeff_m = {_toml_value(float(sidecar.yaw_moment_coeff_m))}",
        f"gravity_m_s2 = {_toml_value(float(sidecar.gravity_m_s2))}",
    ]
    if sidecar.arm_tip_link is not None:
        lines += [f"arm_tip_link = {_toml_value(sidecar.arm_tip_link)}"]
    for r in sidecar.rotors:
        lines += ["", "[[rotors]]", f"frame = {_toml_value(r.frame)}", f"spin = {r.spin}"]
        lines += [f"thrust_min_n = {_toml_value(float(r.thrust_min_n))}"]
        lines += [f"thrust_max_n = {_toml_value(float(r.thrust_max_n))}"]
        if r.parent_link is not None and r.xyz_m is not None:  # both or neither (RotorSpec)
            lines += [f"parent_link = {_toml_value(r.parent_link)}"]
            lines += [f"xyz_m = {_toml_value([float(v) for v in r.xyz_m])}"]
            lines += [f"rpy_rad = {_toml_value([float(v) for v in r.rpy_rad])}"]
        if r.radius_m is not None:
            lines += [f"radius_m = {_toml_value(float(r.radius_m))}"]
    return "\n".join(lines) + "\n"
