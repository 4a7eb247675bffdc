"""A run spec describes exactly what ran: scenario parts are written by their exact class (a
user's subclass is refused at spec time), and a user's controller or observer enters by its
import path and fields, rebuilt to the same object and the same run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aero_pin.control import CONTROLLER_NAMES, NFTSMC, Controller, SMCGains, make_controller
from aero_pin.control.feedforward import FEEDFORWARD_NAMES, FEEDFORWARDS, make_feedforward
from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.disturbances import PaperFaultSchedule, StepEffectiveness
from aero_pin.exceptions import ConfigError, UnknownNameError
from aero_pin.observers import OBSERVERS, LinearDOB, Observer, make_observer, observer_names
from aero_pin.plants.factory import PLANT_NAMES, PLANTS, make_plant, make_study_plant
from aero_pin.scenarios import load_scenario, parse_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim import RunSpec, SimResult, run, run_spec
from aero_pin.sim.components import import_by_path
from aero_pin.timing import Timing


@dataclasses.dataclass(frozen=True)
class Mine(StepEffectiveness):
    """A user's schedule: the shipped step, but 0.60 where its fields say 0.90."""

    def at_time(self, t_s):
        return self.at_times(np.array(t_s))

    def at_times(self, t_s):
        return np.where((np.asarray(t_s) >= self.t_step_s)[..., None], 0.6, 1.0) * np.ones(6)


@dataclasses.dataclass(frozen=True)
class Waving(CycloidMotion):
    """A user's arm motion (it may compute anything)."""


@dataclasses.dataclass(frozen=True)
class ScaledDOB(LinearDOB):
    """A user's observer: the linear DOB's estimate, scaled."""

    scale: float = 0.5
    name = "scaled-dob"

    def step(self, state, x2, u_prev, f, g, timing):
        state, gamma_hat = super().step(state, x2, u_prev, f, g, timing)
        return state, self.scale * gamma_hat


@dataclasses.dataclass(frozen=True)
class PeriodDOB(LinearDOB):
    """A user's observer designed for one period: the spec records it as the run's."""

    timing: Timing | None = None
    name = "period-dob"


