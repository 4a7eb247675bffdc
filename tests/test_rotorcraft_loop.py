"""The compiled rotorcraft loop (:mod:`aero_pin.sim.rotorcraft_driver`) against the Python loop
with the Python period (:mod:`oracles.rotorcraft_period`, the plants' period written in Python).

Both call the same kernels and the same Pinocchio functions in the same order, so they
must log the same bits, stop a diverging run at the same sample, and a batch must equal its
members. The scenarios are the shipped ones with their faults, arm terms and noise moved to
the first second, so that a short run crosses every onset.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from oracles.rotorcraft_period import python_period

from aero_pin import scenarios
from aero_pin.control import NFTSMC, SMC
from aero_pin.control.feedforward import FeedForward
from aero_pin.exceptions import ConfigError, SimulationDiverged
from aero_pin.observers import FiniteTimeObserver, LinearDOB, NoObserver, ReducedObserver
from aero_pin.plants.factory import make_plant, make_study_plant
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.period import LawBlock, ObserverBlock, PeriodRunner, sees_writes
from aero_pin.robot.loader import load_robot
from aero_pin.scenarios import list_scenarios
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.loop import LOGGED, LoopTiming, run_closed_loop
from aero_pin.sim.rotorcraft_driver import rotorcraft_parts
from aero_pin.sim.runner import make_law

EARLY = {"t_step_s = 8.0": "t_step_s = 0.25", "start_s = 8.0": "start_s = 0.25"}
"""Onsets moved from 8 s to 0.25 s (faults, arm term, noise)."""


def early(name: str, duration_s: float = 1.0):
    """Shipped scenario ``name`` with its onsets at 0.25 s, ``duration_s`` long."""
    text = (Path(scenarios.__file__).parent / f"{name}.toml").read_text()
    for old, new in EARLY.items():
        text = text.replace(old, new)
    text = re.sub(r"(?m)^duration_s = .*$", f"duration_s = {duration_s}", text, count=1)
    text = text.replace("end_s = 11.0", "end_s = 0.75")
    return parse_scenario(tomllib.loads(text), name=name)


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def run(robot, scenario, plant_name, controller, observer, engine, seeds=(0,), log_every=1):
    """(result, diverged?) of one run on ``plant_name`` (a plant or study-plant name)."""
    if plant_name == "rigid-pitch-exact":
        plant = make_study_plant(plant_name, scenario, seeds, robot)
    else:
        plant = make_plant(plant_name, scenario, seeds, robot=robot)
    if engine == "python":
        plant = python_period(plant)
    law = make_law(plant, controller, scenario.timing)
    x0, v0 = scenario.initial_state(len(seeds))
    timing = LoopTiming(scenario.duration_s, scenario.dt_s, log_every)
    try:
        result = run_closed_loop(
            plant, law, observer, x0, v0, scenario.target(len(seeds)), timing, engine=engine
        )
        return result, False
    except SimulationDiverged as stop:
        return stop.partial, True


def assert_same(a, b):
    """Every logged array, every plant signal and the status of two results are equal."""
    for name in LOGGED + ("t_s",):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert list(a.extra) == list(b.extra)
    for name in a.extra:
        assert np.array_equal(a.extra[name], b.extra[name]), name
    assert (a.status, a.complete) == (b.status, b.complete)


PARTS = {
    "nftsmc + fto": (NFTSMC, {}, FiniteTimeObserver, {}),
    "smc + dob": (SMC, {}, LinearDOB, {}),
    "nftsmc + reduced (direct)": (NFTSMC, {}, ReducedObserver, {"form": "direct"}),
    "nftsmc + none": (NFTSMC, {}, NoObserver, {}),
}
PLANTS = ("rigid-lumped", "rigid-exact", "multibody", "rigid-pitch-exact")


@pytest.mark.parametrize("plant_name", PLANTS)
@pytest.mark.parametrize("name", list_scenarios())
def test_the_compiled_rotorcraft_loop_equals_the_python_loop(robot, name, plant_name):
    scenario = early(name)
    for ctrl, ctrl_options, obs, obs_options in PARTS.values():
        outcomes = [
            run(robot, scenario, plant_name, ctrl(**ctrl_options), obs(**obs_options), engine)
            for engine in ("compiled", "python")
        ]
        assert_same(outcomes[0][0], outcomes[1][0])
        assert outcomes[0][1] == outcomes[1][1]
        assert outcomes[0][0].t_s.size > 100  # a run, not a refusal at the first sample


@pytest.mark.parametrize("plant_name", ("rigid-lumped", "rigid-exact", "multibody"))
def test_a_batch_with_noise_equals_the_python_loop_and_its_members(robot, plant_name):
    scenario = early("paper-exp1", duration_s=0.6)
    seeds = (3, 4, 5)
    batch, _ = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled", seeds)
    python, _ = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "python", seeds)
    assert_same(batch, python)
    for b, seed in enumerate(seeds):
        alone, _ = run(
            robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled", (seed,)
        )
        for name in LOGGED:
            assert np.array_equal(getattr(batch, name)[:, b], getattr(alone, name)[:, 0])
        for name in batch.extra:
            assert np.array_equal(batch.extra[name][:, b], alone.extra[name][:, 0])
    assert not np.array_equal(batch.gamma_true[:, 0], batch.gamma_true[:, 1])  # noise differs


@pytest.mark.parametrize("log_every", (3, 7))
def test_decimated_logs_equal_the_python_loop(robot, log_every):
    scenario = early("paper-exp2", duration_s=0.5)
    for plant_name in ("rigid-exact", "multibody"):
        a, _ = run(robot, scenario, plant_name, SMC(), LinearDOB(), "compiled", log_every=log_every)
        b, _ = run(robot, scenario, plant_name, SMC(), LinearDOB(), "python", log_every=log_every)
        assert_same(a, b)
        assert a.t_s.size == 500 // log_every + 1


FALL = """name = "fall"
duration_s = 2.0
[fault]
reading = "multiplicative"
[[fault.schedules]]
kind = "constant"
rho = 0.0
"""
"""Every rotor lost from t = 0: the vehicle falls and leaves the envelope."""


@pytest.mark.parametrize("plant_name", PLANTS)
def test_a_diverging_run_stops_at_the_same_sample(robot, plant_name):
    scenario = parse_scenario(tomllib.loads(FALL), name="fall")
    a, diverged_a = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled")
    b, diverged_b = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "python")
    assert diverged_a and diverged_b
    assert "fell" in a.status
    assert_same(a, b)
    assert 1000 < a.t_s.size < 2001  # stopped inside the run, after the 10 m fall


_LEAK_PROBE = """
import gc, json, sys, tomllib
from numba.core.runtime import rtsys
from aero_pin.control import NFTSMC
from aero_pin.exceptions import SimulationDiverged
from aero_pin.observers import FiniteTimeObserver
from aero_pin.plants.factory import make_plant
from aero_pin.robot.loader import load_robot
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.loop import LoopTiming, run_closed_loop
from aero_pin.sim.runner import make_law
robot, scenario = load_robot(), parse_scenario(tomllib.loads(sys.argv[1]), name="fall")
def fall(name):
    plant = make_plant(name, scenario, (0,), robot=robot)
    x0, v0 = scenario.initial_state(1)
    try:
        run_closed_loop(
            plant, make_law(plant, NFTSMC(), scenario.timing), FiniteTimeObserver(), x0, v0,
            scenario.target(1), LoopTiming(scenario.duration_s, scenario.dt_s, 1),
            engine="compiled",
        )
    except SimulationDiverged:
        return
    raise AssertionError("the run did not diverge")
