"""Shared fixtures: the default robot, seeded random states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from aero_pin import load_robot


@pytest.fixture(scope="session")
def robot():
    """The default hexarotor with its 2-DOF arm."""
    return load_robot()


@pytest.fixture
def rng():
    """A seeded generator (each test gets the same stream)."""
    return np.random.default_rng(20261213)


def random_state(robot, rng):
    """A random full (q, v, a): any pose, any attitude, any rates and accelerations."""
    model = robot.model
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    q = robot.configuration(rng.normal(size=3), quat, rng.uniform(-np.pi, np.pi, robot.n_arm))
    v = rng.normal(size=model.nv)
    a = rng.normal(size=model.nv)
    return q, v, a


def rotation_of(q):
    """Body-to-world rotation of the free-flyer configuration q."""
    return pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()


def run_cli(*args, cwd=None, timeout=300):
    """Run ``python -m aero_pin ARGS`` and return the completed process (text output)."""
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "aero_pin", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


@pytest.fixture(scope="session")
def reproduced_borinot(tmp_path_factory):
    """``aero-pin reproduce --robot borinot`` with the fidelity runs shortened to 2 s (the paper
    reproduction runs in full): the main job on a robot other than the default, end to end."""
    out = tmp_path_factory.mktemp("reproduce_borinot")
    done = run_cli(
        "reproduce",
        "--robot",
        "borinot",
        "--duration",
        "2",
        "--no-sweeps",
        "--workers",
        "0",  # the tests run on every core already (tests/test_parallel_runs.py: Dask runs)
        "--out",
        out,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr
    return out
