"""The multibody plant's servo with two Pinocchio calls per RK stage (ABA, then the Minv that
reuses its factorisation) against the previous three-call implementation
(``tests/oracles/multibody_reference.py``): the same accelerations, a true inverse mass matrix,
the same tumbling trajectory, and the call count itself."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pinocchio as pin
import pytest
from oracles import rotorcraft_period
from oracles.rotorcraft_period import python_period

import aero_pin.plants.multibody as multibody
from aero_pin import load_borinot, load_robot
from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.disturbances import BoundedUniformNoise
from aero_pin.plants.multibody import MultibodyPlant, rotor_wrench_matrix
from tests.oracles import multibody_reference as reference
from tests.oracles.multibody_reference import ReferenceMultibodyPlant, reference_stage_accel

ROBOTS = {"default": load_robot, "borinot": load_borinot}
MOTION = CycloidMotion((-0.3, 0.4), (0.6, -0.5), start_s=0.0, duration_s=2.0)


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def any_robot(request):
    return ROBOTS[request.param]()


class CountingPin:
    """Stands in for a module's ``pin``: counts (and records) the calls of its functions."""

    def __init__(self) -> None:
        self.calls: Counter[str] = Counter()
        self.log: list[tuple[str, tuple, object]] = []

    def __getattr__(self, name):
        attr = getattr(pin, name)
        if not callable(attr) or isinstance(attr, type):
            return attr  # constants, enums (pin.Convention) and classes pass through

        def counted(*args, **kwargs):
            out = attr(*args, **kwargs)
            self.calls[name] += 1
            self.log.append((name, args, out))
            return out

        return counted


def _hover_thrust(robot, q) -> np.ndarray:
    model = robot.model
    gravity = pin.rnea(model, model.createData(), q, np.zeros(model.nv), np.zeros(model.nv))
    thrust, *_ = np.linalg.lstsq(rotor_wrench_matrix(robot), gravity[:6], rcond=None)
    return thrust


def _plant(robot, cls=MultibodyPlant, duration_s=3.0, noise=True):
    return cls(
        robot,
        robot.nominal_vehicle(),
        noise=BoundedUniformNoise(bound=0.5, seeds=(3,), duration_s=duration_s) if noise else None,
        arm_motion=MOTION,
        duration_s=duration_s,
    )


def _random_stages(plant, rng, n=24):
    """(inputs, q, v) at random states: any attitude, rates, arm angles, thrusts, time."""
    robot, nv = plant.robot, plant.model.nv
    out = []
    for _ in range(n):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q_arm = rng.uniform(-np.pi, np.pi, robot.n_arm)
        q = robot.configuration(rng.normal(size=3), quat, q_arm)
        v = rng.normal(size=nv) * rng.choice([0.1, 1.0, 4.0])
        thrust = rng.uniform(0.0, 12.0, size=(1, 6))
        k = int(rng.integers(0, plant.timing.n_steps))
        out.append((plant._prepare((q[None], v[None]), k, thrust), q, v))
    return out


