"""Bad input gets the package's own exception with a message naming the value (and the CLI
prints one line, exits 2, leaves no output behind)."""

from __future__ import annotations

import numpy as np
import pytest

from aero_pin import load_robot
from aero_pin.coupling import reaction_wrench
from aero_pin.exceptions import (
    AeroPinError,
    ConfigError,
    DimensionError,
    ModelFileNotFoundError,
    RobotModelError,
    UnknownNameError,
)
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.robot import generate_sidecar, generate_urdf
from tests.conftest import run_cli


@pytest.fixture
def robot_dir(tmp_path):
    (tmp_path / "r.urdf").write_text(generate_urdf())
    (tmp_path / "r.rotors.toml").write_text(generate_sidecar())
    return tmp_path


def test_missing_urdf_path(tmp_path):
    with pytest.raises(ModelFileNotFoundError, match="URDF not found: .*nope.urdf") as err:
        load_robot(tmp_path / "nope.urdf")
    assert isinstance(err.value, FileNotFoundError)


def test_malformed_urdf_xml(robot_dir):
    (robot_dir / "r.urdf").write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(RobotModelError, match="malformed URDF XML") as err:
        load_robot(robot_dir / "r.urdf")
    assert isinstance(err.value, ValueError)


def test_sidecar_naming_a_frame_the_urdf_lacks(robot_dir):
    sidecar = robot_dir / "r.rotors.toml"
    sidecar.write_text(sidecar.read_text().replace('"rotor_3"', '"rotor_99"'))
    with pytest.raises(RobotModelError, match="'rotor_99', which the URDF lacks"):
        load_robot(robot_dir / "r.urdf")


def test_sidecar_naming_an_unknown_arm_joint(robot_dir):
    sidecar = robot_dir / "r.rotors.toml"
    sidecar.write_text(sidecar.read_text().replace('"arm_joint_2"', '"elbow"'))
    with pytest.raises(UnknownNameError, match="arm joint 'elbow' is not in the URDF"):
        load_robot(robot_dir / "r.urdf")


def test_a_rotor_count_is_refused_only_when_the_rotors_cannot_control_the_vehicle(robot_dir):
    # any count loads whose allocation has rank 4 on thrust and the torques: five of the
    # hexarotor's six rotors do; three cannot
    sidecar = robot_dir / "r.rotors.toml"
    text = sidecar.read_text()
    sidecar.write_text(text[: text.rindex("[[rotors]]")])
    assert load_robot(robot_dir / "r.urdf").n_rotors == 5
    for _ in range(2):
        text = sidecar.read_text()
        sidecar.write_text(text[: text.rindex("[[rotors]]")])
    with pytest.raises(RobotModelError, match="the 3 rotors' allocation has rank 3"):
        load_robot(robot_dir / "r.urdf")
    sidecar.write_text(text[: text.index("[[rotors]]")] + "rotors = []\n")
    with pytest.raises(RobotModelError, match="lists no rotors"):
        load_robot(robot_dir / "r.urdf")


def test_sidecar_unknown_key_and_bad_toml(robot_dir):
    sidecar = robot_dir / "r.rotors.toml"
    good = sidecar.read_text()
    sidecar.write_text(good.replace("spin = 1\n", "spin = 1\ncolour = 'red'\n", 1))
    with pytest.raises(RobotModelError, match="unknown key 'colour' in rotors\\[1\\]"):
        load_robot(robot_dir / "r.urdf")
    sidecar.write_text("robot = [")
    with pytest.raises(RobotModelError, match="not valid TOML"):
        load_robot(robot_dir / "r.urdf")
    sidecar.write_text(good.replace("spin = 1\n", "spin = 2\n", 1))
    with pytest.raises(RobotModelError, match="spin = 2; allowed: 1 or -1"):
        load_robot(robot_dir / "r.urdf")


def test_missing_sidecar(tmp_path):
    (tmp_path / "r.urdf").write_text(generate_urdf())
    with pytest.raises(ModelFileNotFoundError, match="no rotor sidecar given"):
        load_robot(tmp_path / "r.urdf")


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: ArmParams(tip_mass_kg=-0.1), "tip_mass_kg = -0.1 .* must be > 0"),
        (lambda: ArmParams(link1_m=0.0), "link1_m = 0.0 .* must be > 0"),
        (lambda: ArmParams(mount_below_com_m=-1.0), "mount_below_com_m = -1.0"),
        (lambda: VehicleParams(airframe_mass_kg=0.0), "airframe_mass_kg = 0.0 .* must be > 0"),
        (lambda: VehicleParams(rotor_radius_m=-0.36), "rotor_radius_m = -0.36"),
        (lambda: VehicleParams(inertia_kg_m2=(0.29, 0.29, -0.15)), "Izz = -0.15"),
        (lambda: VehicleParams(thrust_min_n=20.0), "0 <= thrust_min_n < thrust_max_n"),
    ],
)
def test_generator_parameters_are_validated(make, match):
    with pytest.raises(ConfigError, match=match) as err:
        make()
    assert isinstance(err.value, ValueError)


def test_reaction_wrench_rejects_wrong_sizes(robot):
    q, v = robot.configuration(), np.zeros(robot.model.nv)
    with pytest.raises(DimensionError, match=r"q has shape \(7,\); it must be \(9,\)"):
        reaction_wrench(robot, q[:7], v, v)
    with pytest.raises(DimensionError, match=r"a has shape \(6,\); it must be \(8,\)"):
        reaction_wrench(robot, q, v, v[:6])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--urdf", "missing.urdf"], "URDF not found: missing.urdf"),
        (["--urdf", "bad.urdf", "--rotors", "r.rotors.toml"], "malformed URDF XML"),
    ],
)
def test_cli_bad_input_prints_one_line_and_exits_2(robot_dir, extra, message):
    """In a subprocess: the exit status and the stderr a user gets from ``aero-pin coupling``
    (its entry point; tests/test_cli_coupling.py checks what it writes, in process)."""
    (robot_dir / "bad.urdf").write_text("<robot")
    result = run_cli("coupling", *extra, "--out", "out", cwd=robot_dir)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in result.stderr
    assert not (robot_dir / "out").exists()


def test_every_error_is_an_aero_pin_error():
    for cls in (
        ConfigError,
        DimensionError,
        ModelFileNotFoundError,
        RobotModelError,
        UnknownNameError,
    ):
        assert issubclass(cls, AeroPinError)
    assert str(UnknownNameError("plain message")) == "plain message"
