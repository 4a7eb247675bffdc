"""The scripts in examples/ run as a user would run them (shortened for the tests)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(script: str, *args: str, cwd: Path) -> str:
    env = dict(os.environ, AERO_PIN_EXAMPLE_DURATION="3")
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_simulation_from_python_reads_its_result_back(tmp_path):
    out = _run("simulate_from_python.py", str(tmp_path / "out"), cwd=tmp_path)
    assert "ran: paper-exp1, rigid-lumped plant, nftsmc + fto" in out
    assert (tmp_path / "out" / "exp1_rigid_lumped.npz").is_file()
    assert re.search(r"x +settled +\d\.\d\d s, final error", out)


def test_a_users_pd_flies_the_multibody_plant_beside_the_nftsmc(tmp_path):
    out = _run("my_controller.py", cwd=tmp_path)
    errors = dict(
        re.findall(
            r"^(\S+) \+ fto +on multibody: worst position error over the last "
            r"second ([\d.]+) mm",
            out,
            re.M,
        )
    )
    assert set(errors) == {"pd", "nftsmc"}
    assert all(float(e) < 100.0 for e in errors.values())  # both fly; neither falls


def test_the_coupling_of_a_chosen_motion(tmp_path):
    out = _run("coupling_of_my_motion.py", cwd=tmp_path)
    ranges = dict(re.findall(r"^  (\w\w): range ([\d.]+)", out, re.M))
    assert float(ranges["ty"]) > 0.1 and float(ranges["fy"]) == 0.0


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_every_example_has_a_docstring_that_says_how_to_run_it(script):
    text = (EXAMPLES / script).read_text()
    assert text.startswith('"""') and ("python examples/" in text or "pytest" in text)


def test_the_robot_checks_run_when_copied_out_of_the_repository(tmp_path):
    """The example suite finds the default robot through the installed package, not through
    the repository's ``urdf/`` folder: copied elsewhere, it passes; pointed at a robot whose
    second rotor spins the wrong way, it fails naming the rotor."""
    import shutil

    from aero_pin.robot.urdf_generator import write_robot_files

    copy = tmp_path / "mine" / "test_my_robot.py"
    copy.parent.mkdir()
    shutil.copy(EXAMPLES / "validate_my_robot.py", copy)
    env = {k: v for k, v in os.environ.items() if not k.startswith("AERO_PIN_")}

    def pytest_in(folder: Path, **extra: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0", copy.name],
            capture_output=True,
            text=True,
            cwd=folder,
            env=env | extra,
            timeout=300,
        )

    done = pytest_in(copy.parent)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "5 passed" in done.stdout
    urdf, rotors = write_robot_files(tmp_path / "bad")
    rotors.write_text(rotors.read_text().replace("spin = -1", "spin = 1", 1))  # rotor 2
    bad = pytest_in(copy.parent, AERO_PIN_URDF=str(urdf), AERO_PIN_ROTORS=str(rotors))
    assert bad.returncode == 1 and "rotor_2" in bad.stdout
