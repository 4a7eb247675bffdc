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

NO_AVX512 = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
"""numpy without its AVX-512 maths: its exp, log and power are then the C library's, as the
kernels' are."""
RTOL = 1e-12
G = np.array([1 / 2.1] * 3 + [1 / 0.0211, 1 / 0.0219, 1 / 0.0366])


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
        state_new, est = new.step(state_new, x2, u, f, G, 1e-3)
        state_old, ref = old.step(state_old, x2, u, f, G, 1e-3)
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
    obs.step(state, x2 + 1.0, x2, x2, G, 1e-3)
    for a, b in zip(before, (state.x2_hat, state.xe, state.diff.z), strict=True):
        assert np.array_equal(a, b)


def _paper_run(scenario, controller, observer, plant_cls=PaperPlant, seeds=(0,), engine="auto"):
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


@pytest.mark.parametrize("name", list_scenarios())
def test_the_compiled_loop_equals_the_numpy_oracles(name):
    scenario = _shortened(name)
    compiled = _paper_run(scenario, NFTSMC(), FiniteTimeObserver(), engine="compiled")
    oracle = _paper_run(scenario, NFTSMCOracle(), FTOOracle(), PaperPlantOracle, engine="python")
    assert close(_logged(compiled), _logged(oracle), rtol=1e-9)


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
    class Halved(FiniteTimeObserver):  # not a built-in: its step may be anything
        def step(self, *args):
            state, est = super().step(*args)
            return state, 0.5 * est

    scenario = _shortened("paper-exp1")
    result = _paper_run(scenario, NFTSMC(), Halved())
    assert result.complete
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