def _relative(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("noise", [False, True])
def test_stage_acceleration_equals_the_previous_implementation(any_robot, noise):
    """Both code paths (the two-joint closed form and the general one) against the oracle."""
    plant = python_period(_plant(any_robot, noise=noise))
    worst = {True: 0.0, False: 0.0}
    for inputs, q, v in _random_stages(plant, np.random.default_rng(7)):
        assert (inputs.extra is not None) == noise
        for j in range(3):
            expected = reference_stage_accel(plant, inputs, 0, j, q, v).copy()
            for two_joints in (True, False):
                plant._closed_form = two_joints
                a = plant._stage_accel(inputs, 0, j, q, v)
                worst[two_joints] = max(worst[two_joints], _relative(a, expected))
    plant._closed_form = True
    assert max(worst.values()) < 1e-12, worst


def test_the_minv_used_is_the_inverse_of_the_mass_matrix(any_robot, monkeypatch):
    """computeMinverse(model, data) reuses the ABA just run on the same data; that is right
    only after a WORLD-convention ABA (after the default LOCAL one it is silently wrong). Each
    Minv the stages use is checked against inv(crba) at the stage's configuration."""
    plant = python_period(_plant(any_robot, noise=False))
    counting = CountingPin()
    monkeypatch.setattr(rotorcraft_period, "pin", counting)
    for inputs, q, v in _random_stages(plant, np.random.default_rng(11)):
        for j in range(3):
            plant._stage_accel(inputs, 0, j, q, v)
    data = plant.model.createData()
    checked, worst = 0, 0.0
    for (name, args, _), (next_name, next_args, minv) in zip(
        counting.log, counting.log[1:], strict=False
    ):
        if next_name != "computeMinverse":
            continue
        assert name == "aba" and args[1] is next_args[1]  # the ABA ran on the same data
        mass = pin.crba(plant.model, data, args[2])
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba's upper triangle, mirrored
        expected = np.linalg.inv(mass)
        worst = max(worst, np.abs(minv - expected).max() / np.abs(expected).max())
        checked += 1
    assert checked == 3 * 24
    assert worst < 1e-10, worst


def _tumble(robot, cls, steps):
    """Constant unbalanced thrusts from a spinning start, the arm on a cycloid, noise on."""
    plant = _plant(robot, cls, duration_s=steps * 1e-3)
    x1 = np.array([[0.1, -0.2, 0.3, 0.2, -0.1, 0.4]])
    x2 = np.array([[0.2, 0.1, -0.3, 0.8, -0.5, 0.6]])
    state = plant.initial_state(x1, x2)
    unbalance = np.array([1.1, 0.9, 1.05, 0.95, 1.08, 0.92])
    thrust = (_hover_thrust(robot, state[0][0]) * unbalance)[None]
    states = [state]
    for k in range(steps):
        state = plant.step(state, k, thrust)
        states.append(state)
    return states


@pytest.mark.parametrize(
    ("which", "steps"),
    # Borinot's tumble amplifies rounding faster: measured 8e-13 over 3 s, 3e-14 over 1.5 s
    [("default", 3000), ("borinot", 1500)],
)
def test_tumbling_run_follows_the_previous_implementation(which, steps):
    robot = ROBOTS[which]()
    new, old = _tumble(robot, MultibodyPlant, steps), _tumble(robot, ReferenceMultibodyPlant, steps)
    worst = 0.0
    for (q_new, v_new), (q_old, v_old) in zip(new, old, strict=True):
        x_new, x_old = np.concatenate([q_new[0], v_new[0]]), np.concatenate([q_old[0], v_old[0]])
        worst = max(worst, _relative(x_new, x_old))
    assert worst < 1e-12, worst
    (q0, _), (q_end, _) = new[0], new[-1]

    def rotation(q):
        return pin.Quaternion(q[0, [6, 3, 4, 5]]).toRotationMatrix()

    turned = np.linalg.norm(pin.log3(rotation(q0).T @ rotation(q_end)))
    assert turned > 1.0, turned  # it did tumble
    np.testing.assert_allclose(q_end[0, 7:], MOTION(steps * 1e-3)[0], atol=1e-12)  # arm followed


def test_two_pinocchio_calls_per_stage_and_one_centre_of_mass_per_state(robot, monkeypatch):
    """Per RK stage: one aba and one computeMinverse (the old servo made three calls: aba,
    computeMinverse, aba). channels(): one centerOfMass per member; true_gamma(): one more.
    The plant's calls are made at the generator's pauses (counted after the first step,
    which builds the plant's period runner and its closures over ``pin``)."""
    n_steps, members = 5, 2
    plant = _plant(robot, noise=False)
    old = _plant(robot, ReferenceMultibodyPlant, noise=False)
    counting, counting_old = CountingPin(), CountingPin()
    monkeypatch.setattr(multibody, "pin", counting)
    monkeypatch.setattr(reference, "pin", counting_old)
    zeros = np.zeros((members, 6))
    thrust = np.tile(_hover_thrust(robot, plant.initial_state(zeros, zeros)[0][0]), (members, 1))
    states = {}
    for name, p, calls in (("new", plant, counting), ("old", old, counting_old)):
        state = p.step(p.initial_state(zeros, zeros), 0, thrust)
        calls.calls.clear()
        calls.log.clear()
        for k in range(1, n_steps + 1):
            state = p.step(state, k, thrust)
        states[name] = state
    stages = 4 * n_steps * members
    # the stage configurations Q2, Q3, Q4 are made at the stage's pause too
    moves = 3 * n_steps * members
    assert counting.calls == {"aba": stages, "computeMinverse": stages, "integrate": moves}
    assert counting_old.calls == {"aba": 2 * stages, "computeMinverse": stages}
    conventions = {args[5] if len(args) > 5 else None for name, args, _ in counting.log}
    assert conventions == {pin.Convention.WORLD, None}  # every ABA WORLD; Minv takes no q
    for p, calls in ((plant, counting.calls), (old, counting_old.calls)):
        calls.clear()
        state = states["new" if p is plant else "old"]
        p.channels(state)
        assert calls == {"centerOfMass": members}
        p.true_gamma(state, n_steps + 1, thrust)  # its first stage is cached for the next step
        assert calls["centerOfMass"] == 2 * members
    np.testing.assert_allclose(states["new"][0], states["old"][0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(states["new"][1], states["old"][1], rtol=0, atol=1e-12)
