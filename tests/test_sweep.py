"""Sweeps on Dask: the same table whatever runs it, resume, refusal of untrusted points, and
the numbers of the two shipped studies (validity map, fault envelope)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from aero_pin import load_robot
from aero_pin.coupling.study import lumped_term_of, run_coupling_study, summarize
from aero_pin.exceptions import ConfigError
from aero_pin.metrics import SurvivalEnvelope, fault_survival, open_loop_errors
from aero_pin.scenarios import load_scenario
from aero_pin.sim.runner import run
from aero_pin.sweep import load_sweep, parse_sweep, run_sweep
from aero_pin.sweep import runner as sweep_runner
from aero_pin.sweep.points import VersionMismatch, compute_point, plan_point, toolkit_versions
from aero_pin.testing import check_single_rotor_loss
from tests.conftest import COUPLING_STUDY

TINY = """
name = "tiny"
kind = "runs"
[base]
scenario = "paper-exp1"
plants = ["multibody"]
pairs = ["nftsmc + fto"]
[set]
"scenario.duration_s" = 0.3
[[axes]]
name = "robot.arm.tip_mass_kg"
values = [0.1, 0.3]
[[axes]]
name = "seed"
values = [3, 4]
"""


def _sweep(text: str, name: str = "test.toml"):
    return parse_sweep(tomllib.loads(text), name, text=text)


def _tables(folder: Path) -> tuple[bytes, bytes]:
    return (folder / "sweep.csv").read_bytes(), (folder / "sweep.json").read_bytes()


def _wait_for_file(path: Path, process: subprocess.Popen, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not path.is_file():
        if process.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"the Dask scheduler did not start ({process.returncode})")
        time.sleep(0.1)


def _stop(processes: list[subprocess.Popen], timeout_s: float = 20.0) -> None:
    """SIGTERM ``processes``, wait for them, SIGKILL any still running after ``timeout_s``.

    Dask workers are stopped before their scheduler: a worker whose scheduler goes away while
    it closes can hang in its shutdown (seen: SIGTERMed with the scheduler, a worker outlived
    the 20 s wait and was killed, a 20 s idle test)."""
    for process in processes:
        process.terminate()
    for process in processes:
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def test_same_table_on_a_dask_cluster_a_local_cluster_and_in_process(tmp_path):
    """Scheduler and two workers as separate processes on 127.0.0.1, a LocalCluster of one
    worker, and the in-process loop: the same sweep.csv and sweep.json, byte for byte."""
    sweep = _sweep(TINY)
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(scheduler_file),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = []
    try:
        _wait_for_file(scheduler_file, scheduler)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = [
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--no-nanny",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            for _ in range(2)
        ]
        from distributed import Client

        with Client(address, timeout="20s") as client:
            client.wait_for_workers(2, timeout=60)
            assert len(client.scheduler_info()["workers"]) == 2
        remote = run_sweep(sweep, tmp_path / "remote", scheduler=address, progress=False)
    finally:
        _stop(workers)  # first, while the scheduler runs: see _stop
        _stop([scheduler])
    local = run_sweep(sweep, tmp_path / "local", workers=1, progress=False)
    inline = run_sweep(sweep, tmp_path / "inline", workers=0, progress=False)
    assert remote.computed == local.computed == inline.computed == 4
    assert not remote.failed and remote.complete
    assert (
        _tables(tmp_path / "remote") == _tables(tmp_path / "local") == _tables(tmp_path / "inline")
    )
    rows = json.loads((tmp_path / "inline" / "sweep.json").read_text())["rows"]
    assert [r["seed"] for r in rows] == [3, 4, 3, 4]
    assert len({r["nftsmc+fto.multibody.peak_position_error_m"] for r in rows}) == 4


def test_resume_after_an_interruption_computes_only_the_rest(tmp_path, monkeypatch):
    sweep = _sweep(TINY.replace('plants = ["multibody"]', 'plants = ["rigid-lumped"]'))
    calls = []
    real = sweep_runner.compute_point

    def interrupted(task, versions):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(task.key)
        return real(task, versions)

    monkeypatch.setattr(sweep_runner, "compute_point", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, tmp_path / "s", workers=0, progress=False)
    assert len(list((tmp_path / "s" / "points").glob("*.json"))) == 2
    assert not (tmp_path / "s" / "sweep.csv").exists()
    monkeypatch.setattr(sweep_runner, "compute_point", real)
    resumed = run_sweep(sweep, tmp_path / "s", workers=0, progress=False)
    assert (resumed.reused, resumed.computed) == (2, 2)
    again = run_sweep(sweep, tmp_path / "s", workers=0, progress=False)
    assert (again.reused, again.computed) == (4, 0)
    fresh = run_sweep(sweep, tmp_path / "fresh", workers=0, progress=False)
    assert _tables(tmp_path / "s") == _tables(tmp_path / "fresh")
    assert fresh.computed == 4


def test_corrupt_altered_or_foreign_point_files_are_recomputed_never_merged(tmp_path):
    sweep = _sweep(TINY.replace('plants = ["multibody"]', 'plants = ["rigid-lumped"]'))
    folder = tmp_path / "s"
    first = run_sweep(sweep, folder, workers=0, progress=False)
    tables = _tables(folder)
    keys = [row["key"] for row in first.rows]
    points = folder / "points"
    (points / f"{keys[0]}.json").write_text('{"format": "aero_pin.sweep-point/1", "key"')
    altered = json.loads((points / f"{keys[1]}.json").read_text())
    column = "nftsmc+fto.rigid-lumped.peak_position_error_m"
    altered["metrics"][column] = 123.0
    (points / f"{keys[1]}.json").write_text(json.dumps(altered))
    shutil.copy(points / f"{keys[3]}.json", points / f"{keys[2]}.json")  # another point's
    shutil.copy(points / f"{keys[3]}.json", points / "0123456789abcdef.json")  # foreign
    again = run_sweep(sweep, folder, workers=0, progress=False)
    assert (again.reused, again.computed) == (1, 3)
    assert len(again.untrusted) == 3 and again.foreign == ["0123456789abcdef.json"]
    assert all(row[column] != 123.0 for row in again.rows)
    assert _tables(folder) == tables
    changed = _sweep(
        TINY.replace("values = [3, 4]", "values = [3, 5]").replace(
            'plants = ["multibody"]', 'plants = ["rigid-lumped"]'
        )
    )
    with pytest.raises(ConfigError, match="holds the points of another sweep spec"):
        run_sweep(changed, folder, workers=0, progress=False)


def test_a_diverging_point_is_recorded_and_the_rest_completes(tmp_path):
    sweep = _sweep("""
