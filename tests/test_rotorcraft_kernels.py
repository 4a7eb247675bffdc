"""The rotorcraft plants' compiled glue against the Python-scalar oracle it replaced."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from oracles.rotorcraft import MultibodyOracle, RigidExactOracle, RigidLumpedOracle
from oracles.rotorcraft_period import python_period

import aero_pin.plants.factory as factory
from aero_pin.scenarios import load_scenario
from aero_pin.sim.loop import LOGGED
from aero_pin.sim.runner import run_scenario

ORACLES = {
    "rigid-lumped": ("RigidLumpedPlant", RigidLumpedOracle),
    "rigid-exact": ("RigidExactPlant", RigidExactOracle),
    "multibody": ("MultibodyPlant", MultibodyOracle),
}


def _plants(name, seeds=(0, 1, 2)):
    scenario = dataclasses.replace(load_scenario("paper-exp2"), duration_s=2.0)
    new = factory.make_plant(name, scenario, list(seeds))
    attribute, oracle = ORACLES[name]
    original = getattr(factory, attribute)
    setattr(factory, attribute, oracle)
    try:
        old = factory.make_plant(name, scenario, list(seeds))
    finally:
        setattr(factory, attribute, original)
    assert type(old) is oracle and type(new) is original
    return python_period(new), old


def _random_state(plant, rng, n):
    x1 = rng.normal(size=(n, 6)) * [1, 1, 1, 0.5, 0.5, 2]
    x2 = rng.normal(size=(n, 6))
    return plant.initial_state(x1, x2)


@pytest.mark.parametrize("name", list(ORACLES))
def test_channels_inputs_and_true_gamma_equal_the_oracle(name, rng):
    new, old = _plants(name)
    for k in (0, 1, 1700):  # 1.7 s: after paper-exp2's fault onset
        state = _random_state(new, rng, 3)
        thrust = rng.uniform(0.0, 12.0, size=(3, 6))
        for a, b in zip(new.channels(state), old.channels(state), strict=True):
            assert np.array_equal(a, b)  # scalar libm arithmetic on both sides: same bits
        inputs_new, inputs_old = new._prepare(state, k, thrust), old._prepare(state, k, thrust)
        thrust_old = np.broadcast_to(inputs_old.thrust, (3, 3, 6))
        assert np.array_equal(inputs_new.thrust, thrust_old)
        for b in range(3):
            for j in range(3):
                np.testing.assert_allclose(
                    inputs_new.wrench[b][j], inputs_old.wrench[b][j], rtol=1e-13, atol=1e-13
                )
        gamma_new = new.true_gamma(state, k, thrust)
        gamma_old = old.true_gamma(state, k, thrust)
        np.testing.assert_allclose(gamma_new, gamma_old, rtol=1e-12, atol=1e-12)
        assert np.abs(gamma_old).max() > 0.1
        extra_new, extra_old = new.log_extra(state, k, thrust), old.log_extra(state, k, thrust)
        for key, value in extra_old.items():
            np.testing.assert_allclose(extra_new[key], value, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", list(ORACLES))
def test_a_closed_loop_with_the_kernels_equals_the_oracle(name, monkeypatch):
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=1.0)
    new = run_scenario(scenario, plant=name, seeds=[4, 5]).result
    attribute, oracle = ORACLES[name]
    monkeypatch.setattr(factory, attribute, oracle)
    old = run_scenario(scenario, plant=name, seeds=[4, 5]).result
    for key in LOGGED:
        a, b = getattr(new, key), getattr(old, key)
        assert np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))) < 1e-9, key
    for key, value in old.extra.items():
        np.testing.assert_allclose(new.extra[key], value, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", list(ORACLES))
def test_a_rotorcraft_batch_equals_its_members(name):
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.3)
    batch = run_scenario(scenario, plant=name, seeds=[7, 8]).result
    for b, seed in enumerate((7, 8)):
        alone = run_scenario(scenario, plant=name, seeds=[seed]).result
        for key in LOGGED:
            assert np.array_equal(getattr(batch, key)[:, b], getattr(alone, key)[:, 0]), key


def test_the_cf4_kernels_equal_the_numpy_step(rng):
    """The CF4 vector algebra (kernels, sums in order) against the numpy step it replaced
    (matrix products), on the multibody model with state-dependent accelerations."""
    import pinocchio as pin
    from oracles.rotorcraft import cf4_step_numpy

    from aero_pin import load_robot
    from aero_pin.dynamics.cf4 import CommutatorFreeRK4

    robot = load_robot()
    model, data = robot.model, robot.model.createData()
    cf4 = CommutatorFreeRK4(model, 1e-3)
    tau = rng.normal(size=model.nv)

    def accel(j, q, v):
        return pin.aba(model, data, q, v, tau + j)

    for _ in range(10):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v = rng.normal(size=model.nv)
        new = cf4.step(q, v, accel)
        old = cf4_step_numpy(cf4, q, v, accel)
        for a, b in zip(new, old, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
        assert np.abs(new[1] - v).max() > 1e-4  # the step moved the state
