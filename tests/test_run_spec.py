"""The run spec: a result carries its whole description, timing is declared once, faults say
what they act on, and the report's prose follows the numbers it is given."""

from __future__ import annotations

import dataclasses
import json
import tomllib

import numpy as np
import pytest

from aero_pin import load_borinot, load_robot
from aero_pin.analysis.describe import fault_text
from aero_pin.analysis.reproduce import coupling_section, fidelity_section
from aero_pin.control import make_controller
from aero_pin.disturbances import (
    ConstantEffectiveness,
    FaultModel,
    NoFault,
    PaperFaultSchedule,
    StepEffectiveness,
)
from aero_pin.disturbances.targets import rotors_from_channels
from aero_pin.exceptions import ConfigError, ResultFileError
from aero_pin.metrics import result_metrics
from aero_pin.metrics.tracking import channel_tracking
from aero_pin.observers import make_observer
from aero_pin.plants import PaperPlant
from aero_pin.plants.factory import make_plant
from aero_pin.robot.source import RobotSource, robot_from_source
from aero_pin.scenarios import list_scenarios, load_scenario, parse_scenario
from aero_pin.scenarios.document import scenario_document, scenario_toml
from aero_pin.sim import LoopTiming, RunSpec, SimResult, run, run_closed_loop, run_spec
from aero_pin.sim.runner import make_law
from aero_pin.timing import Timing


@pytest.fixture(scope="module")
def short_exp1():
    return dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.3)


# -- scenario documents and specs round-trip -------------------------------------------


@pytest.mark.parametrize("name", list_scenarios())
def test_a_scenario_document_reads_back_to_the_same_scenario(name):
    scenario = load_scenario(name)
    again = parse_scenario(tomllib.loads(scenario_toml(scenario)), "round trip")
    assert again == scenario


def test_user_shaped_scenarios_round_trip_exactly():
    base = load_scenario("paper-exp1")
    for scenario in (
        dataclasses.replace(base, fault_schedule=NoFault(), noise_bound=0.0, arm_term=None),
        dataclasses.replace(
            base,
            fault_schedule=StepEffectiveness(3.0, (1, 1, 0.5, 1, 1, 1)) * PaperFaultSchedule(),
            fault_acts_on="rotors",
            x0=(0.1, -0.2, 0.3, 0.01, -0.02, 0.03),
        ),
        dataclasses.replace(base, fault_schedule=ConstantEffectiveness(0.8), seed=7),
    ):
        assert parse_scenario(scenario_document(scenario), "doc") == scenario


def test_a_spec_round_trips_through_toml_with_its_robot():
    spec = run_spec(load_scenario("paper-exp2"), "multibody", "smc", "none", load_borinot())
    again = RunSpec.from_toml(spec.to_toml())
    assert again == spec
    assert again.robot.name == "borinot_flynig_arm_2" and again.robot.origin == "borinot"
    rebuilt = robot_from_source(again.robot)
    assert RobotSource.of(rebuilt).sha256 == spec.robot.sha256
    assert rebuilt.model.nq == load_borinot().model.nq


def test_an_altered_robot_record_is_refused():
    doc = run_spec(load_scenario("paper-exp1")).as_dict()
    doc["robot"]["urdf_xml"] = doc["robot"]["urdf_xml"].replace("3.85", "3.95")
    with pytest.raises(ConfigError, match="does not match its URDF and sidecar"):
        RunSpec.from_dict(doc)


def test_a_spec_records_every_gain_and_option():
    from aero_pin.control import SMC, SMCGains

    gains = dataclasses.replace(SMCGains(), c=SMCGains().c * 2)
    spec = run_spec(
        load_scenario("paper-exp1"), "paper", SMC(gains), make_observer("fto", lipschitz=7.0)
    )
    again = RunSpec.from_toml(spec.to_toml())
    assert np.array_equal(again.make_controller().gains.c, SMCGains().c * 2)
    assert again.make_observer().lipschitz == 7.0


# -- results carry the spec --------------------------------------------------------------


def test_a_result_carries_its_spec_and_is_scored_from_it(tmp_path, short_exp1):
    healthy = dataclasses.replace(short_exp1, fault_schedule=NoFault())
    result = run(run_spec(healthy, "paper")).result
    loaded = SimResult.load(result.save(tmp_path / "r.npz"))
    assert loaded.spec == result.spec and loaded.spec.scenario.fault_schedule == NoFault()
    assert result_metrics(loaded) == result_metrics(result)


