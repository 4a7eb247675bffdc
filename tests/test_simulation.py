"""The closed loop: determinism, batch = singles, divergence handling, result files, CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from aero_pin.control.law import ChannelLaw
from aero_pin.exceptions import ModelFileNotFoundError, ResultFileError, SimulationDiverged
from aero_pin.observers import make_observer
from aero_pin.plants import PaperPlant
from aero_pin.scenarios import load_scenario
from aero_pin.sim import LoopTiming, SimResult, run_closed_loop
from aero_pin.sim.runner import run_scenario


@pytest.fixture(scope="module")
def short_exp1():
    """paper-exp1 cut to 9 s (the fault and arm term start at 8 s)."""
    return dataclasses.replace(load_scenario("paper-exp1"), duration_s=9.0)


def test_same_seed_is_bit_identical_and_another_seed_differs(short_exp1):
    a = run_scenario(short_exp1, seeds=[7]).result
    b = run_scenario(short_exp1, seeds=[7]).result
    c = run_scenario(short_exp1, seeds=[8]).result
    assert a.equals(b)
    assert not np.array_equal(a.x, c.x)


def test_a_batch_equals_its_members_run_alone(short_exp1):
    seeds = [3, 11, 42]
    batch = run_scenario(short_exp1, seeds=seeds, controller="nftsmc", observer="fto").result
    for i, seed in enumerate(seeds):
        single = run_scenario(short_exp1, seeds=[seed]).result
        assert batch.member(i).equals(single), f"member {i} (seed {seed}) differs"


def test_settled_run_holds_the_target_against_the_observed_fault(short_exp1):
    """With the FTO the 10 % loss at 8 s is compensated: errors stay at the mm level."""
    result = run_scenario(short_exp1).result
    final = np.abs(result.target[0] - result.x[-1, 0])
    assert np.all(final[:3] < 5e-3) and np.all(final[3:] < 5e-3)
    assert result.complete and result.status == "ok"


class _Exploding:
    """A controller whose input overflows the plant after a few steps."""

    name = "exploding"

    def init_state(self, e0, e_dot0):
        return None

    def compute(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        return np.full_like(e, 1e306) / np.maximum(np.abs(e_dot), 1e-300) ** 0, e


def test_a_diverging_run_stops_with_a_clear_error_and_keeps_what_it_computed():
    plant = PaperPlant(dt_s=1e-3, duration_s=1.0)
    x0 = np.zeros((1, 6))
    with pytest.raises(SimulationDiverged, match="diverged: non-finite") as err:
        law = ChannelLaw(_Exploding())
        run_closed_loop(plant, law, make_observer("none"), x0, x0, x0, LoopTiming(1.0, 1e-3))
    partial = err.value.partial
    assert partial.complete is False and partial.status.startswith("diverged")
    assert 0 < partial.t_s.size < 1001
    assert np.isfinite(partial.x).all()


def test_result_round_trips_through_npz(tmp_path, short_exp1):
    result = run_scenario(dataclasses.replace(short_exp1, duration_s=0.5)).result
    path = result.save(tmp_path / "r.npz")
    back = SimResult.load(path)
    assert back.equals(result) and back.metadata == result.metadata
    assert back.metadata["scenario"] == "paper-exp1" and back.metadata["seeds"] == [0]
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ResultFileError, match="not a readable aero_pin result"):
        SimResult.load(tmp_path / "bad.npz")
    with pytest.raises(ModelFileNotFoundError, match="result file not found"):
        SimResult.load(tmp_path / "missing.npz")


def test_unknown_names_are_refused_with_the_valid_ones(short_exp1):
    with pytest.raises(KeyError, match="unknown plant 'lumpy'; valid plants: paper"):
        run_scenario(short_exp1, plant="lumpy")
    with pytest.raises(KeyError, match="unknown controller 'pid'; valid controllers: nftsmc"):
        run_scenario(short_exp1, controller="pid")
    with pytest.raises(KeyError, match="unknown observer 'kalman'"):
        run_scenario(short_exp1, observer="kalman")


def test_simulate_command_writes_result_and_metrics(tmp_path, cli):
    (tmp_path / "short.toml").write_text(
        'name = "short"\nduration_s = 3.0\n[initial]\nposition = [0, 0.2, 0.2, 0, -0.1, 0]\n'
        "[target]\nposition = [0.4, 0.4, 0, 0, 0, 0]\n"
    )
    done = cli(
        "simulate",
        "short.toml",
        "--controller",
        "smc",
        "--observer",
        "none",
        "--seed",
        "5",
        "--out",
        "run",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "run/metrics.json").read_text())
    result = SimResult.load(tmp_path / "run/result.npz")
    assert result.metadata["seeds"] == [5] and result.metadata["controller"] == "smc"
    x = metrics["channels"]["x"]
    # the settling time in the file is the one recomputed from the saved trajectory
    from aero_pin.metrics import channel_tracking

    again = channel_tracking(result.t_s, result.x[:, 0, 0], 0.4, None)
    assert x["settling_time_s"] == again.settling_time_s and 1.0 < x["settling_time_s"] < 3.0
    bad = cli("simulate", "short.toml", "--observer", "kalman", "--out", "bad", cwd=tmp_path)
    assert bad.returncode == 2 and "valid observers" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()
    typo = cli("simulate", "paper-exp9", "--out", "bad", cwd=tmp_path)
    assert typo.returncode == 2 and "paper-exp1" in typo.stderr
