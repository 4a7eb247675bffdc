"""The arm's dynamics and its reaction wrench, against independent derivations."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from aero_pin.coupling import CycloidMotion, arm_terms, lumped_d_tau, reaction_wrench
from aero_pin.coupling.study import (
    free_floating_accel,
    summarize,
    without_gravity,
)
from aero_pin.dynamics import lie_rk4_step
from aero_pin.testing import (
    assert_aba_vs_crba,
    assert_airframe_newton_euler,
    assert_centroidal_balance,
    assert_mdot_2c_skew,
    assert_momentum_conservation,
)
from tests.conftest import COUPLING_STUDY, random_state, rotation_of

M1 = M2 = 0.16  # elbow and tip point masses [kg]
L1 = L2 = 0.20  # link lengths [m]
MOUNT = 0.10  # shoulder below the airframe CoM [m]
G = 9.8


def planar_two_mass_arm(q, qd):
    """Closed form of a planar arm with point masses at the elbow and tip (angles from hanging
    down, positive towards -x). Derived from V = -g (m1 z1 + m2 z2) and T = 1/2 sum m |p_dot|^2."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M = np.array(
        [
            [M1 * L1**2 + M2 * (L1**2 + L2**2 + 2 * L1 * L2 * c2), M2 * (L2**2 + L1 * L2 * c2)],
            [M2 * (L2**2 + L1 * L2 * c2), M2 * L2**2],
        ]
    )
    h = -M2 * L1 * L2 * s2
    C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
    s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
    Gv = np.array([(M1 + M2) * G * L1 * s1 + M2 * G * L2 * s12, M2 * G * L2 * s12])
    return M, C, Gv


def test_arm_terms_match_the_planar_closed_form(robot, rng):
    for _ in range(50):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.normal(size=2) * 3
        terms = arm_terms(robot, q, qd)
        M, C, Gv = planar_two_mass_arm(q, qd)
        np.testing.assert_allclose(terms.M, M, atol=1e-12, rtol=0)
        np.testing.assert_allclose(terms.C, C, atol=1e-12, rtol=0)
        np.testing.assert_allclose(terms.G, Gv, atol=1e-12, rtol=0)


def point_mass_reaction(robot, q, v, a):
    """Newton-Euler for the two point masses in the body frame (independent of Pinocchio's
    dynamics): the airframe pushes each mass with m (a_i - g); the arm pushes back."""
    R = rotation_of(q)
    g_body = R.T @ np.array([0, 0, -G])
    lin, omega, alpha = v[:3], v[3:6], a[3:6]
    a_origin = a[:3] + np.cross(omega, lin)  # classical from Pinocchio's spatial acceleration
    q1, q2 = q[robot.arm_q_idx]
    w1, w2 = v[robot.arm_v_idx]
    b1, b2 = a[robot.arm_v_idx]

    def planar(angle, rate, acc, length):
        """Position, velocity, acceleration of a point at ``length`` along a link at ``angle``."""
        s, c = math.sin(angle), math.cos(angle)
        p = length * np.array([-s, 0, -c])
        pd = length * rate * np.array([-c, 0, s])
        pdd = length * (acc * np.array([-c, 0, s]) + rate**2 * np.array([s, 0, c]))
        return p, pd, pdd

    shoulder = np.array([0, 0, -MOUNT])
    e, ed, edd = planar(q1, w1, b1, L1)
    t, td, tdd = planar(q1 + q2, w1 + w2, b1 + b2, L2)
    force, moment = np.zeros(3), np.zeros(3)
    for m, r, rd, rdd in ((M1, shoulder + e, ed, edd), (M2, shoulder + e + t, ed + td, edd + tdd)):
        acc = a_origin + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
        acc += 2 * np.cross(omega, rd) + rdd
        push = m * (acc - g_body)
        force -= push
        moment -= np.cross(r, push)
    return np.concatenate([force, moment])


def test_reaction_wrench_matches_point_mass_newton_euler(robot, rng):
    data = robot.model.createData()
    for _ in range(50):
        q, v, a = random_state(robot, rng)
        np.testing.assert_allclose(
            reaction_wrench(robot, q, v, a, data), point_mass_reaction(robot, q, v, a), atol=1e-12
        )


SEED = 20261213


def test_reaction_wrench_closes_the_airframe_and_centroidal_balances(robot):
    """With thrust and gravity, ABA's motion satisfies (1) the airframe's own Newton-Euler
    equation with the reaction wrench as the arm's push, and (2) the whole system's centroidal
    momentum balance, from which the reaction follows as gravity_arm - d/dt h_arm."""
    airframe = assert_airframe_newton_euler(robot, seed=SEED)
    assert airframe.residual < 1e-12
    centroidal = assert_centroidal_balance(robot, seed=SEED)
    assert centroidal.details["system_residual"] < 1e-10
    assert centroidal.details["reaction_residual"] < 1e-10