def alive():
    gc.collect()
    stats = rtsys.get_allocation_stats()
    return stats.mi_alloc - stats.mi_free
leaked = {}
for name in ("rigid-lumped", "rigid-exact", "multibody"):
    fall(name)  # compiles or loads, and warms every cache
    before = alive()
    fall(name)
    leaked[name] = alive() - before
print(json.dumps(leaked))
"""


def test_a_run_stopped_early_leaves_no_compiled_memory_behind():
    # numba releases a generator's arguments when it is dropped before its end (a run that
    # diverges or is interrupted), but not the arrays it keeps alive across a pause: the
    # rotorcraft generator keeps none of its own (borrowed views), so nothing is left
    # behind, the logs included. NRT_STATS counts numba's allocations.
    done = subprocess.run(
        [sys.executable, "-c", _LEAK_PROBE, FALL],
        env={**os.environ, "NUMBA_NRT_STATS": "1"},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"rigid-lumped": 0, "rigid-exact": 0, "multibody": 0}


def test_parts_without_a_compiled_form_run_in_the_python_loop(robot):
    scenario = early("paper-exp1", duration_s=0.2)
    plant = make_plant("multibody", scenario, (0,), robot=robot)
    law = make_law(plant, NFTSMC(), scenario.timing)
    x0, v0 = scenario.initial_state(1)
    state = plant.initial_state(x0, v0)
    x1, x2 = plant.channels(state)
    law_state = law.start(x1, x2, scenario.target(1))
    obs = FiniteTimeObserver()
    obs_state = obs.init_state(x2, plant.nominal.drift(x2), plant.nominal.input_gain)
    assert rotorcraft_parts(plant, law, obs, law_state, obs_state, scenario.timing) is not None

    # each part says itself: a subclass that only inherits keeps its compiled form, one that
    # replaces a method that form implements runs through its own methods
    class Renamed(MultibodyPlant):
        pass

    class Stepped(MultibodyPlant):
        def step(self, state, k, u):
            return super().step(state, k, u)

    class Halved(FiniteTimeObserver):
        def step(self, state, x2, u_prev, f, g, timing):
            state, gamma_hat = super().step(state, x2, u_prev, f, g, timing)
            return state, 0.5 * gamma_hat

    class Pushed(FeedForward):
        def __call__(self, k, x1, x2):
            return np.ones_like(x1)

    timing = scenario.timing
    same = Renamed(robot, plant.params, dt_s=1e-3, duration_s=0.2)
    assert rotorcraft_parts(same, law, obs, law_state, obs_state, timing) is not None
    sub = Stepped(robot, plant.params, dt_s=1e-3, duration_s=0.2)
    assert rotorcraft_parts(sub, law, obs, law_state, obs_state, timing) is None
    assert rotorcraft_parts(plant, law, Halved(), law_state, obs_state, timing) is None
    # a feed-forward is called at a pause of the compiled loop: any one runs there
    pushed = make_law(plant, NFTSMC(), timing, Pushed())
    parts = rotorcraft_parts(plant, pushed, obs, law_state, obs_state, timing)
    assert parts is not None and not parts.feedforward.adds_nothing
    assert FeedForward().adds_nothing
    with pytest.raises(ConfigError, match="no compiled form"):
        run_closed_loop(
            plant,
            law,
            Halved(),
            x0,
            v0,
            scenario.target(1),
            LoopTiming(0.2, 1e-3),
            engine="compiled",
        )


@pytest.mark.parametrize("robot_name", ("borinot", "quadrotor", "octorotor", "coaxial-octorotor"))
@pytest.mark.parametrize("plant_name", ("rigid-lumped", "rigid-exact", "multibody"))
def test_another_robot_gives_the_same_bits_in_both_loops(plant_name, robot_name):
    from aero_pin.robot.source import resolve_robot

    other = resolve_robot(robot_name)
    scenario = early("paper-exp1", duration_s=0.5)
    a, diverged_a = run(other, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled")
    b, diverged_b = run(other, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "python")
    assert_same(a, b)
    assert diverged_a == diverged_b
    assert a.extra["rotor_thrust_n"].shape[2] == other.n_rotors
    assert a.extra["rotor_effectiveness"].shape[2] == other.n_rotors
    if robot_name != "borinot":
        return
    # a batch with noise on a robot whose airframe CoM is off its base-link origin (the arm
    # reaction is moved to the CoM), across a chunk edge (500 samples)
    borinot = other
    scenario = early("paper-exp1", duration_s=0.6)
    seeds = (3, 4, 5)
    a, _ = run(borinot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled", seeds)
    b, _ = run(borinot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "python", seeds)
    assert_same(a, b)
    assert np.any(borinot.airframe_com_m != 0.0)


def both_engines(
    build_plant, controller, observer, scenario, n_batch=1, log_every=1, duration_s=None
):
    """The compiled loop's and the Python loop's results, each on a fresh ``build_plant()``."""
    results = []
    for engine in ("compiled", "python"):
        plant = build_plant()
        if engine == "python":
            plant = python_period(plant)
        law = make_law(plant, controller, scenario.timing)
        x0, v0 = scenario.initial_state(n_batch)
        timing = LoopTiming(duration_s or scenario.duration_s, scenario.dt_s, log_every)
        target = scenario.target(n_batch)
        results.append(run_closed_loop(plant, law, observer, x0, v0, target, timing, engine=engine))
    return results


def test_the_servo_solved_by_lapack_gives_the_same_bits_in_both_loops(robot):
    """The multibody servo's general solve (any number of joints) inside the compiled loop."""
    scenario = early("paper-exp2", duration_s=0.4)

    def general_solve():
        plant = make_plant("multibody", scenario, (0,), robot=robot)
        plant._closed_form = False
        return plant

    assert_same(*both_engines(general_solve, NFTSMC(), FiniteTimeObserver(), scenario))