def test_an_older_result_is_refused_with_a_clear_message(tmp_path, short_exp1):
    result = run(run_spec(short_exp1)).result
    path = result.save(tmp_path / "r.npz")
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files if k != "spec_toml"}
    header = json.loads(str(arrays["header_json"]))
    header["format"] = "aero_pin.result/1"
    arrays["header_json"] = np.array(json.dumps(header))
    old = tmp_path / "old.npz"
    np.savez(old, **arrays)
    with pytest.raises(ResultFileError, match="earlier aero_pin and carries no run spec"):
        SimResult.load(old)


def test_result_shapes_are_checked(short_exp1):
    result = run(run_spec(short_exp1)).result
    with pytest.raises(Exception, match=r"SimResult.u has shape"):
        dataclasses.replace(result, u=result.u[:, :, :3])


def test_a_metadata_string_is_never_opened(tmp_path, short_exp1):
    """The replay reads the spec; a scenario name that looks like a path is only a name."""
    from aero_pin.viewer.trajectory import trajectory_from_result

    sneaky = dataclasses.replace(short_exp1, name="../../../etc/passwd")
    result = run(run_spec(sneaky)).result
    result.metadata["scenario"] = "../../../etc/passwd"
    traj = trajectory_from_result(result)
    assert traj.n_samples == result.t_s.size


# -- timing is declared once -------------------------------------------------------------


def test_the_loop_refuses_a_plant_built_for_another_step(short_exp1):
    plant = PaperPlant(dt_s=1e-3, duration_s=4.0)
    law = make_law(plant, make_controller("nftsmc"), Timing(4.0, 2e-3))
    x0 = np.zeros((1, 6))
    with pytest.raises(
        ConfigError, match=r"^plant 'paper' was built for dt = 0.001 s but the run steps at 0.002 s"
    ):
        run_closed_loop(plant, law, make_observer("none"), x0, x0, x0, LoopTiming(4.0, 2e-3))
    with pytest.raises(ConfigError, match="built for 4.0 s"):
        run_closed_loop(plant, law, make_observer("none"), x0, x0, x0, LoopTiming(5.0, 1e-3))


def test_timing_refuses_a_fractional_step_count():
    assert Timing(0.3, 1e-3).n_steps == 300
    with pytest.raises(ConfigError, match="whole number of control steps"):
        Timing(1.0, 0.3)


# -- faults say what they act on ---------------------------------------------------------


def test_a_uniform_fault_maps_between_channels_and_rotors():
    values = np.array([[1.0] * 6, [0.9] * 6])
    np.testing.assert_array_equal(rotors_from_channels(values), values)
    values[1, 2] = 0.5
    assert rotors_from_channels(values) is None


def test_plants_refuse_a_fault_of_the_other_side_unless_uniform(short_exp1):
    robot = load_robot()
    rotor3 = dataclasses.replace(
        short_exp1, fault_schedule=StepEffectiveness(0.1, (1, 1, 0.5, 1, 1, 1))
    )
    with pytest.raises(ConfigError, match="acts on channels with entries that differ"):
        make_plant("multibody", rotor3, [0], robot=robot)
    per_rotor = dataclasses.replace(rotor3, fault_acts_on="rotors")
    make_plant("multibody", per_rotor, [0], robot=robot)  # accepted
    with pytest.raises(ConfigError, match="the paper plant applies effectiveness per channel"):
        make_plant("paper", per_rotor, [0])
    uniform = dataclasses.replace(short_exp1, fault_acts_on="rotors")
    make_plant("paper", uniform, [0])  # 10 % on every rotor = 10 % on every channel
    with pytest.raises(ConfigError, match="not allowed with reading = 'additive'"):
        FaultModel(NoFault(), "additive", "rotors")


def test_a_rotor_fault_hits_only_that_rotor_on_the_multibody_plant(short_exp1):
    robot = load_robot()
    scenario = dataclasses.replace(
        short_exp1,
        fault_schedule=StepEffectiveness(0.1, (1, 1, 0.5, 1, 1, 1)),
        fault_acts_on="rotors",
        noise_bound=0.0,
    )
    result = run(run_spec(scenario, "multibody", robot=robot), robot).result
    rho = result.extra["rotor_effectiveness"][:, 0]
    late = result.t_s > 0.11
    np.testing.assert_array_equal(rho[late][:, 2], 0.5)
    np.testing.assert_array_equal(np.delete(rho[late], 2, axis=1), 1.0)


# -- metrics ----------------------------------------------------------------------------


