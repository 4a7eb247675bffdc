"""Which files a replay may read: meshes only from the result's folder and trusted packages.

A replay page embeds the robot's mesh files (and a Collada mesh's texture images) into the
HTML it writes. The robot of a result is rebuilt from the URDF text the result carries, so a
result could name any file on the machine as a mesh (``<mesh filename="/home/me/.ssh/id_rsa"/>``)
and have it copied into a page that is then shared. :func:`confined_robot` therefore keeps a
mesh only when its file, and every texture a Collada file names, lies inside an allowed
folder; any other mesh is drawn as a sphere of the same size, with one warning line. The
allowed folders (:func:`allowed_roots`) are the result's own folder, the folders of the
robot packages installed on this machine (example-robot-data's ``share``) and, for a robot the
user named on the command line (``--robot`` / ``--urdf``), that robot's package folders. The
package folders a result records are never trusted: they are names from a file, like any
other.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path

import coal
import pinocchio as pin

from aero_pin.exceptions import AeroPinWarning, ModelFileNotFoundError
from aero_pin.robot import AerialRobot
from aero_pin.robot.loader import EXAMPLE_ROBOTS, example_robot_urdf_path

COLLADA_NS = "{http://www.collada.org/2005/11/COLLADASchema}"
FALLBACK_RADIUS_M = 0.05
"""Radius of the sphere drawn for a refused mesh whose size is unknown [m]."""


def installed_package_roots() -> tuple[Path, ...]:
    """The ``share`` folders of the robot packages installed here (example-robot-data)."""
    roots: list[Path] = []
    for name in EXAMPLE_ROBOTS:
        try:
            urdf = example_robot_urdf_path(name)
        except ModelFileNotFoundError:
            continue
        roots += [p for p in urdf.resolve().parents if p.name == "share"]
    return tuple(dict.fromkeys(roots))


def allowed_roots(
    result_paths: Iterable[str | os.PathLike[str] | None], robot_given: AerialRobot | None = None
) -> tuple[Path, ...]:
    """The folders a replay may read meshes from (module docstring).

    Args:
        result_paths: the result files drawn (their folders are allowed; None is skipped).
        robot_given: a robot the user named on the command line (its package folders are
            allowed); None when the robot is the result's own.
    """
    roots = [Path(os.path.realpath(Path(p).parent)) for p in result_paths if p is not None]
    roots += installed_package_roots()
    if robot_given is not None:
        roots += [Path(os.path.realpath(d)) for d in robot_given.package_dirs]
    return tuple(dict.fromkeys(roots))


def _inside(path: Path, roots: Sequence[Path]) -> bool:
    real = Path(os.path.realpath(path))
    return any(real == root or root in real.parents for root in roots)


def _texture_paths(dae: Path) -> list[Path]:
    """The image files a Collada mesh names (relative ones against its folder)."""
    try:
        library = ET.parse(dae).find(f"{COLLADA_NS}library_images")
    except (OSError, ET.ParseError):
        return []
    if library is None:
        return []
    out = []
    for element in library.iter():
        if "init_from" in element.tag and element.text:
            image = Path(element.text.strip())
            out.append(image if image.is_absolute() else dae.parent / image)
    return out


def refused_file(geometry: pin.GeometryObject, roots: Sequence[Path]) -> Path | None:
    """The first file ``geometry`` would embed from outside ``roots`` (its mesh, or a texture
    its Collada mesh names), or None (a primitive, or every file inside)."""
    if isinstance(geometry.geometry, coal.ShapeBase) or not geometry.meshPath:
        return None
    mesh = Path(geometry.meshPath)
    if not _inside(mesh, roots):
        return mesh
    if mesh.suffix.lower() == ".dae":
        for texture in _texture_paths(mesh):
            if not _inside(texture, roots):
                return texture
    return None


def _sphere_for(geometry: pin.GeometryObject) -> pin.GeometryObject:
    shape = geometry.geometry
    try:
        shape.computeLocalAABB()
        radius = float(shape.aabb_radius)
    except (AttributeError, RuntimeError):
        radius = FALLBACK_RADIUS_M
    if not (0.0 < radius < 1e3):
        radius = FALLBACK_RADIUS_M
    sphere = pin.GeometryObject(
        geometry.name,
        geometry.parentJoint,
        geometry.parentFrame,
        geometry.placement,
        coal.Sphere(radius),
    )
    sphere.meshColor = geometry.meshColor
    return sphere


def confined_robot(robot: AerialRobot, roots: Sequence[Path]) -> AerialRobot:
    """``robot`` with every mesh that would read a file outside ``roots`` replaced by a sphere
    of its size, one :class:`AeroPinWarning` line each (the robot itself is not changed).

    Warns:
        AeroPinWarning: naming the mesh and the file refused.
    """
    kept = pin.GeometryModel()
    changed = False
    for geometry in robot.visual_model.geometryObjects:
        refused = refused_file(geometry, roots)
        if refused is None:
            kept.addGeometryObject(geometry)
            continue
        changed = True
        warnings.warn(
            f"mesh {geometry.name!r} would read {refused}, outside the result's folder and the "
            "robot's package folders; drawn as a sphere (give --urdf to draw your own robot's "
            "meshes)",
            AeroPinWarning,
            stacklevel=2,
        )
        kept.addGeometryObject(_sphere_for(geometry))
    return dataclasses.replace(robot, visual_model=kept) if changed else robot


__all__ = ["allowed_roots", "confined_robot", "installed_package_roots", "refused_file"]
