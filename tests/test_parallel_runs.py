"""Runs on Dask workers give the same bits as runs in this process."""

from __future__ import annotations

import dataclasses

import numpy as np

from aero_pin import load_robot
from aero_pin.scenarios import load_scenario
from aero_pin.sim.loop import LOGGED
from aero_pin.sim.parallel import run_specs, submit_specs
from aero_pin.sim.spec import run_spec
from aero_pin.sweep.runner import local_client


def test_runs_on_dask_workers_equal_runs_here_bit_for_bit():
    robot = load_robot()
    scenario = dataclasses.replace(load_scenario("paper-exp2"), duration_s=0.6)
    specs = [
        run_spec(scenario, plant, controller, "fto", robot)
        for plant in ("paper", "rigid-exact", "multibody")
        for controller in ("nftsmc", "smc")
    ]
    here = run_specs(specs, robot)
    with local_client(2) as client:
        started = submit_specs(specs, client)  # started early, as aero-pin reproduce does
        there = run_specs(specs, robot, client)
        early = client.gather(started)
    # run_specs gathered the started runs rather than running them again: the same tasks,
    # so the same measured wall times (a second run would measure its own)
    assert [wall for _, wall in early] == [wall for _, wall in there]
    assert len(here) == len(there) == len(specs)
    for (a, wall_a), (b, wall_b), spec in zip(here, there, specs, strict=True):
        assert wall_a > 0 and wall_b > 0
        assert a.spec.to_toml() == b.spec.to_toml() == spec.to_toml()
        for key in LOGGED:
            assert np.array_equal(getattr(a, key), getattr(b, key)), (spec.title, key)
        assert a.extra.keys() == b.extra.keys()
        for key in a.extra:
            assert np.array_equal(a.extra[key], b.extra[key]), (spec.title, key)


def test_no_workers_runs_here():
    with local_client(0) as client:
        assert client is None
