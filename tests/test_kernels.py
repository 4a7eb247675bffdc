"""The compiled kernels against their numpy oracles, and the compiled loop against the Python
loop: to 1e-12 relative with numpy's own vector maths, bit for bit without it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oracles.laws import NFTSMCOracle, SMCOracle
from oracles.observers import DOBOracle, FTOOracle, ReducedOracle, differentiator_step
from oracles.paper import PaperPlantOracle

from aero_pin.control import NFTSMC, SMC
from aero_pin.control.law import ChannelLaw
from aero_pin.exceptions import ConfigError, SimulationDiverged
from aero_pin.observers import (
    FiniteTimeObserver,
    LevantDifferentiator,
    LinearDOB,
    NoObserver,
    ReducedObserver,
)
from aero_pin.plants import PaperPlant
from aero_pin.scenarios import list_scenarios, load_scenario
from aero_pin.sim.compiled import block_ends
from aero_pin.sim.loop import LOGGED, LoopTiming, run_closed_loop
from aero_pin.timing import Timing

NO_AVX512 = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
"""numpy without its AVX-512 maths: its exp, log and power are then the C library's, as the
kernels' are."""
RTOL = 1e-12
G = np.array([1 / 2.1] * 3 + [1 / 0.0211, 1 / 0.0219, 1 / 0.0366])
MS = Timing(1.0, 1e-3)
"""A 1 ms run's timing (the observers and the cascade read its period only)."""


def close(new, old, rtol=RTOL):
    """Largest |new - old| relative to max(1, |old|) is below rtol (or bit-equal if exact)."""
    new, old = np.asarray(new), np.asarray(old)
    scale = np.maximum(1.0, np.abs(old))
    return float(np.max(np.abs(new - old) / scale)) <= rtol


def observer_pairs():
    return [
        (FiniteTimeObserver(), FTOOracle()),
        (
            FiniteTimeObserver(printed_eq22=True, order=3, lipschitz=7.0),
            FTOOracle(order=3, lipschitz=7.0, printed_eq22=True),
        ),
        (ReducedObserver(), ReducedOracle()),
        (ReducedObserver(order=1, form="direct"), ReducedOracle(order=1, form="direct")),
        (ReducedObserver(order=5, lipschitz=3.0), ReducedOracle(order=5, lipschitz=3.0)),
        (LinearDOB(), DOBOracle()),
        (LinearDOB(bandwidth_rad_s=55.0), DOBOracle(bandwidth_rad_s=55.0)),
    ]


def controller_pairs():
    return [
        (NFTSMC(), NFTSMCOracle()),
        (NFTSMC(form="printed"), NFTSMCOracle(form="printed")),
        (SMC(), SMCOracle()),
    ]


def random_signals(rng, n):
    """Errors from 1e-9 to 1 (and exact zeros), rates, drifts, estimates."""
    scale = 10.0 ** rng.uniform(-9, 0, size=(n, 6))
    e = rng.normal(size=(n, 6)) * scale
    e_dot = rng.normal(size=(n, 6)) * scale[::-1]
    e[0, :2] = 0.0
    e_dot[0, 1:3] = 0.0
    return e, e_dot, rng.normal(size=(n, 6)), rng.normal(size=(n, 6)), rng.normal(size=(n, 6))


@pytest.mark.parametrize("index", range(3))
def test_each_law_kernel_equals_its_numpy_oracle(index, rng):
    new, old = controller_pairs()[index]
    e0, ed0, *_ = random_signals(rng, 40)
    state_new, state_old = new.init_state(e0, ed0), old.init_state(e0, ed0)
    for _ in range(20):
        e, e_dot, xdd, f, gamma_hat = random_signals(rng, 40)
        u, s = new.compute(state_new, e, e_dot, xdd, f, G, gamma_hat)
        u_ref, s_ref = old.compute(state_old, e, e_dot, xdd, f, G, gamma_hat)
        assert close(u, u_ref) and close(s, s_ref)
        assert np.isfinite(u).all()