class HalvedNFTSMC(NFTSMC):
    """A subclass of a built-in law under the built-in's name (it keeps its gains as plain
    attributes, which a spec cannot record)."""

    def compute(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        u, s = super().compute(state, e, e_dot, xdd_ref, f, g, gamma_hat)
        return 0.5 * u, s


class Stateless(Controller):
    """A user's controller with no options: rebuilt by calling its class."""

    name = "stateless"

    def control(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        return (xdd_ref - f - gamma_hat + 4.0 * e + 4.0 * e_dot) / g


MODULE = __name__.rpartition(".")[2]
"""This module, as the specs of its parts name it."""


@pytest.fixture(scope="module")
def exp1():
    return dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.3)


# -- scenario parts by exact class ------------------------------------------------------


def test_a_user_schedule_subclass_is_refused_at_spec_time(exp1):
    """Matched by isinstance it was written as the base step (rho 0.90 where the run had
    0.60), and ``simulate --spec`` reran another run."""
    mine = Mine(0.1, 0.9)
    assert mine.at_time(0.2)[0] == 0.6 and StepEffectiveness(0.1, 0.9).at_time(0.2)[0] == 0.9
    path = r"fault schedule test_spec_parts\.Mine cannot be written as data"
    for schedule in (mine, mine * PaperFaultSchedule()):
        scenario = dataclasses.replace(exp1, fault_schedule=schedule)
        with pytest.raises(ConfigError, match=path):
            run_spec(scenario)
        with pytest.raises(ConfigError, match=path):
            scenario_document(scenario)
    spec = run_spec(exp1)
    with pytest.raises(ConfigError, match=path):
        spec.replace(scenario=dataclasses.replace(exp1, fault_schedule=mine))


def test_a_user_arm_motion_subclass_is_refused(exp1):
    waving = Waving(exp1.arm_motion.q0_rad, exp1.arm_motion.qf_rad)
    with pytest.raises(ConfigError, match=r"arm motion test_spec_parts\.Waving cannot be"):
        run_spec(dataclasses.replace(exp1, arm_motion=waving))


def test_shipped_schedules_are_written_and_rerun_exactly(exp1, tmp_path, cli):
    """The other direction: the shipped classes round-trip, the paper's schedule with other
    constants as the sinusoid it is, and the rerun from spec.toml is the same run."""
    other_paper = PaperFaultSchedule(offset=(0.6, 1.0, 1.0, 1.0, 0.7, 1.0), onset_s=(0.1,) * 6)
    schedule = StepEffectiveness(0.15, (1, 1, 0.8, 1, 1, 1)) * other_paper
    scenario = dataclasses.replace(exp1, fault_schedule=schedule, fault_acts_on="rotors")
    doc = scenario_document(scenario)
    assert [e["kind"] for e in doc["fault"]["schedules"]] == ["step", "sinusoid"]
    again = parse_scenario(doc, "doc")
    t = np.linspace(0.0, 0.3, 31)
    assert np.array_equal(again.fault_schedule.at_times(t), schedule.at_times(t))
    spec = run_spec(scenario, "rigid-lumped")
    first = run(spec).result
    (tmp_path / "a").mkdir()
    (tmp_path / "a/spec.toml").write_text(spec.to_toml())
    done = cli("simulate", "--spec", "a/spec.toml", "--out", "b", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rerun = SimResult.load(tmp_path / "b/result.npz")
    assert np.array_equal(rerun.x, first.x) and np.array_equal(rerun.u, first.u)
    assert first.extra["rotor_effectiveness"].min() < 0.8  # the fault acted


# -- user parts by import path ----------------------------------------------------------


def test_a_user_observer_enters_a_spec_by_import_path_and_reruns_the_same(exp1, tmp_path, cli):
    observer = ScaledDOB(bandwidth_rad_s=12.0, scale=0.25)
    spec = run_spec(exp1, "paper", "smc", observer)
    assert spec.observer.name == "scaled-dob"
    assert dict(spec.observer.options) == {
        "class": "test_spec_parts:ScaledDOB",
        "fields": {"bandwidth_rad_s": 12.0, "scale": 0.25},
    }
    again = RunSpec.from_toml(spec.to_toml(), allow_import=[MODULE])
    assert again == spec and again.make_observer() == observer
    first = run(spec).result
    plain = run(run_spec(exp1, "paper", "smc", LinearDOB(bandwidth_rad_s=12.0))).result
    # the first estimate comes from the same sample in both runs: a quarter of the DOB's
    assert np.any(plain.gamma_hat[1] != 0.0)
    assert np.array_equal(first.gamma_hat[1], 0.25 * plain.gamma_hat[1])
    assert not np.array_equal(first.x, plain.x)  # the user's observer is what ran
    (tmp_path / "a").mkdir()
    (tmp_path / "a/spec.toml").write_text(spec.to_toml())
    refused = cli("simulate", "--spec", "a/spec.toml", "--out", "b", cwd=tmp_path)
    assert refused.returncode == 2 and f"--allow-import {MODULE}" in refused.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    done = cli(
        "simulate", "--spec", "a/spec.toml", "--allow-import", MODULE, "--out", "b", cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    rerun = SimResult.load(tmp_path / "b/result.npz")
    assert rerun.spec == spec and rerun.equals(first)


def test_a_user_observer_of_one_period_is_recorded_as_the_runs_or_refused(exp1):
    spec = run_spec(exp1, "paper", "smc", PeriodDOB(timing=exp1.timing))
    assert spec.observer.options["timing_fields"] == ["timing"]
    assert "timing" not in spec.observer.options["fields"]
    again = RunSpec.from_toml(spec.to_toml(), allow_import=[MODULE])
    assert again.make_observer() == PeriodDOB(timing=exp1.timing)
    with pytest.raises(
        ConfigError,
        match=r"^observer 'period-dob' was built for dt = 0.002 s but the run steps at 0.001 s",
    ):
        run_spec(exp1, "paper", "smc", PeriodDOB(timing=Timing(0.3, 2e-3)))


def test_a_subclass_under_a_built_in_name_is_a_user_part(exp1):
    spec = run_spec(exp1, "paper", Stateless(), "none")
    assert spec.controller.options == {"class": "test_spec_parts:Stateless", "fields": {}}
    again = RunSpec.from_toml(spec.to_toml(), allow_import=[MODULE])
    assert type(again.make_controller()) is Stateless
    with pytest.raises(ConfigError, match=r"keeps state a run spec cannot record \(_printed"):
        run_spec(exp1, "paper", HalvedNFTSMC(), "none")


def test_parts_a_spec_cannot_rebuild_are_refused(exp1):
    @dataclasses.dataclass(frozen=True)
    class Local(LinearDOB):
        name = "local"

    with pytest.raises(ConfigError, match="is defined inside a function"):
        run_spec(exp1, "paper", "smc", Local())
    with pytest.raises(ConfigError, match="not an import path"):
        import_by_path("no_colon", LinearDOB, "observer 'x'")
    with pytest.raises(ConfigError, match="cannot be imported here"):
        import_by_path(
            "no_such_module_here:Thing", LinearDOB, "observer 'x'", ["no_such_module_here"]
        )
    with pytest.raises(ConfigError, match="is not a subclass of Observer"):
        import_by_path("test_spec_parts:Stateless", Observer, "observer 'x'", [MODULE])
    doc = run_spec(exp1).as_dict()
    doc["controller"] = {"name": "nftsmc", "options": {"gains": {}, "form": "printed"}}
    with pytest.raises(ConfigError, match=r"unknown option\(s\) \['form'\]; valid options: gains"):
        RunSpec.from_dict(doc).make_controller()


# -- one registry idiom -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda s: make_plant("lumpy", s, [0]),
            "unknown plant 'lumpy'; valid plants: paper, rigid-lumped, rigid-pitch-exact, "
            "rigid-exact, multibody, vehicle",
        ),
        (
            lambda s: make_study_plant("pitchy", s, [0], None),
            "unknown study plant 'pitchy'; valid study plants: rigid-pitch-exact",
        ),
        (
            lambda s: make_controller("pid"),
            "unknown controller 'pid'; valid controllers: nftsmc, nftsmc-printed, smc",
        ),
        (
            lambda s: make_observer("kalman"),
            "unknown observer 'kalman'; valid observers: fto, reduced, dob, none",
        ),
        (
            lambda s: make_feedforward("psychic", None),
            "unknown feed-forward 'psychic'; valid feed-forwards: none, lumped, exact",
        ),
        (
            lambda s: run_spec(s, feedforward="psychic"),
            "unknown feed-forward 'psychic'; valid feed-forwards: none, lumped, exact",
        ),
    ],
)
def test_an_unknown_name_lists_the_allowed_ones(exp1, make, message):
    with pytest.raises(UnknownNameError, match=f"^{message}$"):
        make(exp1)


