"""A robot as a run spec records it: the full text of its URDF and sidecar, their hash, and
where it came from.

A result that carries a :class:`RobotSource` can be replayed, scored and reported on another
machine without the original files: :func:`robot_from_source` rebuilds the robot from the
stored text. Only meshes (``package://`` paths of a URDF with mesh visuals) are looked up
on the machine, in the installed example-robot-data for Borinot or in the recorded folders.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from aero_pin.exceptions import ConfigError, ModelFileNotFoundError, UnknownNameError
from aero_pin.params import VehicleParams
from aero_pin.robot.loader import (
    EXAMPLE_ROBOTS,
    AerialRobot,
    example_robot_urdf_path,
    load_example_robot,
    load_robot,
    load_robot_from_text,
)
from aero_pin.robot.sidecar import format_sidecar, parse_sidecar
from aero_pin.robot.urdf_generator import default_sidecar, generate_urdf


def load_generated(params: VehicleParams, source: str) -> AerialRobot:
    """The generator's robot for ``params`` (the default hexarotor's airframe and arm with
    another rotor layout), its provenance recorded as ``source``."""
    robot = load_robot_from_text(generate_urdf(params), format_sidecar(default_sidecar(params)))
    return replace(robot, source=source)


def _example(name: str) -> Callable[[], AerialRobot]:
    return lambda: load_example_robot(name)


SHIPPED_ROBOTS: dict[str, Callable[[], AerialRobot]] = {
    "default": load_robot,
    **{name: _example(name) for name in EXAMPLE_ROBOTS},
    "quadrotor": lambda: load_generated(VehicleParams(rotor_count=4), "quadrotor"),
    "octorotor": lambda: load_generated(VehicleParams(rotor_count=8), "octorotor"),
    "coaxial-octorotor": lambda: load_generated(
        VehicleParams(rotor_count=8, coaxial=True), "coaxial-octorotor"
    ),
}
"""Robots named on the command line by ``--robot NAME``, each with its constructor: the
toolkit's hexarotor, the example-robot-data robots the toolkit ships a sidecar for
(:data:`~aero_pin.robot.loader.EXAMPLE_ROBOTS`: Borinot, the hextilt), and the generator's
quadrotor, octorotor and coaxial octorotor (four arms of two) with the default airframe and
arm."""


def content_sha256(urdf_xml: str, sidecar_toml: str) -> str:
    """SHA-256 of the URDF text, a NUL byte and the sidecar text (hex)."""
    digest = hashlib.sha256(urdf_xml.encode("utf-8"))
    digest.update(b"\0")
    digest.update(sidecar_toml.encode("utf-8"))
    return digest.hexdigest()


@dataclass(frozen=True)
class RobotSource:
    """The robot of a run, self-contained.

    Attributes:
        name: the robot's name (from the URDF).
        origin: ``"default"``, a name of :data:`SHIPPED_ROBOTS` or the URDF path it was loaded from
            (provenance; never opened again).
        urdf_xml: the URDF document the models were built from.
        sidecar_toml: the rotor sidecar, as :func:`~aero_pin.robot.sidecar.format_sidecar`
            writes it.
        package_dirs: folders its meshes were resolved against when it was loaded.
        sha256: :func:`content_sha256` of the two texts (checked on load).
    """

    name: str
    origin: str
    urdf_xml: str
    sidecar_toml: str
    package_dirs: tuple[str, ...] = ()
    sha256: str = ""

    def __post_init__(self) -> None:
        digest = content_sha256(self.urdf_xml, self.sidecar_toml)
        if self.sha256 and self.sha256 != digest:
            raise ConfigError(
                f"robot {self.name!r}: stored sha256 {self.sha256[:12]}... does not match its "
                f"URDF and sidecar text ({digest[:12]}...); the record was altered"
            )
        object.__setattr__(self, "sha256", digest)
        object.__setattr__(self, "package_dirs", tuple(str(p) for p in self.package_dirs))

    @property
    def n_arm(self) -> int:
        """Number of arm joints (from the sidecar's ``arm_joints``)."""
        return len(parse_sidecar(self.sidecar_toml, f"robot {self.name!r} (sidecar)").arm_joints)

    @classmethod
    def of(cls, robot: AerialRobot) -> RobotSource:
        """The record of a loaded robot."""
        return cls(
            name=robot.name,
            origin=robot.source,
            urdf_xml=robot.urdf_xml,
            sidecar_toml=format_sidecar(robot.sidecar),
            package_dirs=robot.package_dirs,
        )

    @property
    def n_rotors(self) -> int:
        """The robot's rotor count (read from its sidecar text; no model is built)."""
        return len(parse_sidecar(self.sidecar_toml, f"robot {self.name!r} (sidecar)").rotors)

    def as_dict(self) -> dict:
        """Plain values for a TOML or JSON document."""
        return {
            "name": self.name,
            "origin": self.origin,
            "sha256": self.sha256,
            "package_dirs": list(self.package_dirs),
            "urdf_xml": self.urdf_xml,
            "sidecar_toml": self.sidecar_toml,
        }

    @classmethod
    def from_dict(cls, data: dict) -> RobotSource:
        """Inverse of :meth:`as_dict`.

        Raises:
            ConfigError: a key is missing or has the wrong type, or the hash does not match.
        """
        keys = ("name", "origin", "sha256", "urdf_xml", "sidecar_toml")
        for key in keys:
            if not isinstance(data.get(key), str):
                raise ConfigError(f"robot record: {key!r} is missing or not a string")
        if not re.fullmatch(r"[0-9a-f]{64}", data["sha256"]):
            raise ConfigError(
                f"robot record: 'sha256' = {data['sha256']!r} is not a SHA-256 (64 hex "
                "digits); a stored robot carries the hash of its URDF and sidecar text, checked "
                "on load"
            )
        dirs = data.get("package_dirs", [])
        if not (isinstance(dirs, list) and all(isinstance(d, str) for d in dirs)):
            raise ConfigError("robot record: 'package_dirs' must be a list of strings")
        return cls(**{key: data[key] for key in keys}, package_dirs=tuple(dirs))


def _mesh_dirs(source: RobotSource) -> tuple[str, ...]:
    """Folders to resolve meshes against on this machine."""
    dirs = [d for d in source.package_dirs if Path(d).is_dir()]
    shipped = source.origin.partition(" + ")[0]  # a payload's robot: "borinot + 0.5 kg at ..."
    if shipped in EXAMPLE_ROBOTS:
        try:
            urdf = example_robot_urdf_path(shipped)
            dirs = [str(p) for p in urdf.parents if p.name == "share"] + dirs
        except ModelFileNotFoundError:
            pass
    return tuple(dirs)


def robot_from_source(source: RobotSource) -> AerialRobot:
    """The robot a run spec records, rebuilt from its stored text.

    Raises:
        RobotModelError: the stored text no longer builds (for example a mesh is missing).
    """
    return load_robot_from_text(
        source.urdf_xml, source.sidecar_toml, _mesh_dirs(source), source=source.origin
    )


def resolve_robot(
    robot: str | None = None, urdf: str | Path | None = None, rotors: str | Path | None = None
) -> AerialRobot:
    """The robot the command-line options name.

    Args:
        robot: a shipped robot (one of :data:`SHIPPED_ROBOTS`), or None.
        urdf, rotors: a URDF and its sidecar (``rotors`` defaults to ``<urdf>.rotors.toml``).

    Raises:
        ConfigError: both ``robot`` and ``urdf`` given, or ``rotors`` without ``urdf``.
        UnknownNameError: an unknown shipped robot.
        ModelFileNotFoundError, RobotModelError: as :func:`~aero_pin.robot.load_robot`.
    """
    if robot is not None and (urdf is not None or rotors is not None):
        raise ConfigError("give either --robot NAME or --urdf PATH [--rotors PATH], not both")
    if robot is not None:
        if robot not in SHIPPED_ROBOTS:
            raise UnknownNameError(
                f"unknown robot {robot!r}; shipped robots: {', '.join(SHIPPED_ROBOTS)} "
                "(or give --urdf PATH --rotors PATH)"
            )
        return SHIPPED_ROBOTS[robot]()
    if urdf is None and rotors is not None:
        raise ConfigError("--rotors needs --urdf (the sidecar belongs to a URDF)")
    return load_robot(urdf, rotors)