name = "diverging"
[base]
scenario = "paper-exp1"
plants = ["paper"]
pairs = ["smc + none"]
[set]
"scenario.duration_s" = 0.3
[[axes]]
name = "controller.options.gains.k_p.0"
values = [3.2, 10000.0, 5.0]
[[axes]]
name = "robot.arm.link1_m"
values = [0.2, -1.0]
""")
    outcome = run_sweep(sweep, tmp_path / "d", workers=0, progress=False)
    status = {
        (r["controller.options.gains.k_p.0"], r["robot.arm.link1_m"]): r for r in outcome.rows
    }
    assert len(outcome.rows) == 6 and outcome.complete
    assert status[(10000.0, 0.2)]["status"] == "failed"
    assert "diverged" in status[(10000.0, 0.2)]["reason"]
    assert all(status[(k, -1.0)]["status"] == "failed" for k in (3.2, 10000.0, 5.0))
    assert "link1_m" in status[(3.2, -1.0)]["reason"]
    for k in (3.2, 5.0):
        assert status[(k, 0.2)]["status"] == "ok"
        assert status[(k, 0.2)]["smc+none.paper.complete"] is True
    again = run_sweep(sweep, tmp_path / "d", workers=0, progress=False)
    assert again.computed == 0 and len(again.failed) == 4


@pytest.mark.xdist_group(COUPLING_STUDY)
def test_validity_open_loop_at_the_paper_point_equals_the_coupling_study(default_coupling_study):
    sweep = load_sweep("validity-map")
    paper = next(
        p
        for p in sweep.points()
        if p.values
        == {
            "robot.arm.mass_fraction": 0.32 / 4.17,
            "scenario.arm_motion.duration_s": 3.0,
            "robot.arm.mount_below_com_m": 0.1,
        }
    )
    task = plan_point(sweep, paper)
    assert task.is_base
    assert [r.label for r in task.runs if r.pair == "nftsmc + fto"] == [
        "multibody",
        "arm-ignored",
        "pitch-exact",
        "paper-dtau",
    ]
    others = [plan_point(sweep, p) for p in sweep.points()[:3]]
    assert not any(t.is_base for t in others)
    from aero_pin.sim.spec import RunSpec

    spec = RunSpec.from_toml(task.runs[0].spec_toml)
    robot = spec.make_robot()
    default = load_robot()
    assert robot.arm_mass_kg == default.arm_mass_kg and spec.robot.sha256 == (
        RunSpec.from_toml(task.runs[0].spec_toml).robot.sha256
    )
    ours = open_loop_errors(robot, spec.scenario, True, 1.0).as_dict()
    exp1 = load_scenario("paper-exp1")
    # the shared study (tests/conftest.py) is the one of paper-exp1's motion, step and term
    assert default_coupling_study.motion == exp1.arm_motion
    assert default_coupling_study.lumped == lumped_term_of(exp1)
    assert default_coupling_study.t_s[1] - default_coupling_study.t_s[0] == pytest.approx(
        exp1.dt_s, rel=1e-12
    )
    study = summarize(default_coupling_study)
    fixed = study["fixed_airframe"]
    expected = {
        "pitch_moment_peak_n_m": fixed["axes"]["ty"]["unmodelled_peak"],
        "pitch_moment_rms_n_m": fixed["axes"]["ty"]["unmodelled_rms"],
        "pitch_moment_range_n_m": study["headline"]["exact_pitch_moment_range_n_m"],
        "force_peak_n": max(fixed["axes"][a]["unmodelled_peak"] for a in ("fx", "fy", "fz")),
        "com_shift_x_m": study["system_com_body_m"]["max_shift"][0],
        "com_shift_z_m": study["system_com_body_m"]["max_shift"][2],
        "paper_dtau_pitch_rms_error_n_m": fixed["axes"]["ty"]["lumped_rms_error_paper_reading"],
        "arm_mass_fraction": default.arm_mass_kg / default.total_mass_kg,
    }
    for name, value in expected.items():
        assert ours[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name


def test_a_vanishing_arm_mass_closes_the_closed_loop_gap(tmp_path):
    """With NFTSMC + FTO the gap to multibody vanishes with the arm's mass; the SMC's
    switching leaves a chattering limit cycle whose detail differs between plants even
    without an arm (0.2 mm, 0.2 mrad here), within the tolerance but not zero."""
    sweep = _sweep("""
