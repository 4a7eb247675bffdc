"""The robot: URDF generation, rotor sidecar, loading into Pinocchio, rotor allocation."""

from aero_pin.robot.allocation import allocation_matrix, paper_inputs
from aero_pin.robot.loader import (
    AerialRobot,
    borinot_urdf_path,
    load_borinot,
    load_hextilt,
    load_robot,
)
from aero_pin.robot.sidecar import RotorSidecar, RotorSpec, read_sidecar
from aero_pin.robot.urdf_generator import generate_sidecar, generate_urdf, write_robot_files

__all__ = [
    "AerialRobot",
    "RotorSidecar",
    "RotorSpec",
    "allocation_matrix",
    "borinot_urdf_path",
    "generate_sidecar",
    "generate_urdf",
    "load_borinot",
    "load_hextilt",
    "load_robot",
    "paper_inputs",
    "read_sidecar",
    "write_robot_files",
]
