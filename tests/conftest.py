"""Shared fixtures: the default robot, seeded random states; the kernels compiled before the
test processes start."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from aero_pin import load_robot

WARM_KERNELS = """
import dataclasses
from aero_pin.scenarios import load_scenario
from aero_pin.sim.runner import run_scenario
scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.05)
for plant in ("paper", "rigid-lumped", "rigid-exact", "multibody"):
    for seeds in ([0], [0, 1]):
        run_scenario(scenario, plant=plant, seeds=seeds)
"""
"""Short runs on every plant, one member and two: they compile (or load) the kernels the
suite uses most."""


def pytest_configure(config):
    """Fill the kernel cache once, in one process, before the xdist workers start.

    Workers that compile the same kernels at the same time would each spend the compile time,
    and numba's cache index is not safe against two processes adding entries to it at once
    (one can end up loading another's machine code). With a warm cache this takes a few
    seconds; in one process (``-n 0``) the tests compile as they go."""
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", None):
        return
    subprocess.run([sys.executable, "-c", WARM_KERNELS], check=True, timeout=900)


@pytest.fixture(scope="session")
def robot():
    """The default hexarotor with its 2-DOF arm."""
    return load_robot()


COUPLING_STUDY = "coupling-study"
"""The xdist group of the tests that read :func:`default_coupling_study` (one worker computes
it once)."""


@pytest.fixture(scope="session")
def default_coupling_study(robot):
    """The coupling study of the default robot with its defaults (Section 5.1's cycloid, 1 ms
    steps, eq. 40's lumped term: ``paper-exp1``'s), computed once for the tests that check
    it (mark them ``xdist_group(COUPLING_STUDY)``); it takes seconds."""
    from aero_pin.coupling.study import run_coupling_study

    return run_coupling_study(robot)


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
