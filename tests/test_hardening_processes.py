"""Hostile processes: two ``simulate`` runs on one folder, SIGTERM / SIGINT (inherited
ignored) during a run, a SIGKILL's leftovers, and signals that reach a command through
compiled code or a sweep point.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

from aero_pin.outdir import MANIFEST, verify_folder
from tests.hardening_cases import SHORT, _hidden, _main

# The module's fixtures are computed once: the module runs on one xdist worker.
pytestmark = pytest.mark.xdist_group("hardening_processes")


def _popen(args, cwd, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "aero_pin", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def _wait_for_temp(folder: Path, name: str, proc, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not list(folder.glob(f".{name}.tmp-*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the command never started writing"
        time.sleep(0.02)


LONG = "duration_s = 600.0\n"
"""On the multibody plant (:data:`LONG_RUN`), long enough to be interrupted (tens of seconds
however fast the loop gets); the tests stop it within a second."""
LONG_RUN = ["simulate", "long.toml", "--plant", "multibody", "--out", "run"]


@pytest.fixture(scope="module")
def warm_kernels(tmp_path_factory):
    """A short multibody run in this process first, so the interrupted runs find the compiled
    kernels cached: what they test is a running simulation, not a first compile (which takes
    tens of seconds under load before the loop can act on a signal)."""
    folder = tmp_path_factory.mktemp("warm")
    (folder / "s.toml").write_text(SHORT)
    assert _main(folder, "simulate", "s.toml", "--plant", "multibody", "--out", "run") == (0, "")


def test_a_second_command_on_the_same_folder_is_refused(tmp_path, warm_kernels):
    (tmp_path / "long.toml").write_text(LONG)
    (tmp_path / "s.toml").write_text(SHORT)
    first = _popen(LONG_RUN, tmp_path)
    try:
        _wait_for_temp(tmp_path, "run", first)
        code, err = _main(tmp_path, "simulate", "s.toml", "--out", "run")
        assert code == 2
        assert re.fullmatch(
            rf"aero-pin simulate: error: --out run is being written by another aero-pin "
            rf"command \(pid {first.pid}\); wait for it to finish or choose another folder",
            err.strip(),
        ), err
        assert not (tmp_path / "run").exists()  # the second one wrote nothing
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=30)
    assert first.returncode == 143
    assert _hidden(tmp_path) == [] and not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("sig", "code", "ignored"),
    [(signal.SIGTERM, 143, False), (signal.SIGINT, 130, True)],
    ids=["sigterm", "sigint_inherited_ignored"],
)
def test_an_interrupted_run_leaves_the_previous_output(tmp_path, sig, code, ignored, warm_kernels):
    (tmp_path / "s.toml").write_text(SHORT)
    (tmp_path / "long.toml").write_text(LONG)
    assert _main(tmp_path, "simulate", "s.toml", "--out", "run") == (0, "")
    before = (tmp_path / "run" / MANIFEST).read_bytes()

    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = _popen(
        LONG_RUN,
        tmp_path,
        preexec_fn=ignore_sigint if ignored else None,
    )
    _wait_for_temp(tmp_path, "run", proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == code
    assert re.fullmatch(
        rf"aero-pin simulate: interrupted by {sig.name}; run left as it was", err.strip()
    ), err
    assert (tmp_path / "run" / MANIFEST).read_bytes() == before
    verify_folder(tmp_path / "run")
    assert _hidden(tmp_path) == []  # no temporary folder, no lock file


def test_a_killed_run_leaves_only_hidden_leftovers_the_next_run_clears(tmp_path, warm_kernels):
    (tmp_path / "long.toml").write_text(LONG)
    (tmp_path / "s.toml").write_text(SHORT)
    proc = _popen(LONG_RUN, tmp_path)
    _wait_for_temp(tmp_path, "run", proc)
    proc.kill()
    proc.communicate(timeout=30)
    leftovers = _hidden(tmp_path)
    assert ".run.lock" in leftovers and any(n.startswith(".run.tmp-") for n in leftovers)
    assert not (tmp_path / "run").exists()  # nothing that looks complete
    assert _main(tmp_path, "simulate", "s.toml", "--out", "run") == (0, "")
    assert _hidden(tmp_path) == []
    assert verify_folder(tmp_path / "run")["complete"] is True


def test_a_signal_inside_a_compiled_callback_is_an_interrupt_not_a_bug(capsys):
    """A handler that raises inside a Python callback of compiled code (numba unpickling a
    constant) reaches the command as a SystemError caused by the interrupt."""
    import argparse

    from aero_pin.cli import Command, run_command
    from aero_pin.exceptions import Interrupted

    def run(args):
        try:
            raise Interrupted(signal.SIGTERM)
        except Interrupted as exc:
            raise SystemError("CPUDispatcher returned a result with an exception set") from exc

    command = Command("probe", "probe", lambda parser: None, run)
    assert run_command(command, argparse.Namespace(), []) == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip() == "aero-pin probe: interrupted by SIGTERM"
    from aero_pin import interrupts

    interrupts.raise_if_received()  # forgotten once the command is over


def test_a_signal_whose_exception_was_lost_still_stops_the_command(capsys):
    """Compiled code may drop the handler's exception; the recorded signal stops the command
    at the next check (here: when it returns), with nothing printed from a ``__del__``."""
    import argparse

    from aero_pin.cli import Command, run_command

    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)  # the handler raises inside __del__

    def run(args):
        Finalised()  # collected at once: the exception is unraisable, then lost
        return 0

    command = Command("probe", "probe", lambda parser: None, run)
    assert run_command(command, argparse.Namespace(), []) == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip() == "aero-pin probe: interrupted by SIGTERM"
    from aero_pin import interrupts

    interrupts.raise_if_received()  # forgotten once the command is over


def test_an_interrupt_inside_an_in_process_sweep_point_is_not_recorded_as_its_failure(
    monkeypatch,
):
    """Ctrl-C while a point computes (wrapped by compiled code as SystemError) stops the sweep;
    the point is not stored as failed, so a rerun computes it. Any other error is recorded."""
    from aero_pin.exceptions import Interrupted
    from aero_pin.sweep import points

    def interrupted(task):
        try:
            raise Interrupted(signal.SIGINT)
        except Interrupted as exc:
            raise SystemError("returned a result with an exception set") from exc

    task = types.SimpleNamespace(key="k", values={"seed": 0})
    monkeypatch.setattr(points, "_measure", interrupted)
    with pytest.raises(SystemError) as caught:
        points.compute_point(task)
    assert isinstance(caught.value.__cause__, Interrupted)

    def broken(task):
        raise SystemError("a real bug")

    monkeypatch.setattr(points, "_measure", broken)
    record = points.compute_point(task)
    assert record["status"] == "failed" and "a real bug" in record["reason"]