@pytest.mark.parametrize("index", range(7))
def test_each_observer_kernel_equals_its_numpy_oracle(index, rng):
    new, old = observer_pairs()[index]
    x2 = rng.normal(size=(5, 6))
    f = rng.normal(size=(5, 6))
    state_new, state_old = new.init_state(x2, f, G), old.init_state(x2, f, G)
    worst = 0.0
    for k in range(400):
        x2 = x2 + 1e-3 * np.sin(0.01 * k) + 1e-4 * rng.normal(size=x2.shape)
        u = rng.normal(size=x2.shape)
        f = 0.1 * rng.normal(size=x2.shape)
        state_new, est = new.step(state_new, x2, u, f, G, MS)
        state_old, ref = old.step(state_old, x2, u, f, G, MS)
        worst = max(worst, float(np.max(np.abs(est - ref) / np.maximum(1.0, np.abs(ref)))))
    assert worst <= RTOL
    assert np.abs(ref).max() > 1e-3  # the estimate moved: the comparison is not of zeros


def test_the_differentiator_kernel_equals_its_oracle_on_any_shape(rng):
    diff = LevantDifferentiator(order=4, lipschitz=20.0)
    phase = np.arange(24.0).reshape(2, 3, 4)
    state_new = state_old = diff.init(np.sin(phase), np.cos(phase))
    for k in range(1, 301):  # before sign(e) chatters at the rounding floor
        y = np.sin(k * 1e-3 + phase)  # t in s: dy/dt = cos
        state_new = diff.step(state_new, y, 1e-3)
        state_old = differentiator_step(diff, state_old, y, 1e-3)
    assert state_new.z.shape == (5, 2, 3, 4)
    assert close(state_new.z, state_old.z) and close(state_new.err, state_old.err)
    assert np.allclose(state_new.z[1], np.cos(0.3 + phase), atol=0.05)


def test_a_step_leaves_its_input_state_unchanged(rng):
    obs = FiniteTimeObserver()
    x2 = rng.normal(size=(2, 6))
    state = obs.init_state(x2, x2, G)
    before = [np.array(a, copy=True) for a in (state.x2_hat, state.xe, state.diff.z)]
    obs.step(state, x2 + 1.0, x2, x2, G, MS)
    for a, b in zip(before, (state.x2_hat, state.xe, state.diff.z), strict=True):
        assert np.array_equal(a, b)


def _paper_run(scenario, controller, observer, plant_cls=PaperPlant, seeds=(0,), engine="auto"):
    """One run of the paper plant (class ``plant_cls``) with a channel law."""
    plant = plant_cls(
        fault=scenario.fault_model(),
        disturbance=scenario.disturbance(list(seeds)),
        dt_s=scenario.dt_s,
        duration_s=scenario.duration_s,
    )
    x0, v0 = scenario.initial_state(len(seeds))
    return run_closed_loop(
        plant,
        ChannelLaw(controller),
        observer,
        x0,
        v0,
        scenario.target(len(seeds)),
        LoopTiming(scenario.duration_s, scenario.dt_s),
        engine=engine,
    )


def _logged(result):
    return np.stack([getattr(result, name) for name in LOGGED])


def _paper_outcome(*args, **kwargs):
    """(logged arrays, status) of a run, diverged or not."""
    try:
        result = _paper_run(*args, **kwargs)
    except SimulationDiverged as stop:
        result = stop.partial
    return _logged(result), result.status


SHORT = 3.0
"""Run length [s] of the loop comparisons (long enough to pass the paper's fault onsets
when the scenario is shortened to start them early)."""


def _shortened(name):
    import dataclasses

    scenario = load_scenario(name)
    return dataclasses.replace(scenario, duration_s=min(SHORT, scenario.duration_s))


@pytest.mark.parametrize("name", list_scenarios())
@pytest.mark.parametrize("ctrl", ["nftsmc", "nftsmc-printed", "smc"])
def test_the_compiled_loop_equals_the_python_loop_bit_for_bit(name, ctrl):
    scenario = _shortened(name)
    controller = {"nftsmc": NFTSMC(), "nftsmc-printed": NFTSMC(form="printed"), "smc": SMC()}[ctrl]
    for observer in (
        FiniteTimeObserver(),
        ReducedObserver(form="direct"),
        LinearDOB(),
        NoObserver(),
    ):
        compiled, status = _paper_outcome(scenario, controller, observer, engine="compiled")
        python, python_status = _paper_outcome(scenario, controller, observer, engine="python")
        assert np.array_equal(compiled, python)
        assert status == python_status


