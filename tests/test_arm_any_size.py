"""Any arm, any size (issue 20 item 3): the arm motion for any joint count, and the coupling
wrench of arms with 1, 3 and 5 joints against a second algorithm.

The second algorithm for the reaction wrench is Newton-Euler on the arm as a whole: the
wrench the arm exerts on the airframe is the sum over the arm's links of their gravity minus
the rate of change of their spatial momentum, each link's rate taken from its own spatial
velocity and acceleration (``forwardKinematics``, not ``rnea``) as ``I a + v x* (I v)``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from aero_pin.coupling import CycloidMotion, reaction_wrench
from aero_pin.coupling.study import run_coupling_study
from aero_pin.exceptions import ConfigError, ScenarioError
from aero_pin.robot import load_hextilt, load_robot, write_robot_files
from aero_pin.scenarios import load_scenario, parse_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim.runner import run
from aero_pin.sim.spec import RunSpec, run_spec
from aero_pin.studies import fit_arm_motion

PAPER_Q0 = (math.radians(-20.0), math.radians(-30.0))
PAPER_QF = (math.radians(20.0), math.radians(10.0))


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """The generated hexarotor with a 1-, 3- and 5-joint arm, by joint count."""
    robots = {}
    for n in (1, 3, 5):
        urdf, rotors = write_robot_files(tmp_path_factory.mktemp(f"arm{n}"), arm_joints=n)
        robots[n] = load_robot(urdf, rotors)
    return robots


@pytest.fixture(scope="module")
def hextilt():
    return load_hextilt()


def newton_euler_reaction(robot, q, v, a) -> np.ndarray:
    """The arm's wrench on the airframe, [N, N m] in the body frame about the airframe CoM,
    as the sum over arm links of (gravity - d/dt spatial momentum)."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, a)
    g_world = model.gravity.linear
    total_world = np.zeros(6)  # [force, moment about the world origin]
    for j in range(2, model.njoints):  # every joint after the free flyer moves an arm link
        inertia, placement = model.inertias[j], data.oMi[j]
        vel, acc = data.v[j], data.a[j]  # spatial, in the link's frame
        momentum_rate = inertia * acc + vel.cross(inertia * vel)
        gravity = inertia * pin.Motion(placement.rotation.T @ -g_world, np.zeros(3))
        total_world += placement.act(-gravity - momentum_rate).vector
    base = data.oMi[1] * pin.SE3(np.eye(3), robot.airframe_com_m)
    return base.actInv(pin.Force(total_world)).vector


def _random_states(robot, count, seed):
    rng = np.random.default_rng(seed)
    model = robot.model
    for _ in range(count):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        q[robot.arm_q_idx] = rng.uniform(-1.5, 1.5, robot.n_arm)
        yield q, rng.normal(size=model.nv) * 2.0, rng.normal(size=model.nv) * 5.0


@pytest.mark.parametrize("which", ["hextilt", "generated"])
def test_five_joint_reaction_wrench_matches_newton_euler(which, hextilt, generated):
    robot = hextilt if which == "hextilt" else generated[5]
    assert robot.n_arm == 5
    worst = 0.0
    for q, v, a in _random_states(robot, 20, seed=5):
        exact = reaction_wrench(robot, q, v, a)
        second = newton_euler_reaction(robot, q, v, a)
        assert np.max(np.abs(exact)) > 0.1  # the comparison has content
        worst = max(worst, float(np.max(np.abs(exact - second))))
    assert worst < 1e-12


def test_the_hand_newton_euler_sees_what_rnea_sees_on_the_default_arm():
    """The second algorithm is itself right: at rest it gives the closed-form static reaction
    of the default robot's two point masses."""
    robot = load_robot()
    q = robot.configuration(q_arm_rad=PAPER_Q0)
    wrench = newton_euler_reaction(robot, q, np.zeros(robot.model.nv), np.zeros(robot.model.nv))
    g, m = 9.8, 0.16
    x_elbow = -0.2 * math.sin(PAPER_Q0[0])
    x_tip = x_elbow - 0.2 * math.sin(PAPER_Q0[0] + PAPER_Q0[1])
    np.testing.assert_allclose(wrench[2], -2 * m * g, atol=1e-12)
    np.testing.assert_allclose(wrench[4], m * g * (x_elbow + x_tip), atol=1e-12)
    np.testing.assert_allclose(wrench[[0, 1, 3, 5]], 0.0, atol=1e-12)


# -- the motion for any joint count -----------------------------------------------------------


def test_first_joints_rule_maps_drops_and_rests():
    paper = CycloidMotion()
    assert paper.for_joints(2) is paper
    one, three = paper.for_joints(1), paper.for_joints(3)
    assert (one.q0_rad, one.qf_rad) == (PAPER_Q0[:1], PAPER_QF[:1])
    assert (three.q0_rad, three.qf_rad) == (PAPER_Q0 + (0.0,), PAPER_QF + (0.0,))
    assert (three.start_s, three.duration_s) == (paper.start_s, paper.duration_s)
    q, v, a = three(np.array([9.5]))
    assert q[0, 2] == v[0, 2] == a[0, 2] == 0.0  # the third joint rests
    np.testing.assert_array_equal(q[0, :2], paper(np.array([9.5]))[0][0])
    with pytest.raises(ConfigError, match="n_joints = -1"):
        paper.for_joints(-1)


