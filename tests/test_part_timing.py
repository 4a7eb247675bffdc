"""Timing is one object: every part of a run is built for (or given) the run's Timing, and the
loop, the compiled paper loop and the compiled rotorcraft loop refuse a part built for
another period before they start, naming both periods."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aero_pin.control import NFTSMC, Controller, make_controller
from aero_pin.control.cascade import CascadeLaw
from aero_pin.control.feedforward import (
    ExactFeedForward,
    FeedForwardContext,
    LumpedFeedForward,
    make_feedforward,
)
from aero_pin.control.law import ChannelLaw
from aero_pin.exceptions import ConfigError
from aero_pin.observers import FiniteTimeObserver, LinearDOB, make_observer
from aero_pin.plants.factory import make_plant
from aero_pin.robot.loader import NominalVehicle
from aero_pin.scenarios import load_scenario
from aero_pin.sim.compiled import compiled_parts
from aero_pin.sim.loop import LoopTiming, run_closed_loop
from aero_pin.sim.rotorcraft_driver import rotorcraft_parts
from aero_pin.sim.runner import make_law
from aero_pin.timing import Timing

RUN = Timing(1.0, 1e-3)
"""The run's timing: paper-exp1 cut to 1 s at 1 kHz."""
OTHER = Timing(1.0, 2e-3)
"""A timing of another period (500 Hz)."""


@dataclasses.dataclass(frozen=True)
class PeriodDOB(LinearDOB):
    """A user's observer designed for one period: it declares it."""

    timing: Timing | None = None
    name = "period-dob"


