"""The cascade's fault-aware allocation (``allocation = "fault-aware"``, docs/allocation.md):
the paper's bits without a fault, the hover it holds where the least-norm allocation flips,
the detection delay to the sample, the compiled and the Python loops alike, and the run spec,
the command line and the sweep names that choose it."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from aero_pin.control import NFTSMC
from aero_pin.control.allocation import FaultAwareAllocation
from aero_pin.control.fault_detection import KnownEffectiveness, detection_delay_steps
from aero_pin.exceptions import ConfigError, SimulationDiverged
from aero_pin.observers import FiniteTimeObserver
from aero_pin.plants.factory import make_plant
from aero_pin.robot import load_robot
from aero_pin.scenarios import load_scenario, parse_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim import RunSpec, SimResult, run, run_spec
from aero_pin.sim.loop import LOGGED, LoopTiming, run_closed_loop
from aero_pin.sim.runner import make_law
from aero_pin.sweep.point_specs import build_point
from aero_pin.sweep.reader import parse_sweep
from aero_pin.sweep.spec import Point
from aero_pin.timing import Timing
from aero_pin.vehicle.rotor_dynamics import RotorDynamics

SET_POINT = np.array([0.4, 0.4, 0.0])
ONSET_S = 1.0
ONSET_K = 1000
"""The fault's onset [s] and its sample at 1 kHz."""


def hover(loss: float, arm_moving: bool = True, duration_s: float = 8.0, onset_s=ONSET_S):
    """The fault envelope's hover (paper-exp1's set-point, no noise, no lumped term, the arm
    moving from 3 s to 6 s or held at its start pose) with rotor 1 losing ``loss`` at
    ``onset_s``."""
    doc = copy.deepcopy(scenario_document(load_scenario("paper-exp1")))
    doc["name"] = "hover-rotor-1"
    doc["initial"]["position"] = [0.4, 0.4, 0.0, 0.0, 0.0, 0.0]
    doc["noise"]["bound"] = 0.0
    doc["arm_term"]["reading"] = "none"
    doc["arm_motion"]["start_s"] = 3.0 if arm_moving else duration_s + 1.0
    doc["duration_s"] = duration_s
    step = {"kind": "step", "t_step_s": onset_s, "rho_after": [1.0 - loss] + [1.0] * 5}
    doc["fault"] = {"reading": "multiplicative", "acts_on": "rotors", "schedules": [step]}
    return parse_scenario(doc, "hover")


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def fly(scenario, allocation, delay_s=0.1, plant="multibody"):
    """``(result, diverged)`` of NFTSMC + FTO with ``allocation``."""
    spec = run_spec(
        scenario, plant, "nftsmc", "fto", allocation=allocation, fault_detection_delay_s=delay_s
    )
    try:
        return run(spec).result, False
    except SimulationDiverged as exc:
        return exc.partial, True


def position_error(result, from_s=ONSET_S):
    """The largest distance from the set-point from ``from_s`` on [m]."""
    error = np.linalg.norm(result.x[:, 0, :3] - SET_POINT, axis=1)
    return float(error[result.t_s >= from_s].max())


def commands(result):
    return result.extra["rotor_thrust_cmd_n"][:, 0]


# -- without a fault: the paper's allocation -------------------------------------------------


def test_with_no_fault_the_fault_aware_allocation_flies_the_pinv_bits(robot):
    scenario = hover(0.0, duration_s=6.0)
    pinv, _ = fly(scenario, "pinv")
    aware, _ = fly(scenario, "fault-aware")
    for name in LOGGED:
        assert np.array_equal(getattr(pinv, name), getattr(aware, name)), name
    for name in pinv.extra:
        assert np.array_equal(pinv.extra[name], aware.extra[name]), name
    # the allocator itself (not its healthy shortcut) returns the least-norm thrusts of the
    # wrench they make, at every sample of the run (no limit was reached in it)
    thrusts = commands(pinv)
    t_min, t_max = robot.thrust_limits_n
    assert np.all((thrusts > t_min) & (thrusts < t_max))
    allocator = FaultAwareAllocation(robot.allocation, robot.thrust_limits_n)
    again = allocator.batch(thrusts @ robot.allocation[2:6].T)
    np.testing.assert_allclose(again, thrusts, rtol=0.0, atol=1e-12 * float(np.max(t_max)))