def test_exact_fit_refuses_another_count_naming_both():
    scenario = dataclasses.replace(load_scenario("paper-exp1"), arm_motion_fit="exact")
    assert scenario.for_arm(2) is scenario
    with pytest.raises(ConfigError, match=r"scripts 2 arm joints .* robot 'r' has 5"):
        scenario.for_arm(5, "robot 'r'")
    with pytest.raises(ConfigError, match="arm_motion_fit = 'loose' is not known"):
        dataclasses.replace(scenario, arm_motion_fit="loose")


def test_scenario_files_read_and_write_the_fit():
    doc = scenario_document(load_scenario("paper-exp1"))
    assert doc["arm_motion"]["fit"] == "first-joints"
    doc["arm_motion"] |= {"fit": "exact", "q0_deg": [5.0], "qf_deg": [15.0]}
    del doc["arm_motion"]["q0_rad"], doc["arm_motion"]["qf_rad"]
    exact = parse_scenario(doc, "user.toml")
    assert exact.arm_motion_fit == "exact" and exact.arm_motion.q0_rad == (math.radians(5),)
    assert parse_scenario(scenario_document(exact)) == exact
    doc["arm_motion"]["fit"] = "all"
    with pytest.raises(ScenarioError, match=r"user.toml: \[arm_motion\] fit = 'all' is not known"):
        parse_scenario(doc, "user.toml")


def test_the_run_spec_records_the_motion_resolved_to_its_robot(generated):
    robot = generated[3]
    spec = run_spec(load_scenario("paper-exp1"), "rigid-exact", robot=robot)
    assert spec.scenario.arm_motion.q0_rad == PAPER_Q0 + (0.0,)
    assert spec.scenario.arm_motion.qf_rad == PAPER_QF + (0.0,)
    again = RunSpec.from_toml(spec.to_toml())
    assert again.scenario == spec.scenario  # the stored spec reruns the resolved motion
    exact = dataclasses.replace(load_scenario("paper-exp1"), arm_motion_fit="exact")
    with pytest.raises(ConfigError, match="has 3"):
        run_spec(exact, "rigid-exact", robot=robot)
    with pytest.raises(ConfigError, match="the coupling study cannot use robot"):
        fit_arm_motion(robot, exact, "the coupling study")


@pytest.mark.parametrize("n", [1, 3])
def test_one_and_three_joint_arms_run_the_coupling_study(n, generated):
    robot = generated[n]
    scenario = fit_arm_motion(robot, load_scenario("paper-exp1"), "the coupling study")
    study = run_coupling_study(robot, scenario.arm_motion, dt_s=0.01)
    # the fixed, level airframe at t = 0: the arm at rest at q0, point masses m1 / n every
    # (L1 + L2) / n along the planar chain, below a shoulder 0.1 m under the CoM
    angles = np.cumsum(scenario.arm_motion.q0_rad)
    x = np.cumsum(-(0.4 / n) * np.sin(angles))
    g, m = 9.8, 0.32 / n
    np.testing.assert_allclose(study.fixed.exact[0, 2], -0.32 * g, atol=1e-12)
    np.testing.assert_allclose(study.fixed.exact[0, 4], m * g * x.sum(), atol=1e-12)
    assert study.q_arm_rad.shape[1] == n
    # the motion ends at qf: the final static moment uses the resolved final angles
    x_end = np.cumsum(-(0.4 / n) * np.sin(np.cumsum(scenario.arm_motion.qf_rad)))
    np.testing.assert_allclose(study.fixed.exact[-1, 4], m * g * x_end.sum(), atol=1e-12)


@pytest.mark.parametrize("plant", ["rigid-exact", "multibody"])
@pytest.mark.parametrize("n", [1, 3])
def test_one_and_three_joint_arms_fly_a_short_simulation(n, plant, generated):
    robot = generated[n]
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.5)
    result = run(run_spec(scenario, plant, robot=robot), robot=robot).result
    q_arm = np.asarray(result.extra["q_arm_rad"])[:, 0]
    expected = np.array(PAPER_Q0[:n] + (0.0,) * max(n - 2, 0))
    assert q_arm.shape[1] == n
    np.testing.assert_allclose(q_arm, np.broadcast_to(expected, q_arm.shape), atol=1e-6)
    x = np.asarray(result.x)[:, 0]
    assert result.complete and np.all(np.isfinite(x))
    error = np.linalg.norm(x[:, :3] - np.asarray(scenario.xd[:3]), axis=1)
    assert error[-1] < 0.9 * error[0]  # it heads for the set-point
    assert np.max(np.abs(x[:, 3:5])) < 0.3  # upright throughout
