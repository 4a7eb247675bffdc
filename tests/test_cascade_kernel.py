"""The compiled cascade against its numpy oracle: per sample over random channel states (tilt
and thrust limits, rotor saturation, the filter's acceleration limit, feed-forward), batches
against their members, a user's controller between the compiled halves, and whole closed
loops on the rigid-lumped plant; to 1e-12 (samples) and 1e-9 (loops) relative with numpy's
own vector maths, bit for bit without it."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oracles.cascade import CascadeLawOracle
from oracles.cascade import thrust_axis as thrust_axis_oracle
from oracles.laws import NFTSMCOracle, SMCOracle

from aero_pin import load_robot
from aero_pin.control import NFTSMC, SMC, Controller
from aero_pin.control.cascade import CascadeLaw, CascadeState, thrust_axis
from aero_pin.control.feedforward import FeedForward
from aero_pin.plants.base import ChannelModel
from aero_pin.scenarios import load_scenario
from aero_pin.sim import runner
from aero_pin.sim.loop import LOGGED
from aero_pin.timing import Timing

NO_AVX512 = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
"""numpy without its AVX-512 maths: its exp, log, power and trigonometry are then the C
library's, as the kernels' are."""
RTOL = 1e-12
LOOP_RTOL = 1e-9
SAMPLES = 120
CONTROLLERS = ("nftsmc", "nftsmc-printed", "smc")
VARIANTS = ("limited", "feedforward", "unlimited")
"""``limited``: the tilt-acceleration limit from the nominal model; ``feedforward``: that and
a feed-forward on some samples; ``unlimited``: no acceleration limit."""


def close(new, old, rtol=RTOL):
    """Largest |new - old| relative to max(1, |old|) is below rtol (or bit-equal if exact)."""
    new, old = np.asarray(new), np.asarray(old)
    assert new.shape == old.shape
    if rtol == 0.0:
        return bool(np.array_equal(new, old, equal_nan=True))
    scale = np.maximum(1.0, np.abs(old))
    return float(np.max(np.abs(new - old) / scale, initial=0.0)) <= rtol


@dataclasses.dataclass(frozen=True)
class PD(Controller):
    """A user's controller (examples/my_controller.py): critically damped PD per channel."""

    position_rad_s: float = 2.0
    attitude_rad_s: float = 25.0
    name = "pd"

    def control(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        w = np.array([self.position_rad_s] * 3 + [self.attitude_rad_s] * 3)
        return (xdd_ref - f - gamma_hat + w**2 * e + 2.0 * w * e_dot) / g


class HalvedNFTSMC(NFTSMC):
    """A subclass of a built-in law that overrides ``compute``: it must run in Python."""

    def compute(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        u, s = super().compute(state, e, e_dot, xdd_ref, f, g, gamma_hat)
        return 0.5 * u, s


class SometimesFeedForward(FeedForward):
    """A feed-forward of random wrenches, None on every third sample."""

    name = "test"

    def __init__(self, seed: int = 7) -> None:
        self.table = np.random.default_rng(seed).normal(size=(16, 6)) * [2, 2, 5, 0.3, 0.3, 0.1]

    def __call__(self, k, x1, x2):
        if k % 3 == 0:
            return None
        return np.broadcast_to(self.table[k % 16], x1.shape) + 0.01 * x1


def controllers(name):
    """(compiled, oracle) controllers called ``name``."""
    return {
        "nftsmc": (NFTSMC(), NFTSMCOracle()),
        "nftsmc-printed": (NFTSMC(form="printed"), NFTSMCOracle(form="printed")),
        "smc": (SMC(), SMCOracle()),
        "pd": (PD(), PD()),
        "halved": (HalvedNFTSMC(), HalvedNFTSMC()),
    }[name]


@functools.cache
def vehicle():
    robot = load_robot()
    return robot, ChannelModel.from_params(robot.nominal_vehicle())


def law_pair(name, variant="limited"):
    """(law, oracle law) flying the controllers called ``name``."""
    robot, nominal = vehicle()
    new, old = controllers(name)
    limited = variant != "unlimited"
    law = CascadeLaw(
        new,
        robot.allocation,
        robot.thrust_limits_n,
        Timing(1.0, 1e-3),
        input_gain=nominal.input_gain if limited else None,
        gravity_m_s2=nominal.gravity_m_s2 if limited else None,
        feedforward=SometimesFeedForward() if variant == "feedforward" else None,
    )
    return law, CascadeLawOracle.of(law, old)


def random_channels(rng, n):
    """Measured channels, set-points, drift and estimate (N, 6): position errors from 0.1 mm
    to 30 m (the large ones command tilts beyond the limit and saturate rotors), attitudes
    to 0.6 rad, any yaw; one call in four, exact zeros in the first member's position
    errors and rates."""
    scale = 10.0 ** rng.uniform(-4, 1.5, size=(n, 1))
    x1 = np.concatenate(
        (
            rng.normal(size=(n, 3)) * scale,
            rng.uniform(-0.6, 0.6, size=(n, 2)),
            rng.uniform(-math.pi, math.pi, size=(n, 1)),
        ),
        axis=1,
    )
    x2 = rng.normal(size=(n, 6)) * 10.0 ** rng.uniform(-3, 0.5, size=(n, 6))
    target = np.concatenate(
        (rng.normal(size=(n, 3)), np.zeros((n, 2)), rng.uniform(-1, 1, size=(n, 1))), axis=1
    )
    f = 0.1 * rng.normal(size=(n, 6))
    f[:, 2] -= 9.8
    gamma_hat = rng.normal(size=(n, 6)) * 10.0 ** rng.uniform(-3, 0.5, size=(n, 1))
    if rng.random() < 0.25:
        x1[0, :3] = target[0, :3]
        x2[0, :3] = 0.0
    return x1, x2, target, f, gamma_hat


def random_filter(rng, n):
    """Filter states (N, 2): references to 0.6 rad, rates, accelerations."""
    return (
        rng.uniform(-0.6, 0.6, size=(n, 2)),
        rng.normal(size=(n, 2)),
        10.0 * rng.normal(size=(n, 2)),
    )


def outputs(result):
    """The arrays of ``(state, thrusts, u_virtual, s)``."""
    state, thrusts, u, s = result
    return [state.ref, state.ref_rate, state.ref_accel, thrusts, u, s]


def check_samples(name, n, variant, rtol=RTOL, samples=SAMPLES, seed=0):
    """Compare ``samples`` random samples of the law with its oracle; returns the counts of
    the limits met (rotor at a limit, rotor within, tilt clipped, filter slowed)."""
    rng = np.random.default_rng(seed + 1000 * n + 17 * CONTROLLERS.index(name))
    law, oracle = law_pair(name, variant)
    tilt = law.settings.max_tilt_rad
    counts = {"rotor at a limit": 0, "rotor within": 0, "tilt clipped": 0, "filter slowed": 0}
    x1, x2, target, *_ = random_channels(rng, n)
    start, start_oracle = law.start(x1, x2, target), oracle.start(x1, x2, target)
    for got, want in zip(
        [start.ref, start.ref_rate, start.ref_accel],
        [start_oracle.ref, start_oracle.ref_rate, start_oracle.ref_accel],
        strict=True,
    ):
        assert close(got, want, rtol)
    for k in range(samples):
        x1, x2, target, f, gamma_hat = random_channels(rng, n)
        ref, ref_rate, ref_accel = random_filter(rng, n)
        state = CascadeState(start.controller, ref, ref_rate, ref_accel, k)
        state_oracle = CascadeState(start_oracle.controller, ref, ref_rate, ref_accel, k)
        g = law_nominal_gain()
        new = law(state, x1, x2, target, f, g, gamma_hat)
        old = oracle(state_oracle, x1, x2, target, f, g, gamma_hat)
        assert new[0].k == old[0].k == k + 1
        for got, want in zip(outputs(new), outputs(old), strict=True):
            assert close(got, want, rtol), (name, n, variant, k)
        thrusts = old[1]
        at_limit = (thrusts == 0.0) | (thrusts == 15.0)
        counts["rotor at a limit"] += int(at_limit.sum())
        counts["rotor within"] += int((~at_limit).sum())
        e, e_dot, xdd = oracle._errors(state_oracle, x1, x2, target)
        u, _ = oracle.controller.compute(start_oracle.controller, e, e_dot, xdd, f, g, gamma_hat)
        w = oracle.feedforward(k, x1, x2)
        u = u if w is None else u - w
        _, phi, theta = oracle.attitude_command(u[:, :3], x1[:, 5])
        counts["tilt clipped"] += int((np.abs(phi) == tilt).sum() + (np.abs(theta) == tilt).sum())
        command = np.stack((phi, theta), axis=1)
        counts["filter slowed"] += int((oracle.filter_omega(ref, command) < law.filter_rad_s).sum())
    return counts


def law_nominal_gain():
    return vehicle()[1].input_gain


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("n", [1, 7])
@pytest.mark.parametrize("name", CONTROLLERS)
def test_the_compiled_cascade_equals_its_numpy_oracle(name, n, variant):
    counts = check_samples(name, n, variant)
    assert counts["rotor at a limit"] > 0 and counts["rotor within"] > 0, counts
    assert counts["tilt clipped"] > 0, counts
    assert (counts["filter slowed"] > 0) == (variant != "unlimited"), counts


def check_helpers(rtol=RTOL, seed=1):
    """The public helpers against the oracle's on random inputs."""
    rng = np.random.default_rng(seed)
    law, oracle = law_pair("nftsmc")
    n = 50
    angles = rng.uniform(-3, 3, size=(n, 3))
    assert close(thrust_axis(angles), thrust_axis_oracle(angles), rtol)
    u = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-3, 2, size=(n, 1))
    u[:5, 2] *= -1.0  # thrust pointing down: theta near pi, clipped
    yaw = rng.uniform(-math.pi, math.pi, size=n)
    pairs = zip(law.attitude_command(u, yaw), oracle.attitude_command(u, yaw), strict=True)
    for got, want in pairs:
        assert close(got, want, rtol)
    ref, rate, _ = random_filter(rng, n)
    command = rng.uniform(-0.6, 0.6, size=(n, 2))
    assert close(law.filter_omega(ref, command), oracle.filter_omega(ref, command), rtol)
    for got, want in zip(
        law.filter_step(ref, rate, command), oracle.filter_step(ref, rate, command), strict=True
    ):
        assert close(got, want, rtol)
    got = law.reference_accel(ref, rate, command)
    assert close(got, oracle.reference_accel(ref, rate, command), rtol)
    x1, x2, target, *_ = random_channels(rng, n)
    state = CascadeState(None, ref, rate, command)
    for got, want in zip(
        law._errors(state, x1, x2, target), oracle._errors(state, x1, x2, target), strict=True
    ):
        assert close(got, want, rtol)
    return True


def test_the_public_helpers_equal_the_oracles():
    assert check_helpers()


def check_user_controller(name, rtol=RTOL, samples=40):
    """A controller outside the built-in classes runs in Python between the compiled halves;
    the oracle calls the same controller."""
    rng = np.random.default_rng(5)
    law, oracle = law_pair(name, "feedforward")
    x1, x2, target, *_ = random_channels(rng, 3)
    state = law.start(x1, x2, target)
    for k in range(samples):
        x1, x2, target, f, gamma_hat = random_channels(rng, 3)
        ref, ref_rate, ref_accel = random_filter(rng, 3)
        state = CascadeState(state.controller, ref, ref_rate, ref_accel, k)
        new = law(state, x1, x2, target, f, law_nominal_gain(), gamma_hat)
        old = oracle(state, x1, x2, target, f, law_nominal_gain(), gamma_hat)
        for got, want in zip(outputs(new), outputs(old), strict=True):
            assert close(got, want, rtol)
    return True


@pytest.mark.parametrize("name", ["pd", "halved"])
def test_a_user_controller_flies_the_compiled_cascade(name):
    assert check_user_controller(name)


def test_the_built_in_laws_run_compiled_and_a_subclass_in_python(monkeypatch):
    """NFTSMC's ``compute`` is not called (the law is compiled); a subclass's override is."""
    rng = np.random.default_rng(9)
    args = random_channels(rng, 2)
    law, _ = law_pair("nftsmc")
    state = law.start(*args[:3])
    plain = law(state, *args[:3], args[3], law_nominal_gain(), args[4])

    def refuse(*_):
        raise AssertionError("the built-in law ran in Python")

    monkeypatch.setattr(NFTSMC, "compute", refuse)
    law(state, *args[:3], args[3], law_nominal_gain(), args[4])
    monkeypatch.undo()
    halved, _ = law_pair("halved")
    result = halved(state, *args[:3], args[3], law_nominal_gain(), args[4])
    assert not np.array_equal(result[1], plain[1])


def check_batch_equals_members(name, samples=20):
    """A batch of 7 over a few chained samples equals its members run alone, bit for bit."""
    rng = np.random.default_rng(11)
    law, _ = law_pair(name, "feedforward")
    x1, x2, target, *_ = random_channels(rng, 7)
    batch = law.start(x1, x2, target)
    alone = [law.start(x1[b : b + 1], x2[b : b + 1], target[b : b + 1]) for b in range(7)]
    for _ in range(samples):
        x1, x2, target, f, gamma_hat = random_channels(rng, 7)
        g = law_nominal_gain()
        result = law(batch, x1, x2, target, f, g, gamma_hat)
        batch = result[0]
        for b in range(7):
            one = law(
                alone[b], *(a[b : b + 1] for a in (x1, x2, target, f)), g, gamma_hat[b : b + 1]
            )
            alone[b] = one[0]
            for got, want in zip(outputs(one), outputs(result), strict=True):
                if not np.array_equal(got[0], want[b]):
                    return False
    return True


@pytest.mark.parametrize("name", [*CONTROLLERS, "pd"])
def test_a_batch_equals_its_members_bit_for_bit(name):
    assert check_batch_equals_members(name)


# -- closed loops --------------------------------------------------------------------------


def oracle_controller(controller):
    """The numpy twin of a built-in controller (a user's controller is its own)."""
    if type(controller) is NFTSMC:
        return NFTSMCOracle(controller.gains, controller.form)
    if type(controller) is SMC:
        return SMCOracle(controller.gains)
    return controller


@contextlib.contextmanager
def oracle_laws():
    """Runs build the oracle of the law they would build; yields the laws built."""
    original, built = runner.make_law, []

    def make_law(plant, controller, timing, feedforward=None, *allocation):
        law = original(plant, controller, timing, feedforward, *allocation)
        built.append(CascadeLawOracle.of(law, oracle_controller(law.controller)))
        return built[-1]

    runner.make_law = make_law
    try:
        yield built
    finally:
        runner.make_law = original


def closed_loop(controller="nftsmc", feedforward="none", duration_s=2.0):
    """A short paper-exp1 run on the rigid-lumped plant."""
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=duration_s)
    spec = runner.run_spec(scenario, "rigid-lumped", controller, "fto", feedforward=feedforward)
    return runner.run(spec).result