def test_free_floating_momentum_is_conserved_while_the_arm_moves(robot):
    """g = 0, no thrust, the arm driven along a cycloid: momentum stays at zero."""
    result = assert_momentum_conservation(robot)
    assert result.residual < 1e-10
    # and the airframe did move (the test is not vacuous)
    assert result.details["airframe_rotation_rad"] > 1e-3


def test_aba_agrees_with_crba_and_nonlinear_effects(robot):
    assert assert_aba_vs_crba(robot, seed=SEED).residual < 1e-10


def test_mdot_minus_2c_is_skew_symmetric(robot):
    """M_dot by central finite differences on the manifold along v; C from Pinocchio."""
    result = assert_mdot_2c_skew(robot, seed=SEED)
    assert result.residual < 1e-7
    assert result.details["max_abs_N"] > 1e-3  # N itself is not zero: the check has content


def test_lie_rk4_is_fourth_order(robot):
    """Error against a fine reference falls ~16x when the step halves (tumbling free body)."""
    free = without_gravity(robot)
    motion = CycloidMotion(start_s=0.0, duration_s=0.5)
    accel = free_floating_accel(free, lambda t: motion(t)[2])
    q0 = free.configuration(q_arm_rad=motion.q0_rad)
    v0 = np.zeros(free.model.nv)
    v0[:6] = [0.3, -0.2, 0.1, 2.0, -1.5, 3.0]

    def run(dt, t_end=0.4):
        q, v = q0, v0
        for k in range(int(round(t_end / dt))):
            q, v = lie_rk4_step(free.model, k * dt, q, v, dt, accel)
        return q, v

    q_ref, v_ref = run(0.4 / 800)
    errors = []
    for n in (25, 50, 100):
        q, v = run(0.4 / n)
        errors.append(
            np.linalg.norm(pin.difference(free.model, q_ref, q)) + np.linalg.norm(v - v_ref)
        )
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12 < r < 20 for r in ratios), ratios


@pytest.mark.xdist_group(COUPLING_STUDY)
def test_coupling_study_static_pitch_moment_matches_hand_statics(default_coupling_study):
    """Before and after the motion the pitch moment is the arm's weight times its lever arm."""
    summary = summarize(default_coupling_study)

    def static_moment(q1, q2):
        x_elbow = -L1 * math.sin(q1)
        x_tip = x_elbow - L2 * math.sin(q1 + q2)
        return G * (M1 * x_elbow + M2 * x_tip)  # t_y = z f_x - x f_z with f_z = -m g

    split = summary["fixed_airframe"]["pitch_moment_split"]["total"]
    assert split["start_n_m"] == pytest.approx(static_moment(*np.radians([-20, -30])), abs=1e-12)
    assert split["end_n_m"] == pytest.approx(static_moment(*np.radians([20, 10])), abs=1e-12)
    head = summary["headline"]
    assert head["lumped_peak_torque_reading_n_m"] == pytest.approx(0.18, abs=1e-12)
    assert head["lumped_peak_paper_reading_n_m"] == pytest.approx(0.18 * 0.29, abs=1e-12)
    # planar motion: no lateral force, no roll or yaw moment
    for axis in ("fy", "tx", "tz"):
        assert summary["fixed_airframe"]["axes"][axis]["exact_peak"] < 1e-12
    # free case: momentum conserved over the whole study
    assert max(summary["free_airframe_g0"]["momentum_drift_max"]) < 1e-10


def test_cycloid_and_lumped_term_match_their_formulas():
    motion = CycloidMotion()
    q, v, a = motion(np.array([0.0, 8.0, 9.5, 11.0, 15.0]))
    np.testing.assert_allclose(q[0], np.radians([-20, -30]))
    np.testing.assert_allclose(q[2], np.radians([0, -10]), atol=1e-15)  # midpoint
    np.testing.assert_allclose(q[-1], np.radians([20, 10]))
    np.testing.assert_allclose(v[[0, 1, 3, 4]], 0.0, atol=1e-15)
    np.testing.assert_allclose(v[2], 2 * np.radians([40, 40]) / 3)  # peak rate 2 dq / T
    # finite-difference consistency of the derivatives
    t, h = 9.1, 1e-6
    np.testing.assert_allclose(
        (motion(t + h)[0] - motion(t - h)[0]) / (2 * h), motion(t)[1], atol=1e-8
    )
    np.testing.assert_allclose(
        (motion(t + h)[1] - motion(t - h)[1]) / (2 * h), motion(t)[2], atol=1e-7
    )
    np.testing.assert_allclose(
        lumped_d_tau([7.9, 8.0, 9.0, 11.0, 11.1]),
        [0, 0.18 * math.cos(8 * math.pi / 3), -0.18, 0.18 * math.cos(11 * math.pi / 3), 0],
    )