ORACLE_PAIRS = {  # runs that stay in the envelope (the printed form's start from rest diverges)
    "nftsmc + fto": (NFTSMC, NFTSMCOracle, {}, FiniteTimeObserver, FTOOracle, {}),
    "nftsmc + reduced (direct)": (
        NFTSMC,
        NFTSMCOracle,
        {},
        ReducedObserver,
        ReducedOracle,
        {"form": "direct"},
    ),
    "smc + dob": (SMC, SMCOracle, {}, LinearDOB, DOBOracle, {}),
    "smc + reduced": (SMC, SMCOracle, {}, ReducedObserver, ReducedOracle, {}),
}


@pytest.mark.parametrize("pair", list(ORACLE_PAIRS))
@pytest.mark.parametrize("name", list_scenarios())
def test_the_compiled_loop_equals_the_numpy_oracles(name, pair):
    ctrl, ctrl_oracle, ctrl_options, obs, obs_oracle, obs_options = ORACLE_PAIRS[pair]
    scenario = _shortened(name)
    compiled, status = _paper_outcome(
        scenario, ctrl(**ctrl_options), obs(**obs_options), engine="compiled"
    )
    oracle, oracle_status = _paper_outcome(
        scenario,
        ctrl_oracle(**ctrl_options),
        obs_oracle(**obs_options),
        PaperPlantOracle,
        engine="python",
    )
    assert status == oracle_status
    assert close(compiled, oracle, rtol=1e-9)


def test_a_batch_equals_its_members_bit_for_bit():
    scenario = _shortened("paper-exp1")
    batch = _paper_run(scenario, NFTSMC(), FiniteTimeObserver(), seeds=(3, 4, 5, 6))
    for b, seed in enumerate((3, 4, 5, 6)):
        alone = _paper_run(scenario, NFTSMC(), FiniteTimeObserver(), seeds=(seed,))
        assert np.array_equal(_logged(batch)[:, :, b], _logged(alone)[:, :, 0])
    again = _paper_run(scenario, NFTSMC(), FiniteTimeObserver(), seeds=(3, 4, 5, 6))
    assert np.array_equal(_logged(batch), _logged(again))
    assert not np.array_equal(_logged(batch)[:, :, 0], _logged(batch)[:, :, 1])


def test_blocks_end_where_the_envelope_is_checked():
    assert block_ends(250, 100) == [(0, 0), (1, 100), (101, 200), (201, 250)]
    assert block_ends(100, 100) == [(0, 0), (1, 100)]
    assert block_ends(0, 100) == [(0, 0)]


def test_a_user_observer_runs_in_the_python_loop_and_compiled_is_refused():
    steps = []

    class Halved(FiniteTimeObserver):  # not a built-in: its step may be anything
        def step(self, *args):
            steps.append(1)
            state, est = super().step(*args)
            return state, 0.5 * est

    scenario = _shortened("paper-exp1")
    result = _paper_run(scenario, NFTSMC(), Halved())
    assert result.complete
    assert len(steps) == scenario.n_steps  # its own step ran at every sample after the first
    with pytest.raises(ConfigError, match="no compiled form"):
        _paper_run(scenario, NFTSMC(), Halved(), engine="compiled")


_BIT_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import numpy as np
import test_kernels as t
from aero_pin.control import NFTSMC
from aero_pin.observers import FiniteTimeObserver
from oracles.laws import NFTSMCOracle
from oracles.observers import FTOOracle
from oracles.paper import PaperPlantOracle
for name in t.list_scenarios():
    s = t._shortened(name)
    a = t._paper_run(s, NFTSMC(), FiniteTimeObserver(), engine="compiled")
    b = t._paper_run(s, NFTSMCOracle(), FTOOracle(), PaperPlantOracle, engine="python")
    print(name, np.array_equal(t._logged(a), t._logged(b)))