def same_result(new, old, rtol):
    """The whole logged result, within ``rtol`` (0: bit for bit)."""
    if new.status != old.status or not np.array_equal(new.t_s, old.t_s):
        return False
    if sorted(new.extra) != sorted(old.extra):
        return False
    logged = [close(getattr(new, name), getattr(old, name), rtol) for name in LOGGED]
    extra = [close(new.extra[key], old.extra[key], rtol) for key in new.extra]
    return all(logged) and all(extra)


LOOPS = [("nftsmc", "none"), ("smc", "none"), ("nftsmc", "exact")]


def check_closed_loop(controller, feedforward, rtol=LOOP_RTOL):
    new = closed_loop(controller, feedforward)
    with oracle_laws() as built:
        old = closed_loop(controller, feedforward)
    assert len(built) == 1 and isinstance(built[0], CascadeLawOracle)
    assert new.complete and "attitude_reference_rad" in new.extra
    return same_result(new, old, rtol)


@pytest.mark.parametrize(("controller", "feedforward"), LOOPS)
def test_a_closed_loop_equals_the_oracle_loop(controller, feedforward):
    assert check_closed_loop(controller, feedforward)


def test_a_user_controller_flies_a_closed_loop():
    new = closed_loop(PD(), duration_s=1.0)
    with oracle_laws():
        old = closed_loop(PD(), duration_s=1.0)
    assert new.complete
    assert same_result(new, old, LOOP_RTOL)