def test_the_registries_are_the_cli_choices():
    ladder = ("paper", "rigid-lumped", "rigid-exact", "multibody", "vehicle")
    assert PLANT_NAMES == tuple(PLANTS) == ladder
    assert CONTROLLER_NAMES == ("nftsmc", "nftsmc-printed", "smc")
    assert observer_names() == tuple(OBSERVERS) == ("fto", "reduced", "dob", "none")
    assert FEEDFORWARD_NAMES == tuple(FEEDFORWARDS) == ("none", "lumped", "exact")


def test_a_controller_takes_its_own_gains_as_an_object_or_a_table():
    gains = dataclasses.replace(SMCGains(), c=SMCGains().c * 2)
    from_table = make_controller("smc", dataclasses.asdict(gains))
    assert np.array_equal(from_table.gains.c, gains.c) and from_table.gains == gains
    with pytest.raises(TypeError, match="^SMC takes SMCGains, got NFTSMCGains$"):
        make_controller("smc", make_controller("nftsmc").gains)
    with pytest.raises(ConfigError, match="NFTSMC: bad NFTSMCGains fields"):
        make_controller("nftsmc-printed", {"kk": 1.0})
    printed = make_controller("nftsmc-printed")
    assert (
        type(printed) is NFTSMC and printed.form == "printed" and printed.name == "nftsmc-printed"
    )
