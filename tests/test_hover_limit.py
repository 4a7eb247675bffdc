"""The vehicle's physical rotor-loss limit against closed forms derived by hand, a second
algorithm (the validation check's own LP) and a bisection on the interior-point LP."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aero_pin.exceptions import ConfigError, DimensionError, InputTypeError
from aero_pin.params import VehicleParams
from aero_pin.robot.hover_limit import (
    hover_limit,
    hover_point,
    hover_problem,
    largest_loss,
    least_norm_commands,
    least_norm_loss,
    loss_effectiveness,
    robot_hover_problem,
    robot_wrench,
)
from aero_pin.robot.loader import load_robot_from_text
from aero_pin.robot.sidecar import format_sidecar
from aero_pin.robot.urdf_generator import default_sidecar, generate_urdf
from aero_pin.sweep.bisection import bisect_threshold
from aero_pin.testing.rotors import check_single_rotor_loss

T_MAX_N = 15.0


def build(params: VehicleParams):
    return load_robot_from_text(generate_urdf(params), format_sidecar(default_sidecar(params)))


@pytest.fixture(scope="module")
def robots():
    return {
        "quadrotor": build(VehicleParams(rotor_count=4)),
        "pnpnpn": build(VehicleParams()),
        "ppnnpn": build(VehicleParams(spins=(1, 1, -1, -1, 1, -1))),
        "octorotor": build(VehicleParams(rotor_count=8)),
    }


def weight_n(robot) -> float:
    return robot.total_mass_kg * robot.gravity_m_s2


def test_quadrotor_closed_form(robots):
    """Four rotors, four equations: hover is unique, T_k = W / 4, so a loss l of rotor k keeps
    it inside (0, (1 - l) T_max) exactly while l < 1 - W / (4 T_max); no total loss."""
    robot = robots["quadrotor"]
    expected = 1.0 - weight_n(robot) / (4 * T_MAX_N)
    assert expected == pytest.approx(0.3189, abs=1e-4)
    limit = hover_limit(robot)
    for entry in limit.single:
        assert entry.largest_loss == pytest.approx(expected, abs=1e-9)
        assert entry.survives_total_loss is False
        # the least-norm commands are the unique ones, W / (4 rho): the same bound
        assert entry.least_norm_loss == pytest.approx(expected, abs=1e-8)
    problem = robot_hover_problem(robot)
    point = hover_point(problem)
    np.testing.assert_allclose(point.thrusts_n, weight_n(robot) / 4, rtol=1e-9)
    assert point.margin == pytest.approx(1.0 - weight_n(robot) / 4 / T_MAX_N, abs=1e-9)  # top


def test_alternating_hexarotor_closed_form(robots):
    """PNPNPN on a regular hexagon: the hover equations (sum, the two first harmonics and the
    alternating sum) leave only the second harmonics cos 2theta_i, sin 2theta_i free, which
    are equal on opposite rotors, so T_1 = T_4 in every hover. With rotor 1 at effectiveness
    rho (box (0, rho T_max)) and rotor 4 healthy, the best t = T_1 = T_4 balances
    (rho T_max - t) / (rho T_max) = t / T_max: margin rho / (1 + rho), positive for every
    rho > 0 and zero at total loss (rotor 4 pinned at 0)."""
    robot = robots["pnpnpn"]
    problem = robot_hover_problem(robot)
    for rho in (0.01, 0.05, 0.1, 0.2, 0.3):
        point = hover_point(problem, loss_effectiveness(6, (0,), 1.0 - rho))
        assert point.margin == pytest.approx(rho / (1.0 + rho), abs=1e-9)
        assert point.full_control
    for _ in range(3):  # T_1 = T_4 in any hover, whatever the LP picks
        thrusts = hover_point(problem, loss_effectiveness(6, (0,), 0.5)).thrusts_n
        assert thrusts[0] == pytest.approx(thrusts[3], abs=1e-9)
    # the measurement: an interior point at 95 % loss, none at total loss
    assert hover_point(problem, loss_effectiveness(6, (0,), 0.95)).margin == pytest.approx(
        0.05 / 1.05, abs=1e-9
    )
    dead = hover_point(problem, loss_effectiveness(6, (0,), 1.0))
    assert not dead.full_control and abs(dead.margin) <= 1e-9
    for entry in hover_limit(robot, pairs=False).single:
        assert entry.largest_loss == pytest.approx(1.0, abs=1e-9)
        assert entry.survives_total_loss is False


@pytest.mark.parametrize(
    ("name", "survivors"), [("ppnnpn", (0, 1, 2, 3)), ("octorotor", tuple(range(8)))]
)
def test_layouts_that_survive_a_dead_rotor(robots, name, survivors):
    """PPNNPN keeps an interior hover with rotor 1, 2, 3 or 4 dead (not 5 or 6: rotors 1 and 4
    would need more than 15 N); the octorotor with any one dead. The validation check (its own
    LP on the remaining columns) says the same rotors."""
    robot = robots[name]
    limit = hover_limit(robot, pairs=False)
    got = tuple(k for k, s in enumerate(limit.single) if s.survives_total_loss)
    assert got == survivors
    check = check_single_rotor_loss(robot)
    fatal = {robot.sidecar.rotors[k].frame for k in range(robot.n_rotors) if k not in survivors}
    assert set(check.details["fatal"]) == fatal
    for k in survivors:
        assert limit.single[k].largest_loss == 1.0


def test_largest_loss_is_where_a_bisection_on_the_interior_lp_ends(robots):
    """(b)'s direct LP against 40 bisection steps on (a): the same threshold to 1e-7."""
    for name, rotors in (
        ("quadrotor", (0,)),
        ("ppnnpn", (4,)),
        ("pnpnpn", (0, 3)),
        ("ppnnpn", (1, 4)),
    ):
        robot = robots[name]
        problem = robot_hover_problem(robot)
        direct = largest_loss(problem, rotors)

        def survives(losses, rotors=rotors, problem=problem, n=robot.n_rotors):
            return [
                hover_point(problem, loss_effectiveness(n, rotors, x)).full_control for x in losses
            ]

        bracket = bisect_threshold(survives, 0.0, 1.0, steps=40)
        assert bracket["survived"] <= direct + 1e-7
        if bracket["failed"] is not None:
            assert direct <= bracket["failed"] + 1e-7
            assert bracket["failed"] - bracket["survived"] < 1e-9