def robot_with_arm(n_joints: int):
    """The default robot with its arm cut to one joint or extended to three (a copy of the
    second link hung from the second)."""
    from aero_pin.robot import generate_sidecar, generate_urdf
    from aero_pin.robot.loader import load_robot_from_text

    urdf, sidecar = generate_urdf(), generate_sidecar()
    start = urdf.index('  <link name="arm_link_1">')
    second = urdf.index('  <link name="arm_link_2">')
    tip = urdf.index('  <link name="arm_tip"/>')
    first_link, second_link = urdf[start:second], urdf[second:tip]
    links = {1: first_link, 3: first_link + second_link}[n_joints]
    if n_joints == 3:
        links += (
            second_link.replace("arm_link_2", "arm_link_3")
            .replace("arm_joint_2", "arm_joint_3")
            .replace('<parent link="arm_link_1"/>', '<parent link="arm_link_2"/>')
        )
    names = ", ".join(f'"arm_joint_{j + 1}"' for j in range(n_joints))
    sidecar = re.sub(r"arm_joints = \[.*\]", f"arm_joints = [{names}]", sidecar)
    return load_robot_from_text(urdf[:start] + links + "</robot>\n", sidecar)


@pytest.mark.parametrize("members", (1, 2))  # a single run reads Pinocchio in place
@pytest.mark.parametrize("n_joints", (1, 3))
@pytest.mark.parametrize("plant_cls", ("RigidExactPlant", "MultibodyPlant"))
def test_arms_of_one_and_three_joints_give_the_same_bits(n_joints, plant_cls, members):
    from aero_pin.coupling.arm_motion import CycloidMotion
    from aero_pin.plants import multibody, rigid

    robot = robot_with_arm(n_joints)
    assert robot.n_arm == n_joints
    cls = getattr(rigid, plant_cls, None) or getattr(multibody, plant_cls)
    scenario = early("paper-exp1", duration_s=0.4)
    motion = CycloidMotion(
        tuple(-0.3 + 0.1 * j for j in range(n_joints)),
        tuple(0.3 - 0.05 * j for j in range(n_joints)),
        0.05,
        0.2,
    )
    seeds = tuple(range(members))

    def plant():
        return cls(
            robot,
            robot.nominal_vehicle(),
            fault=scenario.fault_model(),
            noise=scenario.noise(seeds),
            arm_motion=motion,
            dt_s=scenario.dt_s,
            duration_s=scenario.duration_s,
        )

    results = both_engines(plant, NFTSMC(), FiniteTimeObserver(), scenario, members, log_every=2)
    assert_same(*results)
    assert results[0].extra["q_arm_rad"].shape == (201, members, n_joints)