# -- the hover with a rotor lost -------------------------------------------------------------


def test_rotor_1_losing_70_percent_flips_pinv_and_the_fault_aware_allocation_holds():
    scenario = hover(0.7)
    pinv, diverged = fly(scenario, "pinv")
    assert diverged and "tilted" in pinv.status
    assert 4.5 < pinv.t_s[-1] < 5.5  # measured: 98 deg at 4.901 s, during the arm motion
    aware, diverged = fly(scenario, "fault-aware")
    assert not diverged
    # measured 9.18 mm, at 1.38 s: the 0.1 s the fault goes unseen, then the observer
    # unlearning the loss it had estimated as a disturbance
    assert position_error(aware) < 0.01
    assert np.linalg.norm(aware.x[-1, 0, :3] - SET_POINT) < 1e-5  # measured 0.13 um
    known_at_once, diverged = fly(scenario, "fault-aware", delay_s=0.0)
    assert not diverged
    assert position_error(known_at_once) < 1e-5  # measured 1.85 um


def test_rotor_1_dead_with_the_arm_at_rest_is_held_on_five_rotors(robot):
    scenario = hover(1.0, arm_moving=False)
    _, diverged = fly(scenario, "pinv")
    assert diverged  # measured: lost at 2.6 s
    aware, diverged = fly(scenario, "fault-aware")
    assert not diverged
    assert np.linalg.norm(aware.x[-1, 0, :3] - SET_POINT) < 1e-5  # measured 0.097 um
    final = commands(aware)[-1]
    assert final[0] == 0.0  # the dead rotor is commanded its lower limit
    # the thrusts a separate hover analysis gave: within 0.2 N (measured 0.02 .. 0.17 N)
    np.testing.assert_allclose(final, [0.0, 9.8, 10.2, 0.79, 10.2, 9.8], atol=0.2)
    rows = robot.allocation[2:6]
    weight = robot.total_mass_kg * robot.gravity_m_s2  # the thrust holds it, slightly tilted:
    assert float(rows[0] @ final) == pytest.approx(weight, rel=1e-4)  # measured 1.3e-5 over
    # the loop's allocation is the front's on the wrench it makes: least norm on five rotors
    rho = np.array([0.0, 1, 1, 1, 1, 1])
    again = FaultAwareAllocation(robot.allocation, robot.thrust_limits_n)(rows @ (rho * final), rho)
    np.testing.assert_allclose(again.thrusts_n, final, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("delay_s", [0.05, 0.1])
def test_the_allocation_changes_exactly_the_detection_delay_after_the_onset(delay_s):
    scenario = hover(0.7, duration_s=1.2)
    pinv, _ = fly(scenario, "pinv")
    aware, _ = fly(scenario, "fault-aware", delay_s)
    differs = np.flatnonzero(np.any(commands(pinv) != commands(aware), axis=1))
    assert differs[0] == ONSET_K + round(delay_s * 1000)  # the first sample that knows


# -- the compiled loop and the Python loop ---------------------------------------------------


class Subclassed(NFTSMC):
    """The NFTSMC as a user's controller: its law runs in Python between the cascade's
    compiled halves (``finish_batch``)."""


@pytest.mark.parametrize("lag", [None, RotorDynamics(0.02, 0.03)])
def test_the_python_loop_gives_the_compiled_loops_bits(robot, lag):
    # with the rotor lag the cascade models its vehicle: the observer is told the lagged
    # thrusts the allocation counts on (kernels.told_input.told_into)
    scenario = dataclasses.replace(hover(0.7, duration_s=0.7, onset_s=0.25), rotor_dynamics=lag)
    plant_name = "multibody" if lag is None else "vehicle"
    results = []
    for engine, controller in (("compiled", NFTSMC()), ("python", NFTSMC())) + (
        (("python", Subclassed()),) if lag is None else ()
    ):
        plant = make_plant(plant_name, scenario, [0], robot=robot)
        law = make_law(plant, controller, scenario.timing, None, "fault-aware", 0.05)
        x0, v0 = scenario.initial_state(1)
        results.append(
            run_closed_loop(
                plant, law, FiniteTimeObserver(), x0, v0, scenario.target(1),
                LoopTiming(scenario.duration_s, scenario.dt_s), engine=engine,
            )
        )  # fmt: skip
    first = results[0]
    plant = make_plant(plant_name, scenario, [0], robot=robot)
    x0, v0 = scenario.initial_state(1)
    blind = run_closed_loop(
        plant, make_law(plant, NFTSMC(), scenario.timing), FiniteTimeObserver(), x0, v0,
        scenario.target(1), LoopTiming(scenario.duration_s, scenario.dt_s),
    )  # fmt: skip
    differs = np.flatnonzero(np.any(commands(first) != commands(blind), axis=1))
    assert differs[0] == 300  # the loss is allocated from 0.25 s + 0.05 s on
    for other in results[1:]:
        for name in LOGGED:
            assert np.array_equal(getattr(first, name), getattr(other, name)), name
        for name in first.extra:
            assert np.array_equal(first.extra[name], other.extra[name]), name


# -- what the controller knows ---------------------------------------------------------------


def test_the_known_effectiveness_is_the_schedule_d_samples_late_and_healthy_before():
    timing = Timing(2.0, 1e-3)

    def rho(t):
        return np.stack([np.where(t >= 1.0, 0.3, 1.0), 0.5 + 0.1 * t], axis=-1)

    known = KnownEffectiveness(rho, 2, 0.1, timing, chunk_steps=500)
    assert known.delay_steps == 100
    block = known.block(0, 2001)
    assert np.all(block[:100] == 1.0)  # before t = delay: healthy
    k = np.arange(100, 2001)
    np.testing.assert_array_equal(block[100:], rho((k - 100) * 1e-3))
    assert block[1099, 0] == 1.0 and block[1100, 0] == 0.3
    for k in (0, 99, 100, 499, 500, 1100, 2000):  # one row at a time: the same blocks
        np.testing.assert_array_equal(known.at(k), block[k])
    assert detection_delay_steps(0, timing) == 0


@pytest.mark.parametrize(
    ("delay", "message"),
    [
        (-0.1, r"fault_detection_delay_s = -0\.1; need a finite value >= 0"),
        (float("nan"), "need a finite value >= 0"),
        (0.0005, r"0\.0005 is not a whole number of control periods \(0\.001 s\)"),
        ("0.1", "need a number >= 0"),
    ],
)
def test_a_bad_detection_delay_is_refused_naming_it(delay, message):
    with pytest.raises(ConfigError, match=message):
        run_spec(hover(0.7), "multibody", allocation="fault-aware", fault_detection_delay_s=delay)


# -- the run spec, the command line, the sweep names -----------------------------------------


def test_the_allocation_round_trips_through_the_run_spec():
    spec = run_spec(hover(0.7), "multibody", allocation="fault-aware", fault_detection_delay_s=0.05)
    text = spec.to_toml()
    assert 'allocation = "fault-aware"' in text and "fault_detection_delay_s = 0.05" in text
    again = RunSpec.from_toml(text)
    assert again == spec
    assert (again.allocation, again.fault_detection_delay_s) == ("fault-aware", 0.05)
    assert spec.label == "nftsmc + fto + fault-aware allocation"
    assert str(spec.key) == "hover-rotor-1/nftsmc + fto + fault-aware allocation"
    default = run_spec(hover(0.7), "multibody")
    assert (default.allocation, default.fault_detection_delay_s) == ("pinv", 0.1)
    assert default.label == "nftsmc + fto"
    old = default.as_dict()  # a spec written before the option reads as the paper's
    del old["allocation"], old["fault_detection_delay_s"]
    assert RunSpec.from_dict(old) == default


def test_an_unknown_allocation_and_one_without_rotors_are_refused():
    with pytest.raises(ConfigError, match="allocation = 'magic'; allowed: pinv, fault-aware"):
        run_spec(hover(0.7), "multibody", allocation="magic")
    doc = run_spec(hover(0.7), "multibody").as_dict()
    doc["allocation"] = 3
    with pytest.raises(ConfigError, match="allocation = 3; allowed: pinv, fault-aware"):
        RunSpec.from_dict(doc)
    with pytest.raises(ConfigError, match="needs a plant with rotors"):
        run_spec(hover(0.7), "paper", allocation="fault-aware")


def test_simulate_takes_the_allocation_and_records_it(tmp_path, cli):
    (tmp_path / "short.toml").write_text('name = "short"\nduration_s = 0.2\n')
    done = cli(
        "simulate", "short.toml", "--plant", "multibody", "--allocation", "fault-aware",
        "--fault-detection-delay-s", "0.05", "--out", "fa", cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    spec = SimResult.load(tmp_path / "fa/result.npz").spec
    assert (spec.allocation, spec.fault_detection_delay_s) == ("fault-aware", 0.05)
    assert RunSpec.from_toml((tmp_path / "fa/spec.toml").read_text()) == spec
    bad = cli("simulate", "short.toml", "--allocation", "magic", "--out", "bad", cwd=tmp_path)
    assert bad.returncode == 2 and "invalid choice: 'magic'" in bad.stderr
    late = cli(
        "simulate", "short.toml", "--plant", "multibody", "--allocation", "fault-aware",
        "--fault-detection-delay-s", "-1", "--out", "bad", cwd=tmp_path,
    )  # fmt: skip
    assert late.returncode == 2 and "fault_detection_delay_s = -1.0" in late.stderr
    rerun = cli(
        "simulate", "--spec", "fa/spec.toml", "--allocation", "pinv", "--out", "bad", cwd=tmp_path
    )
    assert rerun.returncode == 2 and "drop --allocation" in rerun.stderr
    assert not (tmp_path / "bad").exists()


SWEEP = {
    "base": {"scenario": "paper-exp1", "pairs": ["nftsmc + fto"]},
    "set": {"scenario.duration_s": 1.0, "fault_detection_delay_s": 0.05},
    "axes": [{"name": "allocation", "values": ["pinv", "fault-aware"]}],
}


def test_the_allocation_is_a_sweep_axis():
    sweep = parse_sweep(SWEEP, "alloc.toml")
    specs = [
        build_point(sweep, Point(i, {"allocation": value}), ("multibody",)).specs
        for i, value in enumerate(("pinv", "fault-aware"))
    ]
    (first,), (second,) = (list(s.values()) for s in specs)
    assert (first.allocation, second.allocation) == ("pinv", "fault-aware")
    assert first.fault_detection_delay_s == second.fault_detection_delay_s == 0.05
    bad = copy.deepcopy(SWEEP)
    bad["axes"][0]["values"] = ["pinv", "magic"]
    with pytest.raises(ConfigError, match="alloc.toml: allocation = 'magic'; allowed: pinv"):
        parse_sweep(bad, "alloc.toml")


def test_a_tilted_rotor_vehicle_keeps_its_healthy_side_force_after_a_loss():
    """The hextilt's rotors push sideways (rank 6): once the loss is known, the thrusts the
    allocation counts on make the lateral force the healthy least-norm commands make for the
    same demand (docs/allocation.md), where the four-row allocation moves it by over 1 N."""
    from aero_pin.robot import load_hextilt

    hextilt = load_hextilt()
    scenario = hover(0.5, arm_moving=False, duration_s=2.5)
    spec = run_spec(scenario, "multibody", "nftsmc", "fto", hextilt, allocation="fault-aware")
    result = run(spec).result
    rho = np.array([0.5, 1, 1, 1, 1, 1])
    counted = commands(result)[result.t_s >= 1.5] * rho  # known from 1.1 s on
    rows4, lateral = hextilt.allocation[[2, 3, 4, 5]], hextilt.allocation[[0, 1]]
    healthy = lateral @ np.linalg.pinv(rows4)
    demand = counted @ rows4.T
    np.testing.assert_allclose(counted @ lateral.T, demand @ healthy.T, rtol=0, atol=1e-9)
    lo, hi = hextilt.thrust_limits_n
    four_rows = FaultAwareAllocation(hextilt.allocation, (lo, hi), lateral="free")
    moved = four_rows(demand[-1], rho).lateral_n - healthy @ demand[-1]
    assert np.linalg.norm(moved) > 1.0