"""


def test_kernels_equal_the_oracles_bit_for_bit_without_avx512():
    tests = str(Path(__file__).parent)
    env = os.environ | NO_AVX512
    out = subprocess.run(
        [sys.executable, "-c", _BIT_SCRIPT.format(tests=tests)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    ).stdout.split()
    assert out == [w for name in list_scenarios() for w in (name, "True")]


def test_batch_arrays_of_the_wrong_shape_are_refused_not_read_out_of_bounds(rng):
    from aero_pin.control.cascade import CascadeLaw, thrust_axis
    from aero_pin.exceptions import DimensionError
    from aero_pin.params import VehicleParams
    from aero_pin.plants import ChannelModel

    e = rng.normal(size=(1, 6))
    for controller in (NFTSMC(), SMC()):
        state = controller.init_state(e, e)
        wide = rng.normal(size=(3, 6))
        with pytest.raises(DimensionError, match=r"gamma_hat has shape \(3, 6\).*\(1, 6\)"):
            controller.compute(state, e, e, e, e, G, wide)
        with pytest.raises(DimensionError, match="g has shape"):
            controller.compute(state, e, e, e, e, G[:5], e)
    for observer in (FiniteTimeObserver(), ReducedObserver(), LinearDOB()):
        obs_state = observer.init_state(e, e, G)
        with pytest.raises(DimensionError, match=r"x2 has shape \(4, 6\)"):
            observer.step(obs_state, rng.normal(size=(4, 6)), e, e, G, MS)
    with pytest.raises(DimensionError, match=r"x2 has shape \(2, 7\)"):
        ChannelModel.from_params(VehicleParams()).drift(np.zeros((2, 7)))
    with pytest.raises(DimensionError, match=r"need \(N, 3\)"):
        thrust_axis(np.zeros((2, 2)))
    from aero_pin import load_robot

    robot = load_robot()
    law = CascadeLaw(NFTSMC(), robot.allocation, robot.thrust_limits_n, MS)
    with pytest.raises(DimensionError, match=r"need \(N, 2\)"):
        law.filter_omega(np.zeros((2, 1)), np.zeros((2, 1)))


def test_an_integer_velocity_gives_a_float_estimate():
    observer = LinearDOB()
    x2 = np.ones((1, 6), dtype=np.int64)
    state = observer.init_state(x2, x2, G)
    _, estimate = observer.step(state, 2 * x2, x2, x2, G, MS)
    assert estimate.dtype == np.float64
    _, reference = DOBOracle().step(DOBOracle().init_state(x2, x2, G), 2.0 * x2, x2, x2, G, MS)
    assert np.array_equal(estimate, reference)


def test_the_sign_of_zero_is_numpys():
    e = np.array([[0.0, -0.0, 1.0, -1.0, 0.0, -0.0]])
    zeros = np.zeros_like(e)
    new, old = SMC(), SMCOracle()
    u, s = new.compute(new.init_state(e, zeros), -0.0 * e, zeros, zeros, zeros, G, zeros)
    u_ref, s_ref = old.compute(old.init_state(e, zeros), -0.0 * e, zeros, zeros, zeros, G, zeros)
    assert np.array_equal(np.signbit(u), np.signbit(u_ref))
    assert np.array_equal(np.signbit(s), np.signbit(s_ref))


def test_subclasses_of_the_paper_plant_and_the_channel_law_run_in_the_python_loop():
    scenario = _shortened("paper-exp1")
    calls = {"step": 0, "law": 0}

    class CountingPlant(PaperPlant):
        def step(self, state, k, u):
            calls["step"] += 1
            return super().step(state, k, u)

    class CountingLaw(ChannelLaw):
        def __call__(self, *args):
            calls["law"] += 1
            return super().__call__(*args)

    compiled = _paper_run(scenario, NFTSMC(), FiniteTimeObserver())
    counted = _paper_run(scenario, NFTSMC(), FiniteTimeObserver(), CountingPlant)
    assert calls["step"] == scenario.n_steps
    assert np.array_equal(_logged(compiled), _logged(counted))  # the same numbers
    plant = PaperPlant(dt_s=scenario.dt_s, duration_s=scenario.duration_s)
    x0, v0 = scenario.initial_state(1)
    run_closed_loop(
        plant,
        CountingLaw(NFTSMC()),
        FiniteTimeObserver(),
        x0,
        v0,
        scenario.target(1),
        LoopTiming(scenario.duration_s, scenario.dt_s),
    )
    assert calls["law"] == scenario.n_steps + 1


def test_an_unknown_engine_is_refused():
    scenario = _shortened("paper-exp1")
    for engine in ("bogus", "Python", "numpy"):
        with pytest.raises(
            ConfigError, match=r"engine = .*; valid engines: auto, python, compiled"
        ):
            _paper_run(scenario, NFTSMC(), FiniteTimeObserver(), engine=engine)