@pytest.mark.parametrize("duration_s", (0.499, 0.5, 0.501, 0.7))
def test_a_plant_built_for_a_longer_run_gives_the_same_bits(robot, duration_s):
    """The loop shorter than the plant's tables, ending inside, at and past a chunk edge."""
    scenario = early("paper-exp1", duration_s=1.0)

    def plant():
        return make_plant("rigid-lumped", scenario, (0, 1), robot=robot)

    assert_same(*both_engines(plant, SMC(), LinearDOB(), scenario, 2, 3, duration_s))


@pytest.mark.parametrize("members", (1, 2))  # a single run reads Pinocchio in place
@pytest.mark.parametrize("feedforward", ("lumped", "exact"))
@pytest.mark.parametrize("plant_name", ("rigid-lumped", "rigid-exact", "multibody"))
def test_a_feedforward_gives_the_same_bits_in_both_loops(robot, plant_name, feedforward, members):
    from aero_pin.control.feedforward import FeedForwardContext, make_feedforward
    from aero_pin.robot.loader import NominalVehicle

    scenario = early("paper-exp1", duration_s=0.6)
    seeds = tuple(range(members))
    results = []
    for engine in ("compiled", "python"):
        plant = make_plant(plant_name, scenario, seeds, robot=robot)
        if engine == "python":
            plant = python_period(plant)
        iyy = 1.0 / float(plant.nominal.input_gain[4])
        mass = 1.0 / float(plant.nominal.input_gain[0])
        context = FeedForwardContext(
            robot=robot,
            motion=scenario.arm_motion,
            arm_term=scenario.arm_term_disturbance(NominalVehicle(mass, (1.0, iyy, 1.0))),
            iyy_kg_m2=iyy,
            timing=scenario.timing,
            forces_on_airframe=plant.position_point == "airframe CoM",
        )
        ff = make_feedforward(feedforward, context)
        law = make_law(plant, NFTSMC(), scenario.timing, ff)
        x0, v0 = scenario.initial_state(members)
        timing = LoopTiming(scenario.duration_s, scenario.dt_s, 2)
        results.append(
            run_closed_loop(
                plant, law, FiniteTimeObserver(), x0, v0, scenario.target(members), timing,
                engine=engine,
            )
        )  # fmt: skip
    assert_same(*results)


