"""A sweep folder records the robot it flew: its ``sweep.toml`` reruns that robot."""

from __future__ import annotations

import dataclasses

import pytest

from aero_pin.exceptions import ConfigError
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.robot.loader import load_robot_from_text
from aero_pin.robot.source import RobotSource, resolve_robot
from aero_pin.robot.urdf_generator import generate_sidecar, generate_urdf
from aero_pin.sweep.reader import load_sweep
from aero_pin.sweep.spec import ROBOT_FILES
from aero_pin.sweep.store import PointStore


def _user_robot() -> RobotSource:
    """A robot of the user's (a URDF of their own, not a shipped name): the generator's
    hexarotor with a heavier arm."""
    params = VehicleParams(arm=ArmParams(tip_mass_kg=0.4))
    robot = load_robot_from_text(generate_urdf(params), generate_sidecar(params))
    return RobotSource.of(dataclasses.replace(robot, source="/home/me/my.urdf"))


def test_a_sweep_on_a_user_robot_reruns_that_robot_from_its_folder(tmp_path):
    sweep = load_sweep("fault-envelope-coarse")
    assert sweep.robot.origin == "default"
    mine = sweep.flying(_user_robot())
    PointStore(tmp_path).claim(mine.name, "digest", 1, mine.text, mine.robot_files())
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == sorted(
        (*ROBOT_FILES, "sweep-spec.json", "sweep.toml")
    )
    again = load_sweep(tmp_path / "sweep.toml")
    assert again.robot.sha256 == mine.robot.sha256 != sweep.robot.sha256
    assert again.points() == sweep.points()  # only the robot changed
    assert again.robot.n_rotors == 6


def test_a_sweep_on_a_shipped_robot_names_it():
    sweep = load_sweep("fault-envelope-coarse").flying(RobotSource.of(resolve_robot("octorotor")))
    assert sweep.robot_files() == {}
    assert 'robot = "octorotor"' in sweep.text
    assert sorted({p.values["fault.rotors"] for p in sweep.points()}) == list(range(1, 9))


def test_a_spec_without_a_base_table_cannot_record_its_robot():
    sweep = dataclasses.replace(load_sweep("fault-envelope-coarse"), text='name = "x"\n')
    with pytest.raises(ConfigError, match=r"no \[base\] table"):
        sweep.flying(RobotSource.of(resolve_robot("octorotor")))