@dataclasses.dataclass(frozen=True)
class PeriodPD(Controller):
    """A user's discrete controller: it declares its period."""

    timing: Timing | None = None
    name = "period-pd"

    def control(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        return (xdd_ref - f - gamma_hat + 4.0 * e + 4.0 * e_dot) / g


@pytest.fixture(scope="module")
def exp1():
    return dataclasses.replace(load_scenario("paper-exp1"), duration_s=1.0)


def _run(plant, law, observer, scenario, engine="auto"):
    x0, v0 = scenario.initial_state(1)
    return run_closed_loop(
        plant, law, observer, x0, v0, scenario.target(1), LoopTiming.of(RUN), engine=engine
    )


def _both_periods(what: str) -> str:
    return rf"^{what} was built for dt = 0.002 s but the run steps at 0.001 s; "


def _context(plant, scenario, timing):
    iyy = 1.0 / float(plant.nominal.input_gain[4])
    mass = 1.0 / float(plant.nominal.input_gain[0])
    return FeedForwardContext(
        robot=plant.robot,
        motion=scenario.arm_motion,
        arm_term=scenario.arm_term_disturbance(NominalVehicle(mass, (1.0, iyy, 1.0))),
        iyy_kg_m2=iyy,
        timing=timing,
        forces_on_airframe=True,
    )


def _started(plant, law, observer, scenario):
    x0, v0 = scenario.initial_state(1)
    x1, x2 = plant.channels(plant.initial_state(x0, v0))
    g = plant.nominal.input_gain
    obs_state = observer.init_state(x2, plant.nominal.drift(x2), g)
    return law.start(x1, x2, scenario.target(1)), obs_state


@pytest.mark.parametrize("engine", ["auto", "python"])
def test_a_cascade_built_for_another_period_is_refused_naming_both(robot, exp1, engine):
    """The reproduced silent result: a 2 ms cascade under a 1 ms plant and loop flew to
    x = 0.223 m at 1 s instead of 0.275 m."""
    plant = make_plant("rigid-lumped", exp1, [exp1.seed], robot=robot)
    law = make_law(plant, make_controller("nftsmc"), OTHER)
    with pytest.raises(ConfigError, match=_both_periods("the cascade law")):
        _run(plant, law, FiniteTimeObserver(), exp1, engine)
    observer = FiniteTimeObserver()
    law_state, obs_state = _started(plant, law, observer, exp1)
    with pytest.raises(ConfigError, match=_both_periods("the cascade law")):
        rotorcraft_parts(plant, law, observer, law_state, obs_state, RUN)


def test_the_matching_run_flies_as_before(robot, exp1):
    """x at 1 s of the same run before the timing change (0.27513180628893935 m, recorded
    from the previous commit) on both engines."""
    plant = make_plant("rigid-lumped", exp1, [exp1.seed], robot=robot)
    law = make_law(plant, make_controller("nftsmc"), exp1.timing)
    compiled = _run(plant, law, FiniteTimeObserver(), exp1, "compiled")
    python = _run(plant, law, FiniteTimeObserver(), exp1, "python")
    assert compiled.x[-1, 0, 0] == pytest.approx(0.27513180628893935, rel=1e-12, abs=0)
    assert np.array_equal(compiled.x, python.x) and np.array_equal(compiled.u, python.u)


def test_a_feedforward_built_for_another_period_is_refused_naming_both(robot, exp1):
    paper = make_plant("paper", exp1, [exp1.seed])
    lumped = make_feedforward("lumped", _context(paper, exp1, OTHER))
    assert isinstance(lumped, LumpedFeedForward) and lumped.timing == OTHER
    law = ChannelLaw(make_controller("nftsmc"), lumped)
    with pytest.raises(ConfigError, match=_both_periods("the lumped feed-forward")):
        _run(paper, law, FiniteTimeObserver(), exp1)
    observer = FiniteTimeObserver()
    law_state, obs_state = _started(paper, law, observer, exp1)
    with pytest.raises(ConfigError, match=_both_periods("the lumped feed-forward")):
        compiled_parts(paper, law, observer, law_state, obs_state, RUN)
    plant = make_plant("multibody", exp1, [exp1.seed], robot=robot)
    exact = make_feedforward("exact", _context(plant, exp1, OTHER))
    assert isinstance(exact, ExactFeedForward)
    law = make_law(plant, make_controller("nftsmc"), RUN, exact)  # the cascade itself matches
    with pytest.raises(ConfigError, match=_both_periods("the exact feed-forward")):
        _run(plant, law, FiniteTimeObserver(), exp1)


def test_an_observer_or_controller_built_for_another_period_is_refused(robot, exp1):
    paper = make_plant("paper", exp1, [exp1.seed])
    law = ChannelLaw(make_controller("nftsmc"))
    with pytest.raises(ConfigError, match=_both_periods("observer 'period-dob'")):
        _run(paper, law, PeriodDOB(timing=OTHER), exp1)
    with pytest.raises(ConfigError, match=_both_periods("controller 'period-pd'")):
        _run(paper, ChannelLaw(PeriodPD(timing=OTHER)), FiniteTimeObserver(), exp1)
    plant = make_plant("rigid-lumped", exp1, [exp1.seed], robot=robot)
    cascade = make_law(plant, make_controller("smc"), RUN)
    observer = PeriodDOB(timing=OTHER)
    law_state, obs_state = _started(plant, cascade, observer, exp1)
    with pytest.raises(ConfigError, match=_both_periods("observer 'period-dob'")):
        rotorcraft_parts(plant, cascade, observer, law_state, obs_state, RUN)


def test_a_user_observer_that_declares_the_runs_period_runs_as_the_built_in_one(exp1):
    """Declaring the period changes nothing else: the same bits as the built-in DOB (which
    declares none and is discretised at the period each step is given)."""
    paper = make_plant("paper", exp1, [exp1.seed])
    law = ChannelLaw(make_controller("smc"))
    own = _run(paper, law, PeriodDOB(bandwidth_rad_s=12.0, timing=RUN), exp1)
    built_in = _run(paper, law, LinearDOB(bandwidth_rad_s=12.0), exp1, "compiled")
    assert np.array_equal(own.gamma_hat, built_in.gamma_hat) and np.array_equal(own.x, built_in.x)
    assert np.abs(own.gamma_hat).max() > 1e-3  # the estimate moved


def test_a_part_without_a_period_declares_none_and_a_bare_float_is_refused(robot):
    assert make_controller("nftsmc").timing is None and make_observer("fto").timing is None
    assert ChannelLaw(NFTSMC()).timing is None
    with pytest.raises(ConfigError, match=r"the cascade law: timing = 0.001 is not a Timing"):
        CascadeLaw(NFTSMC(), robot.allocation, robot.thrust_limits_n, 1e-3)
    with pytest.raises(ConfigError, match=r"observer 'fto': timing = 0.001 is not a Timing"):
        FiniteTimeObserver().kernel_constants(1e-3)
    with pytest.raises(ConfigError, match=r"observer 'period-dob': timing = 0.002 is not a"):
        RUN.require_period(0.002, "observer 'period-dob'")


def test_observer_constants_follow_the_period_they_are_given():
    """DOB decay ``exp(-L dt)`` at the two periods (closed form), cached per period."""
    dob = LinearDOB(bandwidth_rad_s=10.0)
    for timing in (RUN, OTHER, RUN):
        assert dob.kernel_constants(timing)[1] == np.exp(-10.0 * timing.dt_s)
    assert dob.kernel_constants(Timing(5.0, 1e-3)) is dob.kernel_constants(RUN)
