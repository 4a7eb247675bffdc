"""The gain-sizing rule (docs/design.md 4.12): Table 2 and Table 1 on the paper's vehicle
bit for bit, the stated scaling on another, and what it changes on example-robot-data's
hextilt_flying_arm_5."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aero_pin.control import NFTSMC, SMC, NFTSMCGains, SMCGains
from aero_pin.control.sizing import (
    GainSizing,
    arm_at_rest,
    paper_arm_inertia_share,
    paper_arm_rate_sq,
    sized_gains,
)
from aero_pin.exceptions import InvalidGain, SimulationDiverged
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.plants.factory import robot_for_params
from aero_pin.robot import AerialRobot, load_hextilt, load_robot
from aero_pin.scenarios import load_scenario
from aero_pin.sim.runner import run
from aero_pin.sim.spec import run_spec


def test_the_paper_vehicle_keeps_table_2_and_table_1_exactly():
    robot = load_robot()
    sizing = GainSizing.of(robot)
    assert sizing.time_scale == 1.0
    assert sizing.nftsmc() == NFTSMCGains.paper_table2() and sized_gains(robot) == sizing.nftsmc()
    assert sizing.smc() == SMCGains.default()
    assert sizing.nominal == robot.nominal_vehicle()  # (0.29, 0.29, 0.15), every bit
    assert sizing.nominal.inertia_kg_m2 == (0.29, 0.29, 0.15)
    # the robot's numbers are the closed form's (the rule's reference is that closed form)
    assert sizing.arm_rate_sq == pytest.approx(9.8 * (0.16 * 0.3 + 0.16 * 0.5) / 0.29, 1e-14)
    moment, arm = arm_at_rest(robot)
    np.testing.assert_allclose(arm / 0.29, paper_arm_inertia_share()[:2].tolist() + [0], 0, 1e-14)


def test_a_heavier_arm_scales_as_stated():
    params = VehicleParams(arm=ArmParams(elbow_mass_kg=0.64, tip_mass_kg=1.28))
    sizing = GainSizing.of(robot_for_params(params))
    ratio = paper_arm_rate_sq(params) / paper_arm_rate_sq()  # closed forms
    assert ratio == pytest.approx((0.64 * 0.3 + 1.28 * 0.5) / 0.128, 1e-14)
    assert sizing.time_scale == pytest.approx(math.sqrt(ratio), 1e-13)
    lam, paper = sizing.time_scale, NFTSMCGains.paper_table2()
    gains = sizing.nftsmc()
    np.testing.assert_array_equal(gains.k[:3], paper.k[:3])  # positions: Table 2
    np.testing.assert_array_equal(gains.k2[:3], paper.k2[:3])
    np.testing.assert_allclose(gains.k[3:], lam**2 * paper.k[3:], rtol=1e-15)
    np.testing.assert_allclose(gains.k2[3:], paper.k2[3:] / lam ** paper.a2[3:], rtol=1e-15)
    for name in ("a1", "a2", "k1", "alpha", "eta", "zeta"):
        np.testing.assert_array_equal(getattr(gains, name), getattr(paper, name))
    # the nominal inertia takes the arm's excess over the paper's share, closed form
    arm_iyy = 0.64 * 0.3**2 + 1.28 * 0.5**2
    excess = arm_iyy - paper_arm_inertia_share()[1] * 0.29
    ixx, iyy, izz = sizing.nominal.inertia_kg_m2
    assert (ixx, iyy) == (pytest.approx(0.29 + excess, 1e-13), pytest.approx(0.29 + excess, 1e-13))
    assert izz == 0.15  # point masses on the z axis add no yaw inertia


@pytest.mark.parametrize(
    ("law", "gains"),
    [(NFTSMC, NFTSMCGains.paper_table2()), (SMC, SMCGains.default())],
    ids=["nftsmc", "smc"],
)
def test_time_scaled_laws_command_lambda_squared_at_lambda_times_the_rate(law, gains):
    """e(t) -> e(lambda t): at the same error and lambda times its rate, the scaled law
    commands lambda^2 times the acceleration (perfect model: f = 0, g = 1, gamma_hat = 0)."""
    rng = np.random.default_rng(3)
    lam = 7.3
    e, e_dot = rng.normal(size=(4, 6)) * 0.3, rng.normal(size=(4, 6))
    zero, one = np.zeros((4, 6)), np.ones(6)
    slow, fast = law(gains), law(gains.time_scaled(lam))
    u_slow, s_slow = slow.compute(slow.init_state(e, e_dot), e, e_dot, zero, zero, one, zero)
    state = fast.init_state(e, lam * e_dot)
    u_fast, s_fast = fast.compute(state, e, lam * e_dot, zero, zero, one, zero)
    np.testing.assert_allclose(u_fast, lam**2 * u_slow, rtol=1e-12, atol=1e-12)
    s_ratio = 1.0 if law is NFTSMC else lam  # the NFTSMC surface keeps its value
    np.testing.assert_allclose(s_fast, s_ratio * s_slow, rtol=1e-12, atol=1e-14)


def test_time_scale_is_checked():
    with pytest.raises(InvalidGain, match=r"time scale\[theta\] = -1.0 breaks time scale > 0"):
        NFTSMCGains.paper_table2().time_scaled([1, 1, 1, 1, -1, 1])
    assert NFTSMCGains.paper_table2().time_scaled(1.0) == NFTSMCGains.paper_table2()


class _SizedRobot(AerialRobot):
    """A robot whose channel model is the rule's (how a plant would take it)."""

    def nominal_vehicle(self):
        return GainSizing.of(self).nominal