def test_settling_is_the_last_entry_into_the_band_over_the_whole_run():
    t = np.arange(0.0, 10.0, 0.01)
    x = np.where(t < 2.0, t / 2.0, 1.0)  # reaches the set-point 1 at 2 s
    x = np.where(t > 8.1, 1.0 + (t - 8.1), x)  # and leaves it for good after the onset at 8 s
    m = channel_tracking(t, x, 1.0, onset_s=8.0)
    assert m.settling_time_before_onset_s == pytest.approx(1.97, abs=0.011)
    assert m.settling_time_s is None and m.settling_time_after_onset_s is None
    early = channel_tracking(t, np.where(t > 7.9, 1.0 + (t - 7.9), x), 1.0, onset_s=8.0)
    assert early.settling_time_before_onset_s is None  # outside the band when the segment ends


# -- robots through the command line ------------------------------------------------------


def test_simulate_on_borinot_and_rerun_from_its_spec(tmp_path, cli):
    (tmp_path / "short.toml").write_text('name = "short"\nduration_s = 0.2\n')
    done = cli(
        "simulate",
        "short.toml",
        "--plant",
        "rigid-exact",
        "--robot",
        "borinot",
        "--out",
        "a",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    first = SimResult.load(tmp_path / "a/result.npz")
    assert first.spec.robot.origin == "borinot" and first.spec.plant == "rigid-exact"
    again = cli("simulate", "--spec", "a/spec.toml", "--out", "b", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert SimResult.load(tmp_path / "b/result.npz").equals(first)
    both = cli("simulate", "--spec", "a/spec.toml", "--plant", "paper", "--out", "c", cwd=tmp_path)
    assert both.returncode == 2 and "drop --plant" in both.stderr


def test_a_study_that_cannot_use_the_robot_refuses_before_computing(tmp_path):
    from aero_pin.robot import write_robot_files

    urdf, rotors = write_robot_files(tmp_path / "robot")
    text = urdf.read_text()
    assert "arm_joint_2" in text
    three = load_robot(urdf, rotors)
    assert three.n_arm == 2  # the generated robot has the paper's two joints
    scenario = dataclasses.replace(
        load_scenario("paper-exp1"),
        arm_motion=dataclasses.replace(
            load_scenario("paper-exp1").arm_motion, q0_rad=(0.0,), qf_rad=(0.1,)
        ),
        arm_motion_fit="exact",  # a 1-joint motion meant for exactly one joint
    )
    from aero_pin.studies import require_arm_motion_fits

    with pytest.raises(ConfigError, match="the fidelity study cannot use robot .* has 2"):
        require_arm_motion_fits(three, scenario, "the fidelity study")


# -- report prose follows the numbers -------------------------------------------------------


def _coupling_summary(**lumped) -> dict:
    from aero_pin.analysis.coupling_report import write_coupling  # noqa: F401 (shape source)

    term = {"amplitude": 0.18, "start_s": 8.0, "end_s": 11.0} | lumped
    axis = dict.fromkeys(("exact_peak", "exact_rms", "unmodelled_rms", "unmodelled_peak"), 0.1) | {
        "lumped_rms_error_torque_reading": 0.1,
        "lumped_rms_error_paper_reading": 0.1,
    }
    part = {"start_n_m": 0.4, "end_n_m": -0.4, "range_n_m": 0.8, "peak_n_m": 0.03}
    return {
        "robot": "r",
        "robot_origin": "default",
        "scenario": "paper-exp1",
        "paper_vehicle": {"total_mass_kg": 4.17, "inertia_kg_m2": [0.29, 0.31, 0.15]},
        "lumped_term": term,
        "motion": {"q0_rad": [-0.2, -0.5], "qf_rad": [0.3, 0.1], "start_s": 8.0, "duration_s": 3.0},
        "arm_mass_kg": 0.32,
        "iyy_kg_m2": 0.29,
        "window_s": [7.0, 12.0],
        "samples": 5001,
        "headline": {
            "exact_pitch_moment_range_n_m": 0.8,
            "lumped_peak_torque_reading_n_m": term["amplitude"],
            "lumped_peak_paper_reading_n_m": 0.05,
            "exact_range_over_lumped_peak_torque_reading": 4.4,
            "exact_range_over_lumped_peak_paper_reading": 15.0,
        },
        "fixed_airframe": {
            "axes": {"fx": axis, "ty": axis},
            "pitch_moment_split": {"total": part, "static": part, "inertial": part},
        },
        "free_airframe_g0": {
            "airframe_displacement_m": 0.017,
            "airframe_peak_pitch_rad": 0.1,
            "momentum_drift_max": [1e-15],
        },
        "system_com_body_m": {"start": [0.01, 0, -0.1], "end": [-0.01, 0, -0.1]},
        "system_inertia_diag_kg_m2": {"min": [0.3, 0.33, 0.2], "max": [0.3, 0.34, 0.2]},
    }


def test_the_coupling_prose_follows_the_lumped_term_and_motion():
    text = coupling_section(_coupling_summary())
    assert "d_tau = 0.18 cos(pi t / 3)" in text and "[8, 11] s" in text
    assert "model uses 0.31 throughout" in text  # the paper vehicle's Iyy, from the JSON
    moved = coupling_section(_coupling_summary(amplitude=0.25, start_s=6.0, end_s=9.5))
    assert "d_tau = 0.25 cos(pi t / 3)" in moved and "[6, 9.5] s" in moved
    assert "before t = 6 s and after t = 9.5 s" in moved and "0.18" not in moved


def test_the_fidelity_prose_follows_the_scenario_documents():
    shipped = load_scenario("paper-exp1")
    later = dataclasses.replace(shipped, fault_schedule=StepEffectiveness(5.0, 0.7))
    assert "0.9 on all six channels from 8 s" in fault_text(scenario_document(shipped))
    assert "0.7 on all six channels from 5 s" in fault_text(scenario_document(later))
    per_rotor = dataclasses.replace(
        shipped, fault_schedule=StepEffectiveness(4.0, (1, 1, 0.6, 1, 1, 1)), fault_acts_on="rotors"
    )
    assert "0.6 on rotor 3 from 4 s" in fault_text(scenario_document(per_rotor))

    def document(scenario):
        plants = {
            p: {
                "channels": {
                    c: {
                        "settling_time_s": 1.0,
                        "peak_deviation_after_onset": 0.001,
                        "final_error": 0.001,
                    }
                    for c in ("x", "y", "z", "theta")
                },
                "estimation_vs_true_gamma": None,
                "rotors": {},
                "complete": True,
                "onset_s": 5.0,
            }
            for p in ("paper", "rigid-lumped", "rigid-exact", "multibody")
        }
        gap = {c: {"peak_deviation_after_onset": 0.0, "final_error": 0.0} for c in ("x", "theta")}
        runs = {
            f"{scenario.name}/{k}": {
                "plants": plants,
                "gaps": {"rigid-lumped_minus_multibody": gap},
            }
            for k in ("nftsmc + fto", "smc + none")
        }
        return {
            "document": {
                "robot": "r",
                "robot_origin": "default",
                "paper_plant": "the paper's model",
                "scenarios": {scenario.name: scenario_document(scenario)},
                "runs": runs,
                "figures": [],
            }
        }

    coupling = _coupling_summary()
    text, _ = fidelity_section(document(later), [], coupling)
    assert "0.7 on all six channels from 5 s" in text and "0.9 on all six" not in text


def test_oscillation_is_measured_by_amplitude_frequency_and_growth():
    from aero_pin.metrics.signals import oscillation

    t = np.arange(0.0, 20.0, 1e-3)
    steady = 0.02 + 0.005 * np.sin(2 * np.pi * 1.25 * t)
    m = oscillation(t, steady)
    assert m["amplitude"] == pytest.approx(0.005, rel=1e-3)
    assert m["frequency_hz"] == pytest.approx(1.25, abs=0.25)  # 4 s window: 0.25 Hz bins
    assert m["growing"] is False
    growing = 0.001 * np.exp(0.5 * t) * np.sin(2 * np.pi * 3.0 * t)
    assert oscillation(t, growing)["growing"] is True
    assert oscillation(t, np.zeros_like(t))["amplitude"] == 0.0


def test_simulate_takes_a_feedforward_and_records_it(tmp_path, cli):
    (tmp_path / "short.toml").write_text('name = "short"\nduration_s = 0.3\n')
    done = cli(
        "simulate",
        "short.toml",
        "--plant",
        "rigid-exact",
        "--feedforward",
        "exact",
        "--out",
        "ff",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    spec = SimResult.load(tmp_path / "ff/result.npz").spec
    assert spec.feedforward == "exact" and spec.label == "nftsmc + fto + exact feed-forward"
    assert RunSpec.from_toml((tmp_path / "ff/spec.toml").read_text()) == spec
    bad = cli("simulate", "short.toml", "--feedforward", "exact", "--out", "bad", cwd=tmp_path)
    assert bad.returncode == 2 and "needs a plant with an arm" in bad.stderr
    assert not (tmp_path / "bad").exists()
