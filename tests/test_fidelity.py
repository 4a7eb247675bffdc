"""The fidelity study on a shortened experiment, and ``simulate --plant`` on a rotorcraft plant."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aero_pin.analysis.fidelity import PLANTS, write_fidelity
from aero_pin.sim import SimResult

ON_ONE_WORKER = pytest.mark.xdist_group("fidelity")
"""The tests of the :func:`fidelity` fixture run on one xdist worker, so the study runs once."""


@pytest.fixture(scope="module")
def fidelity(tmp_path_factory):
    out = tmp_path_factory.mktemp("fidelity")
    study = write_fidelity(
        out, lambda m: None, scenarios=("paper-exp2",), duration_s=9.0, variants=False
    )
    return out, study


@ON_ONE_WORKER
def test_every_plant_ran_and_the_gaps_are_differences_of_their_metrics(fidelity):
    out, _ = fidelity
    doc = json.loads((out / "fidelity.json").read_text())
    run = doc["runs"]["paper-exp2/nftsmc + fto"]
    assert set(run["plants"]) == set(PLANTS)
    lumped = run["plants"]["rigid-lumped"]["channels"]["x"]["peak_deviation_after_onset"]
    truth = run["plants"]["multibody"]["channels"]["x"]["peak_deviation_after_onset"]
    gap = run["gaps"]["rigid-lumped_minus_multibody"]["x"]["peak_deviation_after_onset"]
    assert gap == pytest.approx(lumped - truth, abs=1e-15)
    for name in doc["figures"]:
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


@ON_ONE_WORKER
def test_rotorcraft_results_log_what_the_viewer_needs(fidelity):
    _, study = fidelity
    result = study["study"]["paper-exp2/nftsmc + fto"]["multibody"]["result"]
    n = result.t_s.size
    for name, width in (
        ("base_position_m", 3),
        ("base_quaternion_xyzw", 4),
        ("q_arm_rad", 2),
        ("rotor_thrust_n", 6),
        ("rotor_effectiveness", 6),
        ("arm_wrench_body", 6),
    ):
        assert result.extra[name].shape == (n, 1, width), name
    # the arm follows the scripted cycloid's start before 8 s, and rotors fault to 0.9 at 8 s
    np.testing.assert_allclose(result.extra["q_arm_rad"][0, 0], np.radians([-20, -30]), atol=1e-9)
    rho = result.extra["rotor_effectiveness"][:, 0]
    assert np.all(rho[result.t_s < 7.99] == 1.0) and np.all(rho[result.t_s > 8.01] == 0.9)
    # thrusts stay within the rotor limits
    assert result.extra["rotor_thrust_n"].min() >= 0 and result.extra["rotor_thrust_n"].max() <= 15


def test_simulate_on_the_multibody_plant(tmp_path, cli):
    (tmp_path / "short.toml").write_text(
        'name = "short"\nduration_s = 1.0\n[arm_motion]\nq0_deg = [0.0, 0.0]\nqf_deg = [0.0, 0.0]\n'
    )
    done = cli("simulate", "short.toml", "--plant", "multibody", "--out", "run", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    result = SimResult.load(tmp_path / "run/result.npz")
    assert result.metadata["plant"] == "multibody" and result.metadata["robot"]
    assert result.metadata["control_law"] == "cascade-nftsmc"
    # hovering at the origin from rest, arm hanging still, no noise: it stays there
    assert np.abs(result.x[:, 0, :3]).max() < 1e-6
    bad = cli("simulate", "short.toml", "--plant", "flat", "--out", "bad", cwd=tmp_path)
    assert bad.returncode == 2 and "valid plants: paper, rigid-lumped" in bad.stderr


def _runs(truth_x, lumped_x):
    def plant(x):
        return {"channels": {c: {"final_error": x if c == "x" else 1e-4} for c in "xyz"}}

    runs = {
        f"{s}/{k}": {
            "plants": {
                "multibody": plant(truth_x),
                "rigid-lumped": plant(lumped_x),
                "paper": plant(1e-6),
            }
        }
        for s in ("paper-exp1", "paper-exp2")
        for k in ("nftsmc + fto", "smc + none")
    }
    return {"runs": runs, "scenarios": {"paper-exp1": {}, "paper-exp2": {}}}


COUPLING = {
    "headline": {"exact_pitch_moment_range_n_m": 0.83},
    "lumped_term": {"amplitude": 0.18, "start_s": 8.0, "end_s": 11.0},
}


def test_the_report_conclusion_follows_the_numbers():
    from aero_pin.analysis.reproduce import fidelity_conclusion

    text = fidelity_conclusion(_runs(0.2, 0.001), COUPLING)
    assert "does not hold position within 1 cm" in text and "200x too optimistic" in text
    text = fidelity_conclusion(_runs(0.002, 0.0015), COUPLING)
    assert "holds position within 1 cm" in text and "close to the truth" in text
    assert "does not hold" not in text and "0.83 N m" in text
    assert "a 3 s transient of at most 0.18" in text
    other = {**COUPLING, "lumped_term": {"amplitude": 0.3, "start_s": 5.0, "end_s": 6.5}}
    assert "a 1.5 s transient of at most 0.3" in fidelity_conclusion(_runs(0.2, 0.001), other)


@ON_ONE_WORKER
def test_attitude_metrics_on_rotorcraft_plants_are_against_the_commanded_attitude(fidelity):
    out, study = fidelity
    doc = json.loads((out / "fidelity.json").read_text())
    run = doc["runs"]["paper-exp2/nftsmc + fto"]["plants"]
    mb = run["multibody"]["channels"]["theta"]
    assert mb["reference"] == "commanded attitude"
    assert mb["overshoot_pct"] is None and "no step" in mb["not_applicable"]["overshoot_pct"]
    assert run["paper"]["channels"]["theta"]["reference"] == "set-point"
    # the logged reference is what the metric measured against: recompute the final error
    result = study["study"]["paper-exp2/nftsmc + fto"]["multibody"]["result"]
    ref = result.extra["attitude_reference_rad"][:, 0, 1]
    last = result.t_s >= result.t_s[-1] - 1.0
    expected = np.mean(np.abs(ref[last] - result.x[last, 0, 4]))
    assert mb["final_error"] == pytest.approx(expected, rel=1e-12)
    # the SMC runs without an observer: no estimation metrics, with the reason
    smc = doc["runs"]["paper-exp2/smc + none"]["plants"]["multibody"]["channels"]["x"]
    assert smc["estimation"] is None and "no observer" in smc["not_applicable"]["estimation"]


def test_the_controller_variants_answer_observer_or_feedforward(robot):
    """Short arm-only run on multibody: the exact feed-forward removes most of what the
    lumped model misses, the lumped one changes nothing, and with the exact feed-forward the
    observer's estimate shrinks to the residual."""
    import dataclasses

    from aero_pin.analysis.controller_variants import (
        arm_only_scenario,
        run_variants,
        variants_conclusion,
    )

    base = arm_only_scenario()
    scenario = dataclasses.replace(
        base,
        duration_s=4.0,
        noise_bound=0.0,
        arm_motion=dataclasses.replace(base.arm_motion, duration_s=1.5),
    )
    variants = run_variants(robot, lambda m: None, scenario)
    for controller in ("nftsmc",):
        v = variants[controller]
        neither = v["neither"]["position_error_peak_m"]
        assert v["exact feed-forward only"]["position_error_peak_m"] < 0.1 * neither
        assert v["observer only"]["position_error_peak_m"] < 0.1 * neither
        lumped = v["lumped feed-forward only"]["position_error_peak_m"]
        assert abs(lumped - neither) < 0.2 * neither
        both = v["exact feed-forward + observer"]["observer_pitch_estimate_rms_rad_s2"]
        assert both < 0.3 * v["observer only"]["observer_pitch_estimate_rms_rad_s2"]
    text = variants_conclusion(variants)
    assert "With the NFTSMC, the best is" in text and "lumped feed-forward does nothing" in text