def _runner(plant, n_batch):
    """The plant's period runner for ``n_batch`` members under given commands."""
    log = np.empty((1, n_batch, 36))
    return PeriodRunner(plant, n_batch, LawBlock.given(n_batch), ObserverBlock.none(n_batch), log)


def test_one_member_reads_pinocchios_output_in_place_and_a_batch_copies(robot):
    # a single run reads each result where Pinocchio wrote it, in the plant's Data objects
    # (sees_writes checks each buffer once); a batch gets rows of its own to copy into
    scenario = scenarios.load_scenario("paper-exp1")
    plant = make_plant("multibody", scenario, [0], robot=robot)
    single = _runner(plant, 1)
    assert sorted(plant.result_buffers(1)) == ["Minv", "acom", "com", "ddq", "tau", "vcom"]
    assert all(rows == [None] for rows in single.pauses.rows.values())
    model, data = plant.model, plant.data
    q, v = robot.configuration(), np.linspace(-1.0, 1.0, model.nv)
    returned = pin.aba(model, data, q, v, np.arange(1.0, model.nv + 1), pin.Convention.WORLD)
    assert np.array_equal(single.data.raw[0], returned)
    minv = pin.computeMinverse(model, data)  # the whole symmetric matrix, in place too
    assert np.array_equal(single.data.minv[0], minv) and np.array_equal(minv, minv.T)
    com = plant.point_at(q, v, returned)
    assert np.array_equal(single.data.vcom[0], com.vcom[0])
    assert np.any(single.data.vcom[0] != 0.0)

    batch = _runner(make_plant("multibody", scenario, [0, 1, 2], robot=robot), 3)
    for name, rows in batch.pauses.rows.items():
        assert all(row is not None for row in rows), name
    assert batch.data.minv.shape == (3, model.nv, model.nv)
    assert all(row.base is batch.data.minv for row in batch.pauses.rows["Minv"])

    rigid = _runner(make_plant("rigid-lumped", scenario, [0], robot=robot), 1)
    assert rigid.data.rf.shape == (1, 0) and rigid.data.com.shape == (0, 3)

    # a buffer read afresh as a new array, or one the call does not write, is copied
    fixed = np.ones(3)
    assert not sees_writes(lambda: np.ones(3), lambda: np.ones(3))
    assert not sees_writes(lambda: fixed, lambda: 2.0 * fixed)
    assert sees_writes(lambda: fixed, lambda: fixed.copy())