def test_the_hextilt_flies_paper_exp1_with_sized_gains_and_not_without():
    hextilt = load_hextilt()
    sizing = GainSizing.of(hextilt)
    assert sizing.time_scale == pytest.approx(9.479, abs=1e-3)
    assert sizing.nominal.inertia_kg_m2[1] == pytest.approx(0.01939, abs=1e-5)
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=3.0)
    # the paper's gains, given as built (a built controller is not resized), with the sized
    # nominal model the plants now take: still diverges (each half alone is not enough)
    with pytest.raises(SimulationDiverged, match="tilted"):
        run(run_spec(scenario, "rigid-exact", NFTSMC(), robot=hextilt), robot=hextilt)
    sized = _SizedRobot(**{f.name: getattr(hextilt, f.name) for f in dataclasses.fields(hextilt)})
    spec = run_spec(scenario, "rigid-exact", NFTSMC(sizing.nftsmc()), robot=sized)
    x = np.asarray(run(spec, robot=sized).result.x)[:, 0]
    tilt = np.degrees(np.arccos(np.cos(x[:, 3]) * np.cos(x[:, 4])))
    assert tilt.max() < 15.0 and tilt[-500:].max() < 2.0
    np.testing.assert_allclose(x[-1, :2], (0.4, 0.4), atol=0.01)


def test_a_run_spec_sizes_a_named_controller_for_its_robot_and_the_hextilt_flies():
    # the rule is the default: a controller named in a run spec on a rotorcraft plant gets
    # gains sized for the spec's robot (Table 2 on the paper's vehicle, and on the paper
    # plant whatever the robot), and the plants' nominal model the sized inertia
    from aero_pin.control import NFTSMC
    from aero_pin.robot.loader import load_robot
    from aero_pin.robot.source import resolve_robot
    from aero_pin.scenarios import load_scenario
    from aero_pin.sim import run, run_spec

    scenario = load_scenario("paper-exp1")
    hextilt = resolve_robot("hextilt")
    sized = GainSizing.of(hextilt)
    spec = run_spec(scenario, "multibody", "nftsmc", "fto", robot=hextilt)
    assert spec.make_controller().gains == sized.nftsmc()
    assert sized.time_scale > 9.0
    paper = NFTSMC().gains
    on_paper = run_spec(scenario, "paper", "nftsmc", "fto", robot=hextilt)
    assert on_paper.make_controller().gains == paper
    assert run_spec(scenario, "multibody", robot=load_robot()).make_controller().gains == paper
    result = run(spec).result
    assert result.complete
    x = result.x[:, 0]
    np.testing.assert_allclose(x[-1, :3], [0.4, 0.4, 0.0], atol=0.005)  # [m]
    assert np.abs(x[result.t_s > 5.0, 2]).max() < 0.01  # z holds (U_z: the thrusts' z force)
    assert np.abs(x[:, 3:5]).max() < np.radians(25.0)