def test_least_norm_bound_is_below_the_interior_bound_and_exact_when_met(robots):
    """(c) <= (b) wherever (b) is reached before total loss (a least-norm point that holds
    inside the box is also an LP point), and the commands meet the wrench when they hold."""
    robot = robots["ppnnpn"]
    problem = robot_hover_problem(robot)
    for k in (4, 5):
        ln, lp = least_norm_loss(problem, (k,)), largest_loss(problem, (k,))
        assert ln is not None and lp is not None and ln <= lp + 1e-9
        rho = loss_effectiveness(6, (k,), ln)
        c = least_norm_commands(problem, rho)
        np.testing.assert_allclose(robot.allocation @ (rho * c), robot_wrench(robot), atol=1e-9)
        assert c.max() == pytest.approx(T_MAX_N, abs=1e-6)  # it ends on the limit


def test_tilted_rotors_side_force_held_at_zero():
    """Two tilted rotor pairs on a hand-made allocation: with the lateral force held at zero
    (all six rows) only the thrust along z counts; with it free the side force is ignored.
    Rotor k: thrust axis (sin a_k, 0, cos a_k), at x = +-1, no torques but fz, tx."""
    tilt = math.radians(30.0)
    axes = np.array([[math.sin(tilt), 0, math.cos(tilt)], [-math.sin(tilt), 0, math.cos(tilt)]])
    allocation = np.zeros((6, 4))
    allocation[:3, :2] = axes.T
    allocation[:3, 2:] = axes.T
    allocation[3] = [1.0, 1.0, -1.0, -1.0]  # tx
    allocation[4] = [0.5, -0.5, 0.5, -0.5]  # ty
    allocation[5] = [1.0, -1.0, -1.0, 1.0]  # tz
    w = np.array([0, 0, 2 * math.cos(tilt) * 4.0, 0, 0, 0])  # all four at 2 N
    zero = hover_problem(allocation, np.zeros(4), np.full(4, 4.0), w, 1.0, "zero")
    free = hover_problem(allocation, np.zeros(4), np.full(4, 4.0), w, 1.0, "free")
    np.testing.assert_allclose(hover_point(zero).thrusts_n, 2.0, atol=1e-9)
    assert hover_point(zero).margin == pytest.approx(0.5, abs=1e-9)
    assert hover_point(free).margin == pytest.approx(0.5, abs=1e-9)
    # a side force no level hover can cancel: zero mode refuses it, free mode ignores it
    w_side = w + np.array([1.0, 0, 0, 0, 0, 0])
    side = hover_problem(allocation, np.zeros(4), np.full(4, 4.0), w_side, 1.0, "zero")
    assert hover_point(side).margin < 0.5


def test_to_json_round_trips(robots):
    limit = hover_limit(robots["quadrotor"])
    data = json.loads(json.dumps(limit.to_json()))
    assert data["worst_single"]["largest_loss"] == pytest.approx(0.3189, abs=1e-9)
    assert len(data["pairs"]) == 6 and data["single"][0]["rotors"] == ["rotor_1"]


def test_bad_input_gets_one_line_errors(robots):
    robot = robots["quadrotor"]
    problem = robot_hover_problem(robot)
    with pytest.raises(ConfigError, match=r"loss = 1.5; need a fraction in \[0, 1\]"):
        loss_effectiveness(4, (0,), 1.5)
    with pytest.raises(ConfigError, match=r"rotors = \(\); need at least one"):
        largest_loss(problem, ())
    with pytest.raises(ConfigError, match=r"need distinct indices in 0..3"):
        largest_loss(problem, (4,))
    with pytest.raises(ConfigError, match=r"effectiveness = .*must be in \[0, 1\]"):
        hover_point(problem, [1.0, 1.0, 1.0, -0.1])
    with pytest.raises(DimensionError, match=r"effectiveness"):
        hover_point(problem, [1.0, 1.0])
    with pytest.raises(DimensionError, match=r"need \(6, n\) with n >= 1"):
        hover_problem(np.zeros((6, 0)), [], [], np.zeros(6))
    with pytest.raises(ConfigError, match=r"lateral = 'up'; known: zero, free"):
        hover_problem(robot.allocation, np.zeros(4), np.ones(4), np.zeros(6), 1.0, "up")
    with pytest.raises(InputTypeError, match=r"need an AerialRobot"):
        hover_limit("quadrotor")  # type: ignore[arg-type]