_BIT_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import test_cascade_kernel as t
for name in t.CONTROLLERS:
    for n in (1, 7):
        for variant in t.VARIANTS:
            t.check_samples(name, n, variant, rtol=0.0)
print("samples", True)
print("helpers", t.check_helpers(rtol=0.0))
for name in ("pd", "halved"):
    print(name, t.check_user_controller(name, rtol=0.0))
for controller, feedforward in t.LOOPS:
    print(controller + "/" + feedforward, t.check_closed_loop(controller, feedforward, rtol=0.0))
"""


def test_the_compiled_cascade_equals_the_oracle_bit_for_bit_without_avx512():
    tests = str(Path(__file__).parent)
    out = subprocess.run(
        [sys.executable, "-c", _BIT_SCRIPT.format(tests=tests)],
        env=os.environ | NO_AVX512,
        capture_output=True,
        text=True,
        timeout=900,
        check=True,
    ).stdout.split()
    names = ["samples", "helpers", "pd", "halved"] + [f"{c}/{f}" for c, f in LOOPS]
    assert out == [w for name in names for w in (name, "True")]


def test_arrays_of_another_batch_size_are_refused():
    """The kernels index rows unchecked, so they check the shapes first."""
    from aero_pin.exceptions import DimensionError

    law, _ = law_pair("nftsmc")
    x = np.zeros((3, 6))
    state = law.start(x, x, x)
    with pytest.raises(DimensionError, match="must be"):
        law(state, x, x, np.zeros((1, 6)), x, law_nominal_gain(), x)
    with pytest.raises(DimensionError, match="must be"):
        law(state, x, x, x, x, law_nominal_gain(), np.zeros((2, 6)))
    with pytest.raises(DimensionError, match="must be"):
        law.start(x, x[:2], x)


def test_a_cascade_subclass_overriding_a_part_is_refused():
    """The parts are helpers of the compiled cascade, not hooks: overriding one is an error
    instead of a change that would be silently ignored."""
    from aero_pin import load_robot
    from aero_pin.control import NFTSMC
    from aero_pin.control.cascade import CascadeLaw
    from aero_pin.exceptions import ConfigError

    class Mine(CascadeLaw):
        def attitude_command(self, u_position, yaw):
            return super().attitude_command(u_position, yaw)

    robot = load_robot()
    with pytest.raises(ConfigError, match="Mine overrides attitude_command.*override __call__"):
        Mine(NFTSMC(), robot.allocation, robot.thrust_limits_n, Timing(1.0, 1e-3))

    class Fine(CascadeLaw):  # overriding __call__ itself stays possible
        def __call__(self, *args):
            return super().__call__(*args)

    Fine(NFTSMC(), robot.allocation, robot.thrust_limits_n, Timing(1.0, 1e-3))