name = "vanishing"
kind = "validity-map"
[base]
scenario = "paper-exp1"
pairs = ["nftsmc + fto", "smc + none"]
[set]
"scenario.initial.position" = [0.4, 0.4, 0.0, 0.0, 0.0, 0.0]
"scenario.fault.schedules" = []
"scenario.noise.bound" = 0.0
"scenario.arm_term.reading" = "none"
"scenario.arm_motion.start_s" = 0.2
"scenario.arm_motion.duration_s" = 0.5
[study]
settle_s = 0.2
[[axes]]
name = "robot.arm.mass_fraction"
values = [1e-6, 0.07673860911270984]
""")
    outcome = run_sweep(sweep, tmp_path / "v", workers=0, progress=False)
    light, paper = outcome.rows
    assert light["status"] == paper["status"] == "ok"
    for label in ("arm-ignored", "pitch-exact"):
        for gap in (
            "gap_peak_position_m",
            "gap_peak_attitude_rad",
            "gap_rms_position_m",
            "gap_rms_attitude_rad",
        ):
            small = light[f"nftsmc+fto.{label}.{gap}"]
            large = paper[f"nftsmc+fto.{label}.{gap}"]
            assert abs(small) < 1e-6, (label, gap, small)  # [m | rad]
            ratio = 1e-4 if label == "arm-ignored" else 1e-2
            assert abs(small) < ratio * abs(large), (label, gap, small, large)
        for pair in ("nftsmc+fto", "smc+none"):
            assert light[f"{pair}.{label}.valid"] is True
    assert paper["nftsmc+fto.arm-ignored.valid"] is False
    assert paper["smc+none.arm-ignored.valid"] is False
    assert light["ol.pitch_moment_peak_n_m"] < 1e-4 * paper["ol.pitch_moment_peak_n_m"]


ENVELOPE = """
name = "envelope"
kind = "fault-envelope"
[base]
scenario = "paper-exp1"
pairs = ["nftsmc + fto", "smc + none"]
[set]
"scenario.initial.position" = [0.4, 0.4, 0.0, 0.0, 0.0, 0.0]
"scenario.noise.bound" = 0.0
"scenario.arm_term.reading" = "none"
"scenario.arm_motion.start_s" = 0.3
"scenario.arm_motion.duration_s" = 0.6
"scenario.duration_s" = 1.2
"fault.onset_s" = 0.2
[[axes]]
name = "fault.rotors"
values = [1, [1, 2]]
[[axes]]
name = "fault.loss_fraction"
values = [0.0, 1.0]
"""


def test_fault_envelope_zero_loss_is_the_healthy_run_and_an_uncompensable_loss_fails():
    sweep = _sweep(ENVELOPE)
    points = {
        (
            p.values["fault.rotors"] if isinstance(p.values["fault.rotors"], int) else 12,
            p.values["fault.loss_fraction"],
        ): p
        for p in sweep.points()
    }
    zero, zero_pair = plan_point(sweep, points[(1, 0.0)]), plan_point(sweep, points[(12, 0.0)])
    assert zero.key == zero_pair.key  # no loss on rotor 1 or on rotors 1 and 2: one run
    record = compute_point(zero, toolkit_versions())
    assert record["status"] == "ok"
    from aero_pin.sim.spec import RunSpec

    for entry in zero.runs:
        spec = RunSpec.from_toml(entry.spec_toml)
        healthy = spec.replace(scenario=_without_fault(spec.scenario))
        result = run(healthy).result
        envelope = SurvivalEnvelope.from_options(zero.study)
        expected = fault_survival(result, 0.2, envelope, spec.make_robot().thrust_limits_n)
        expected = expected.as_dict()
        prefix = entry.pair.replace(" ", "")
        got = {
            k[len(prefix) + 1 :]: v
            for k, v in record["metrics"].items()
            if k.startswith(prefix + ".")
        }
        assert got == expected
        assert got["survived"] is True
    lost = compute_point(plan_point(sweep, points[(12, 1.0)]), toolkit_versions())
    assert lost["status"] == "ok"
    for pair in ("nftsmc+fto", "smc+none"):
        assert lost["metrics"][f"{pair}.survived"] is False
        assert lost["metrics"][f"{pair}.reason"]
    check = check_single_rotor_loss(load_robot())
    assert check.details["fatal"]  # the allocation cannot compensate a total rotor loss


def _without_fault(scenario):
    import dataclasses

    from aero_pin.disturbances import NoFault

    return dataclasses.replace(scenario, fault_schedule=NoFault())


def test_shipped_studies_parse_and_have_the_documented_size():
    validity = load_sweep("validity-map")
    points = validity.points()
    assert len(points) == 8 * 7 * 5
    task = plan_point(validity, points[0])
    assert sum(r.label == "multibody" for r in task.runs) * len(points) >= 500
    envelope = load_sweep("fault-envelope")
    assert len(envelope.points()) == 15 * 11 * 2
    assert len(load_sweep("validity-map-coarse").points()) == 12
    assert len(load_sweep("fault-envelope-coarse").points()) == 24
    first = plan_point(validity, points[0])
    again = plan_point(load_sweep("validity-map"), load_sweep("validity-map").points()[0])
    assert first.key == again.key  # keys come from the spec, never from time
    assert math.isclose(json.loads(json.dumps(first.values))["robot.arm.mass_fraction"], 0.02)


def test_bad_specs_and_other_versions_are_refused():
    with pytest.raises(ConfigError, match="unknown name 'robot.arm.colour'"):
        _sweep(TINY.replace("robot.arm.tip_mass_kg", "robot.arm.colour"))
    with pytest.raises(ConfigError, match="unknown key 'axis'"):
        _sweep(TINY + "\naxis = 1\n")
    with pytest.raises(ConfigError, match="give either --workers"):
        run_sweep(_sweep(TINY), "/nonexistent", workers=1, scheduler="tcp://127.0.0.1:1")
    sweep = _sweep(TINY)
    task = plan_point(sweep, sweep.points()[0])
    with pytest.raises(VersionMismatch, match="install the same aero_pin"):
        compute_point(task, {**toolkit_versions(), "aero_pin": "0.0.0"})


def test_pitch_exact_plant_applies_the_coupling_studys_fixed_pitch_moment():
    """The rigid-pitch-exact plant's lumped torque is the exact pitch moment of the planned
    motion: the coupling study's fixed-airframe ty, sample for sample."""
    import numpy as np

    from aero_pin.plants.factory import make_study_plant
    from aero_pin.plants.rigid import TY, planned_pitch_moment

    robot, exp1 = load_robot(), load_scenario("paper-exp1")
    study = run_coupling_study(robot, exp1.arm_motion, dt_s=0.01, margin_s=0.5)
    moment = planned_pitch_moment(robot, exp1.arm_motion)(study.t_s)
    np.testing.assert_allclose(moment, study.fixed.exact[:, TY], rtol=1e-12, atol=1e-12)
    plant = make_study_plant("rigid-pitch-exact", exp1, [0], robot)
    k = int(round(9.0 / exp1.dt_s))
    assert plant.name == "rigid-pitch-exact" and plant.arm_term is None
    assert plant._torque_table.stages(k)[0] == pytest.approx(
        planned_pitch_moment(robot, exp1.arm_motion)(np.array([k * exp1.dt_s]))[0], rel=1e-15
    )