@ON_ONE_WORKER
def test_the_fidelity_commands_report_reads_the_study(fidelity):
    """``aero-pin fidelity``'s report from a real (shortened) study: a row per run and plant,
    each with its outcome, the conclusion, the figures, and no sentence with a hole."""
    from aero_pin.analysis.fidelity import fidelity_report
    from aero_pin.analysis.lost import holes

    out, _ = fidelity
    doc = json.loads((out / "fidelity.json").read_text())
    text = fidelity_report(doc)
    rows = [line for line in text.splitlines() if line.startswith("| paper-exp2/")]
    assert len(rows) == 2 * len(PLANTS)  # NFTSMC + FTO and the SMC, on every plant
    for line in rows:
        outcome = line.split("|")[3].strip()
        run, plant = (c.strip() for c in line.split("|")[1:3])
        metrics = doc["runs"][run]["plants"][plant]
        assert outcome == "complete" if metrics["complete"] else outcome.startswith("**lost at")
    assert "**Conclusion.** On the multibody plant, NFTSMC + FTO" in text
    assert all(f"]({name})" in text for name in doc["figures"])
    assert holes(text) == []


def test_the_study_flies_the_allocation_asked_for_on_every_plant_with_rotors(robot):
    from aero_pin.analysis.fidelity import fidelity_specs

    specs = fidelity_specs(robot, ("paper-exp2",), 1.0, "fault-aware")
    study = [s for s in specs if s.scenario.name == "paper-exp2"]
    assert {s.plant for s in study} == set(PLANTS)
    for spec in study:
        assert spec.allocation == ("pinv" if spec.plant == "paper" else "fault-aware")


@ON_ONE_WORKER
def test_the_report_names_the_allocation(fidelity):
    from aero_pin.analysis.fidelity import fidelity_report

    out, _ = fidelity
    doc = json.loads((out / "fidelity.json").read_text())
    assert doc["allocation"] == "pinv"
    assert "; the paper's least-norm allocation." in fidelity_report(doc)
    doc["allocation"] = "fault-aware"
    assert "; the `fault-aware` allocation on the rotorcraft plants." in fidelity_report(doc)
