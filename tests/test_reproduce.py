"""The main job on Borinot: every study uses the robot it is given, and says so."""

from __future__ import annotations

import json

import pytest

from aero_pin.sim import SimResult
from tests.conftest import run_cli

# Tests that share the session's reproduce run (conftest.reproduced_borinot) run on one
# xdist worker, so the main job runs once.
pytestmark = pytest.mark.xdist_group("reproduce")


def test_reproduce_on_borinot_writes_a_complete_report(reproduced_borinot):
    out = reproduced_borinot
    report = (out / "report.md").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"] == "borinot_flynig_arm_2" and summary["robot_origin"] == "borinot"
    for section in ("## 1.", "## 2.", "## 3."):
        assert section in report
    coupling = json.loads((out / "coupling/coupling.json").read_text())
    assert coupling["robot"] == summary["robot"]
    # the coupling prose quotes Borinot's own numbers, from coupling.json
    assert f"**{coupling['headline']['exact_pitch_moment_range_n_m']:.3f} N m**" in report
    fidelity = json.loads((out / "fidelity/fidelity.json").read_text())
    assert fidelity["robot"] == summary["robot"]
    assert all(doc["duration_s"] == 2.0 for doc in fidelity["scenarios"].values())
    assert "Table 1 vehicle" in report  # the paper study is the paper's model, and says so
    pages = sorted(p.name for p in out.glob("*_multibody_vs_lumped.html"))
    assert len(pages) == 4
    title = (out / pages[0]).read_text()[:4000]
    assert "robot borinot_flynig_arm_2" in title


def test_a_robot_a_study_cannot_use_is_refused_before_computing(tmp_path):
    """In a subprocess: ``aero-pin reproduce``'s entry point and exit status (the main job
    whose report the tests read runs in process: conftest.reproduced_borinot)."""
    (tmp_path / "one.rotors.toml").write_text("format = 'x'\n")
    done = run_cli("reproduce", "--robot", "rover", "--out", tmp_path / "out", timeout=60)
    assert done.returncode == 2 and "unknown robot 'rover'" in done.stderr
    assert not (tmp_path / "out").exists()


def test_a_borinot_result_replays_with_its_own_robot(tmp_path, cli):
    """A result carries Borinot: the viewer draws it without being told which robot."""
    (tmp_path / "short.toml").write_text('name = "short"\nduration_s = 0.5\n')
    done = cli(
        "simulate",
        "short.toml",
        "--robot",
        "borinot",
        "--plant",
        "rigid-lumped",
        "--out",
        "run",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert SimResult.load(tmp_path / "run/result.npz").spec.robot.name == "borinot_flynig_arm_2"
    view = cli("view", "run/result.npz", "--html", "v.html", cwd=tmp_path)
    assert view.returncode == 0, view.stderr
    assert "robot borinot_flynig_arm_2" in (tmp_path / "v.html").read_text()[:4000]


def test_an_error_beside_the_background_sweeps_stops_them_at_once():
    """The main job computes the coarse sweeps in a thread that waits on the Dask client's
    futures; an error in the job closes the client, which ends that wait, so the job stops
    at once instead of when the sweeps would have finished."""
    import threading
    import time

    from aero_pin.analysis.reproduce import _in_background

    class Client:  # what the thread waits on: its futures end when the client closes
        def __init__(self):
            self.closed = threading.Event()

        def close(self):
            self.closed.set()

    def sweeps(client):
        if not client.closed.wait(timeout=30):
            return "finished"
        raise RuntimeError("cancelled")

    client = Client()
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt), _in_background(sweeps, client) as start:
        future = start(client)
        raise KeyboardInterrupt
    assert time.monotonic() - started < 5
    assert client.closed.is_set()
    assert isinstance(future.exception(), RuntimeError)

    client = Client()  # without an error the thread's result comes back
    with _in_background(lambda: "done", client) as start:
        assert start().result() == "done"
    assert not client.closed.is_set()


def test_the_runs_started_early_are_the_ones_the_fidelity_study_gathers(tmp_path, monkeypatch):
    """The main job starts ``fidelity_specs(robot, duration_s)`` on its workers before the
    fidelity study; the study (and its controller variants) must ask for exactly those
    runs, in order, or every run would be made twice."""
    from aero_pin import load_robot
    from aero_pin.analysis import controller_variants, fidelity

    class Asked(Exception):
        pass

    asked = []

    def spy(specs, robot=None, client=None, progress=None):
        asked.extend(spec.to_toml() for spec in specs)
        raise Asked

    monkeypatch.setattr(fidelity, "iter_runs", spy)
    monkeypatch.setattr(controller_variants, "run_specs", spy)
    robot = load_robot()
    with pytest.raises(Asked):
        fidelity.write_fidelity(tmp_path, duration_s=1.5, robot=robot, variants=False)
    with pytest.raises(Asked):
        controller_variants.write_variants(tmp_path, robot)
    early = [spec.to_toml() for spec in fidelity.fidelity_specs(robot, duration_s=1.5)]
    assert asked == early
    assert len(set(early)) == len(early) > len(fidelity.PLANTS)
    assert all("duration_s = 1.5" in text for text in early[: len(fidelity.PLANTS)])