@pytest.mark.parametrize(
    ("plant_name", "checks"), (("rigid-lumped", 1), ("rigid-exact", 2), ("multibody", 6))
)
def test_each_buffer_that_fails_its_check_is_copied_with_the_same_bits(
    robot, plant_name, checks, monkeypatch
):
    # a single run with one of its Pinocchio buffers failing sees_writes (a binding that
    # returned a fresh copy at each read, say) copies that one result and logs the same bits
    from aero_pin.plants import period

    scenario = early("paper-exp1", duration_s=0.3)
    python, _ = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "python")
    original = period.sees_writes
    for failing in range(checks):
        seen = []

        def check(read, call, failing=failing, seen=seen):
            seen.append(None)
            return len(seen) - 1 != failing and original(read, call)

        monkeypatch.setattr(period, "sees_writes", check)
        compiled, _ = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled")
        assert len(seen) == checks
        assert_same(compiled, python)


@pytest.mark.parametrize(
    "plant_name", ("rigid-lumped", "rigid-pitch-exact", "rigid-exact", "multibody")
)
def test_the_public_step_runs_the_compiled_period(robot, plant_name):
    # the Python loop on a library plant calls its step / true_gamma / log_extra, which run
    # the compiled loop's generator one period at a time: the same bits as whole chunks
    scenario = early("paper-exp1", duration_s=0.6)
    seeds = (0, 1)
    a, _ = run(robot, scenario, plant_name, NFTSMC(), FiniteTimeObserver(), "compiled", seeds)
    plant = (
        make_study_plant(plant_name, scenario, seeds, robot)
        if plant_name == ("rigid-pitch-exact")
        else make_plant(plant_name, scenario, seeds, robot=robot)
    )
    law = make_law(plant, NFTSMC(), scenario.timing)
    x0, v0 = scenario.initial_state(2)
    timing = LoopTiming(scenario.duration_s, scenario.dt_s)
    b = run_closed_loop(
        plant, law, FiniteTimeObserver(), x0, v0, scenario.target(2), timing, engine="python"
    )
    assert_same(a, b)
    state = plant.initial_state(x0, v0)
    with pytest.raises(ConfigError, match=r"step k = 600: .* steps 0 \.\. 599"):
        plant.step(state, 600, np.zeros((2, robot.n_rotors)))
    outcome = plant.period(state, 600, np.zeros((2, robot.n_rotors)))
    assert outcome.next_state is None and outcome.true_gamma.shape == (2, 6)
