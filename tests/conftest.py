"""Shared fixtures: the default robot, seeded random states; the kernels compiled before the
test processes start; the command line run in a subprocess (:func:`run_cli`) or in this
process (:func:`cli_main`, the :func:`cli` fixture)."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import warnings
from collections.abc import Iterator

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
    """Run ``python -m aero_pin ARGS`` and return the completed process (text output).

    For the tests of what only a process shows: the installed entry point, exit statuses
    with nothing but one line on stderr, signals, what a fresh interpreter imports. A test
    of what a command computes or writes runs it in this process instead (:func:`cli`)."""
    return subprocess.run(
        [sys.executable, "-m", "aero_pin", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
    )


FRESH_INTERPRETER_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, ""),
    ("ignore", PendingDeprecationWarning, ""),
    ("ignore", ImportWarning, ""),
    ("ignore", ResourceWarning, ""),
)
"""Python's warning filters when it starts without ``-W`` options (``python -m aero_pin``)."""


def _print_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Python's own way of showing a warning: on stderr (pytest would record it instead)."""
    text = warnings.formatwarning(message, category, filename, lineno, line)
    (sys.stderr if file is None else file).write(text)


@contextlib.contextmanager
def warnings_as_in_a_fresh_interpreter() -> Iterator[None]:
    """The warning filters ``python -m aero_pin`` starts with, not the suite's (which turn the
    package's warnings into errors), and warnings printed on stderr as there."""
    with warnings.catch_warnings():
        warnings.resetwarnings()  # also forgets which warnings were shown already
        for action, category, module in FRESH_INTERPRETER_FILTERS:
            warnings.filterwarnings(action, category=category, module=module, append=True)
        warnings.showwarning = _print_warning
        yield


def _exit_status(code) -> int:
    """The exit status of ``sys.exit(code)``, as Python computes it."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=sys.stderr)
    return 1


def cli_main(*args, cwd=None, capture=None) -> subprocess.CompletedProcess:
    """``aero-pin ARGS`` in this process, as :func:`run_cli` runs it in a subprocess: through
    ``aero_pin.cli.main`` (what ``python -m aero_pin`` calls), in ``cwd`` (restored after),
    with a fresh interpreter's warning filters; returns its exit status (a ``SystemExit``,
    e.g. argparse's usage error, included) and its output as a completed process.

    ``capture``: the test's ``capfd`` (or ``capsys``) to read the output from, so that what
    compiled code writes on the file descriptors is in it too; without it (a fixture of a
    wider scope), ``sys.stdout`` and ``sys.stderr`` are redirected to strings.

    Only for what runs in one process as it would in its own: a command that starts a Dask
    cluster, serves, or is to be interrupted runs as a subprocess (:func:`run_cli`)."""
    from aero_pin.cli import main

    argv = [str(arg) for arg in args]
    out, err = io.StringIO(), io.StringIO()
    if capture is not None:
        capture.readouterr()  # what the test printed before is not the command's
    previous = os.getcwd()
    with contextlib.ExitStack() as stack:
        if cwd is not None:
            os.chdir(cwd)
            stack.callback(os.chdir, previous)
        if capture is None:
            stack.enter_context(contextlib.redirect_stdout(out))
            stack.enter_context(contextlib.redirect_stderr(err))
        stack.enter_context(warnings_as_in_a_fresh_interpreter())
        try:
            code = _exit_status(main(argv))
        except SystemExit as exc:  # argparse: a usage error, --help, --version
            code = _exit_status(exc.code)
    if capture is not None:
        captured = capture.readouterr()
        return subprocess.CompletedProcess(argv, code, captured.out, captured.err)
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())


@pytest.fixture
def cli(capfd):
    """:func:`cli_main` with the test's ``capfd``: ``cli("simulate", ..., cwd=tmp_path)``
    runs ``aero-pin simulate ...`` in this process and returns what :func:`run_cli` would."""

    def run(*args, cwd=None) -> subprocess.CompletedProcess:
        return cli_main(*args, cwd=cwd, capture=capfd)

    return run


@pytest.fixture(scope="session")
def reproduced_borinot(tmp_path_factory):
    """``aero-pin reproduce --robot borinot`` with the fidelity runs shortened to 2 s (the paper
    reproduction runs in full): the main job on a robot other than the default, end to end."""
    out = tmp_path_factory.mktemp("reproduce_borinot") / "out"  # new: an empty one is refused
    done = cli_main(  # in this process: what is tested is what it writes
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
    )
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def saved_result(tmp_path_factory):
    """A real 0.2 s result with its run spec, and the same written by 'another version'
    (``tests.hardening_cases.save_results``), for the hardening tests."""
    from tests.hardening_cases import save_results

    return save_results(tmp_path_factory.mktemp("results"))
